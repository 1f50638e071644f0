"""Airframe files: every packaged one loads and steps; bad files name the field (sitl.airframe)."""

from __future__ import annotations

import copy
import math
import tomllib

import numpy as np
import pytest

from sitl.airframe import (AIRFRAME_DIR, AirframeError, airframe_from_dict, list_airframes,
                           load_airframe)
from sitl.dynamics import PHYSICS_DT_S, Vehicle
from sitl.environment import GRAVITY_M_S2

PACKAGED = sorted(p.stem for p in AIRFRAME_DIR.glob("*.toml"))
EXPECTED = {"quad_x": "QUADROTOR", "quad_plus": "QUADROTOR", "hex_x": "HEXAROTOR",
            "tri": "TRICOPTER", "tcopter": "TRICOPTER"}


def quad_x_dict() -> dict:
    with (AIRFRAME_DIR / "quad_x.toml").open("rb") as handle:
        return tomllib.load(handle)


def test_expected_airframes_are_packaged():
    missing = set(EXPECTED) - set(PACKAGED)
    assert not missing, f"missing airframes {missing}; packaged {PACKAGED}"
    listed = {info.name: info.description for info in list_airframes()}
    assert set(listed) == set(PACKAGED), f"list_airframes {sorted(listed)} vs files {PACKAGED}"
    assert all(listed.values()), f"empty descriptions in {listed}"


@pytest.mark.parametrize("name", PACKAGED)
def test_packaged_airframe_is_physical(name):
    airframe = load_airframe(name)
    assert airframe.name == name
    if name in EXPECTED:
        assert airframe.mav_type == EXPECTED[name], f"{name}: mav_type {airframe.mav_type}"
    for rotor in airframe.rotors:
        assert abs(np.linalg.norm(rotor.axis_frd) - 1.0) < 1e-12
    # the rotors can lift the vehicle with margin, pointing them all up
    max_lift_n = sum(max(0.0, -r.axis_frd[2]) * r.kf_n_s2 * r.w_max_rad_s ** 2
                     for r in airframe.rotors)
    weight_n = airframe.mass_kg * GRAVITY_M_S2
    assert max_lift_n > 1.5 * weight_n, f"{name}: max lift {max_lift_n:.1f} N vs weight {weight_n:.1f} N"
    motor_targets = sorted(c.target for c in airframe.channels if c.kind == "motor")
    assert motor_targets == list(range(len(airframe.rotors))), f"{name}: motor map {motor_targets}"


@pytest.mark.parametrize("name", PACKAGED)
def test_contract_every_airframe_steps(name):
    """Contract: each airframe rests on the ground, then lifts off on full commands."""
    airframe = load_airframe(name)
    vehicle = Vehicle(airframe)
    resting = vehicle.truth()
    assert resting.on_ground and abs(resting.pos_ned_m[2] + airframe.rest_height_m) < 1e-12
    w_cmd = np.zeros(len(airframe.rotors))
    servo = np.zeros(len(airframe.servos))
    vehicle.step_n(500, PHYSICS_DT_S, w_cmd, servo, np.zeros(3))
    truth = vehicle.truth()
    assert np.allclose(truth.specific_force_frd_m_s2, [0, 0, -GRAVITY_M_S2], atol=1e-5), \
        f"{name} at rest: specific force {truth.specific_force_frd_m_s2}"
    for i, rotor in enumerate(airframe.rotors):
        w_cmd[i] = rotor.w_max_rad_s if rotor.axis_frd[2] < -0.5 else 0.0
    vehicle.step_n(1000, PHYSICS_DT_S, w_cmd, servo, np.zeros(3))
    truth = vehicle.truth()
    assert all(np.all(np.isfinite(x)) for x in truth[:7]), f"{name}: non-finite state {truth}"
    assert truth.pos_ned_m[2] < -1.0, f"{name}: did not climb on full thrust, z {truth.pos_ned_m[2]}"
    assert not truth.on_ground


def test_load_by_path_and_from_dict(tmp_path):
    path = tmp_path / "my_quad.toml"
    data = (AIRFRAME_DIR / "quad_x.toml").read_text().replace('name = "quad_x"', 'name = "my_quad"')
    path.write_text(data)
    by_path = load_airframe(str(path))
    assert by_path.name == "my_quad" and by_path.source == str(path)
    from_dict = airframe_from_dict(quad_x_dict())
    assert from_dict.mass_kg == load_airframe("quad_x").mass_kg
    assert from_dict.source == "<memory>"


def test_rotor_defaults_apply_and_rows_override():
    data = quad_x_dict()
    data["rotors"][2]["kf_n_s2"] = 7.0e-6
    airframe = airframe_from_dict(data)
    assert airframe.rotors[0].kf_n_s2 == 5.84e-6
    assert airframe.rotors[2].kf_n_s2 == 7.0e-6
    assert airframe.rotors[1].tau_down_s == 0.025


def test_inplane_rotor_drag_defaults_to_zero_and_rows_override():
    data = quad_x_dict()
    packaged = data["rotor_defaults"]["inplane_drag_n_s2_m"]
    data["rotors"][1]["inplane_drag_n_s2_m"] = 2.5e-4
    airframe = airframe_from_dict(data)
    assert [r.inplane_drag_n_s2_m for r in airframe.rotors] == [packaged, 2.5e-4, packaged, packaged]
    del data["rotor_defaults"]["inplane_drag_n_s2_m"]
    del data["rotors"][1]["inplane_drag_n_s2_m"]
    assert all(r.inplane_drag_n_s2_m == 0.0 for r in airframe_from_dict(data).rotors)


WIND_HOLD_M_S = 5.0  # m/s
MAX_WIND_HOLD_TILT_DEG = 20.0  # deg; under half PX4's MPC_TILTMAX_AIR default (45 deg)


@pytest.mark.parametrize("name", PACKAGED)
def test_holding_a_5_m_s_wind_needs_a_plausible_tilt(name):
    """At hover, the air's drag in a 5 m/s wind (in-plane rotor drag at hover speed + body drag)
    against the weight: multirotors of this size hold it with a few degrees of tilt."""
    airframe = load_airframe(name)
    weight_n = airframe.mass_kg * GRAVITY_M_S2
    lift_per_w2 = sum(max(0.0, -r.axis_frd[2]) * r.kf_n_s2 for r in airframe.rotors)
    w_hover = math.sqrt(weight_n / lift_per_w2)  # rad/s, lifting rotors at one common speed
    v = WIND_HOLD_M_S
    worst_deg = 0.0
    for axis in (0, 1):
        rotor_n = sum(r.inplane_drag_n_s2_m * w_hover * v * (1.0 - r.axis_frd[axis] ** 2)
                      for r in airframe.rotors if -r.axis_frd[2] > 0.5)
        body_n = airframe.drag_linear_n_s_m[axis] * v + airframe.drag_quadratic_n_s2_m2[axis] * v * v
        worst_deg = max(worst_deg, math.degrees(math.atan2(rotor_n + body_n, weight_n)))
    assert 0.5 < worst_deg < MAX_WIND_HOLD_TILT_DEG, \
        f"{name}: holding {v} m/s at hover needs {worst_deg:.1f} deg of tilt"


def mutate(path: list, value=None, delete: bool = False) -> dict:
    data = copy.deepcopy(quad_x_dict())
    target = data
    for key in path[:-1]:
        target = target[key]
    if delete:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return data


BAD_CASES = [
    ("missing mass", mutate(["body", "mass_kg"], delete=True), "body.mass_kg", "missing"),
    ("negative mass", mutate(["body", "mass_kg"], -1.0), "body.mass_kg", "positive"),
    ("mass as text", mutate(["body", "mass_kg"], "heavy"), "body.mass_kg", "number"),
    ("inertia not positive definite",
     mutate(["body", "inertia_frd_kg_m2"], [[0.03, 0, 0], [0, -0.03, 0], [0, 0, 0.05]]),
     "body.inertia_frd_kg_m2", "positive definite"),
    ("inertia asymmetric",
     mutate(["body", "inertia_frd_kg_m2"], [[0.03, 0.01, 0], [0, 0.03, 0], [0, 0, 0.05]]),
     "body.inertia_frd_kg_m2", "symmetric"),
    ("inertia impossible",
     mutate(["body", "inertia_frd_kg_m2"], [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.05]]),
     "body.inertia_frd_kg_m2", "triangle"),
    ("inertia wrong shape", mutate(["body", "inertia_frd_kg_m2"], [[0.03, 0.0, 0.0]]),
     "body.inertia_frd_kg_m2", "rows"),
    ("non-unit axis", mutate(["rotor_defaults", "axis_frd"], [0.0, 0.0, -2.0]),
     "rotors[0].axis_frd", "unit vector"),
    ("axis wrong length", mutate(["rotor_defaults", "axis_frd"], [0.0, -1.0]),
     "rotors[0].axis_frd", "3 numbers"),
    ("bad spin", mutate(["rotors", 1, "spin"], 2), "rotors[1].spin", "+1 or -1"),
    ("spin as float", mutate(["rotors", 1, "spin"], 1.0), "rotors[1].spin", "integer"),
    ("missing position", mutate(["rotors", 3, "position_frd_m"], delete=True),
     "rotors[3].position_frd_m", "missing"),
    ("zero tau", mutate(["rotor_defaults", "tau_up_s"], 0.0), "rotors[0].tau_up_s", "positive"),
    ("servo index out of range", mutate(["rotors", 0, "servo"], 0), "rotors[0].servo",
     "out of range"),
    ("channel target out of range", mutate(["channels", 3, "target"], 4),
     "channels[3].target", "out of range"),
    ("duplicate channel", mutate(["channels", 3, "index"], 0), "channels[3].index", "duplicate"),
    ("channel index over 15", mutate(["channels", 3, "index"], 16), "channels[3].index",
     "out of range"),
    ("bad channel kind", mutate(["channels", 0, "kind"], "gimbal"), "channels[0].kind",
     "not one of"),
    ("motor driven twice", mutate(["channels", 3, "target"], 0), "channels[3].target",
     "already driven"),
    ("unknown field", mutate(["body", "mass_lb"], 3.0), "body.mass_lb", "unknown field"),
    ("bad mav_type", mutate(["mav_type"], "BLIMP"), "mav_type", "not one of"),
    ("negative drag", mutate(["body", "drag_linear_n_s_m"], [-0.1, 0.0, 0.0]),
     "body.drag_linear_n_s_m", "negative"),
    ("negative rotor drag", mutate(["rotors", 2, "inplane_drag_n_s2_m"], -1e-4),
     "rotors[2].inplane_drag_n_s2_m", "negative"),
    ("rotor drag as text", mutate(["rotor_defaults", "inplane_drag_n_s2_m"], "low"),
     "rotors[0].inplane_drag_n_s2_m", "number"),
    ("no contact points", mutate(["ground", "contact_points_frd_m"], []),
     "ground.contact_points_frd_m", "rows"),
    ("nan in drag", mutate(["body", "drag_quadratic_n_s2_m2"], [math.nan, 0.0, 0.0]),
     "body.drag_quadratic_n_s2_m2", "finite"),
]


@pytest.mark.parametrize("label, data, field, problem", BAD_CASES, ids=[c[0] for c in BAD_CASES])
def test_bad_airframe_names_the_field(label, data, field, problem):
    with pytest.raises(AirframeError) as info:
        airframe_from_dict(data, source="bad.toml")
    message = str(info.value)
    assert "bad.toml" in message and f"'{field}'" in message and problem in message, \
        f"{label}: message {message!r} should name bad.toml, field {field!r} and {problem!r}"


def test_servo_limits_checked():
    data = copy.deepcopy(quad_x_dict())
    data["servos"] = [{"name": "tilt", "tilt_axis_frd": [1.0, 0.0, 0.0], "min_rad": 0.5,
                       "max_rad": -0.5, "rate_rad_s": 5.0}]
    with pytest.raises(AirframeError, match=r"servos\[0\]\.max_rad"):
        airframe_from_dict(data, source="bad.toml")


def test_bad_files_name_the_file(tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text("name = \"broken\"\n[body\nmass_kg = 1\n")
    with pytest.raises(AirframeError, match="broken.toml: not valid TOML"):
        load_airframe(str(broken))
    with pytest.raises(AirframeError, match="no such airframe file"):
        load_airframe("no_such_airframe")
    renamed = tmp_path / "renamed.toml"
    renamed.write_text((AIRFRAME_DIR / "quad_x.toml").read_text())
    assert load_airframe(str(renamed)).name == "quad_x"  # a path may hold any name


# PX4 motor order: (sign of x, sign of y, spin) per motor, FRD, spin +1 = CCW from above
PX4_ORDER = {
    # 4001 quad X / CA_ROTORn: 1 front-right CCW, 2 rear-left CCW, 3 front-left CW, 4 rear-right CW
    "quad_x": [(1, 1, 1), (-1, -1, 1), (1, -1, -1), (-1, 1, -1)],
    # quad +: 1 right CCW, 2 left CCW, 3 front CW, 4 rear CW
    "quad_plus": [(0, 1, 1), (0, -1, 1), (1, 0, -1), (-1, 0, -1)],
    # hexa X: 1 mid-right CW, 2 mid-left CCW, 3 front-left CW, 4 rear-right CCW,
    # 5 front-right CCW, 6 rear-left CW
    "hex_x": [(0, 1, -1), (0, -1, 1), (1, -1, -1), (-1, 1, 1), (1, 1, 1), (-1, -1, -1)],
}


@pytest.mark.parametrize("name", sorted(PX4_ORDER))
def test_px4_motor_order(name):
    airframe = load_airframe(name)
    got = [(int(np.sign(round(r.position_frd_m[0], 6))), int(np.sign(round(r.position_frd_m[1], 6))),
            r.spin) for r in airframe.rotors]
    assert got == PX4_ORDER[name], f"{name}: (x sign, y sign, spin) {got}, PX4 {PX4_ORDER[name]}"
    channel_of = {c.target: c.index for c in airframe.channels if c.kind == "motor"}
    assert [channel_of[i] for i in range(len(airframe.rotors))] == list(range(len(airframe.rotors)))
