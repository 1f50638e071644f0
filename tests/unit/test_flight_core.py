"""FlightCore: parameters, arming states, output channels, bad input; the autopilot airframe
files (loading, errors, same geometry as the simulator's). Its cost per iteration is measured by
bench/flight_core_iteration.py."""
from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.airframe import (AirframeConfigError, autopilot_airframe_from_dict, list_autopilot_airframes,
                                load_autopilot_airframe)
from autopilot.flight_core import FLIGHT_CORE_PARAMS, HIL_SENSOR_UPDATED_XMAG, FlightCore, resolve_params
from autopilot.setpoint import Setpoint

G = 9.80665
MAG_GAUSS = (0.2152, 0.0133, 0.4329)
ALL_FIELDS = 0x1BFF   # HIL_SENSOR fields the simulator refreshes (accel, gyro, mag, baro)


def feed(core: FlightCore, t_us: int, steps: int, setpoint: Setpoint | None = None, armed: bool = False,
         out: np.ndarray | None = None) -> int:
    out = np.zeros(16) if out is None else out
    for _ in range(steps):
        t_us += 4000
        core.on_sensor(t_us, (0.0, 0.0, -G), (0.0, 0.0, 0.0), MAG_GAUSS, 955.0, 15.0, ALL_FIELDS)
        if t_us % 100_000 == 0:
            core.on_gps(t_us, 47.397742, 8.545594, 488.0, (0.0, 0.0, 0.0), 0.9, 1.78, 3, 10)
        if setpoint is not None:
            core.control(t_us, setpoint, armed, out)
    return t_us


def test_parameters_resolve_given_then_airframe_then_default():
    airframe = load_autopilot_airframe("hex_x")
    values = resolve_params(airframe, {"MPC_XY_P": 1.1, "NOT_OURS": 5.0})
    assert values["MPC_XY_P"] == 1.1                                   # given
    assert values["MPC_THR_HOVER"] == airframe.param_overrides["MPC_THR_HOVER"]          # airframe
    assert values["MPC_Z_P"] == next(d.default for d in FLIGHT_CORE_PARAMS if d.name == "MPC_Z_P")
    assert "NOT_OURS" not in values and set(values) == {d.name for d in FLIGHT_CORE_PARAMS}
    with pytest.raises(ValueError, match="MPC_XY_P"):
        resolve_params(airframe, {"MPC_XY_P": 7.0})
    with pytest.raises(ValueError, match="MPC_XY_P"):
        resolve_params(airframe, {"MPC_XY_P": "fast"})


def test_apply_params_checks_everything_before_changing_anything():
    core = FlightCore(load_autopilot_airframe("quad_x"), {})
    before = core.params
    with pytest.raises(ValueError):
        core.apply_params({"MPC_XY_P": 1.2, "MPC_Z_P": 99.0})
    assert core.params == before
    core.apply_params({"MPC_XY_P": 1.2})
    assert core.params["MPC_XY_P"] == 1.2


def test_disarmed_idle_and_flying_outputs():
    core = FlightCore(load_autopilot_airframe("tri"), {})
    out = np.full(16, 9.0)
    t = feed(core, 0, 10, Setpoint.hold([0.0, 0.0, -2.0]), armed=False, out=out)
    servo_neutral = core.outputs.servo_u[0]
    assert np.all(out[:3] == 0.0) and out[3] == pytest.approx(servo_neutral) and np.all(out[4:] == 0.0)
    assert core.outputs.mode == "disarmed"
    t = feed(core, t, 10, Setpoint.on_ground_idle(), armed=True, out=out)
    assert np.all(out[:3] == pytest.approx(core.params["MOT_IDLE_U"])) and core.outputs.mode == "idle"
    core.reset_control()
    feed(core, t, 50, Setpoint.hold([0.0, 0.0, -2.0]), armed=True, out=out)
    o = core.outputs
    assert o.mode == "flying" and np.all(out[:3] > core.params["MOT_IDLE_U"]) and -1.0 <= out[3] <= 1.0
    np.testing.assert_array_equal(out[:3], o.motor_u)


def test_bad_output_buffer_is_refused():
    core = FlightCore(load_autopilot_airframe("quad_x"), {})
    for bad in (np.zeros(8), np.zeros(16, dtype=np.float32), [0.0] * 16):
        with pytest.raises(ValueError, match="out_controls"):
            core.control(4000, Setpoint.on_ground_idle(), False, bad)


def test_mag_and_baro_are_used_only_when_flagged():
    core = FlightCore(load_autopilot_airframe("quad_x"), {})
    t = 0
    for _ in range(500):
        t += 4000
        core.on_sensor(t, (0.0, 0.0, -G), (0.0, 0.0, 0.0), (math.nan,) * 3, math.nan, 15.0,
                       ALL_FIELDS & ~HIL_SENSOR_UPDATED_XMAG & ~(1 << 9))
    flags = core.estimate.flags
    assert not flags.mag_ok and not flags.baro_ok and flags.gyro_ok


def test_estimate_is_cached_until_the_next_sample():
    core = FlightCore(load_autopilot_airframe("quad_x"), {})
    t = feed(core, 0, 300)
    first = core.estimate
    assert core.estimate is first
    feed(core, t, 1)
    assert core.estimate is not first and core.estimate.t_us == first.t_us + 4000


def test_setpoint_validation():
    with pytest.raises(ValueError, match="pos_ned_m"):
        Setpoint(pos_ned_m=np.array([1.0, np.nan, -2.0]))
    with pytest.raises(ValueError, match="shape"):
        Setpoint(vel_ned_m_s=np.zeros(2))
    with pytest.raises(ValueError, match="max_climb"):
        Setpoint(max_climb_m_s=-1.0)
    with pytest.raises(ValueError, match="yaw"):
        Setpoint(yaw_rad=math.inf)
    with pytest.raises(ValueError, match="acc_ned_m_s2"):
        Setpoint(acc_ned_m_s2=np.array([0.0, math.inf, 0.0]))
    with pytest.raises(ValueError, match="acc_ned_m_s2.*shape"):
        Setpoint(acc_ned_m_s2=np.zeros(4))
    assert np.all(np.isnan(Setpoint().acc_ned_m_s2)), "no acceleration feed-forward by default"


def test_acceleration_feed_forward_adds_to_what_the_velocity_pid_asks_for():
    """PX4 PositionControl::_velocityControl: _acc_sp = the setpoint's acceleration + PID."""
    hold = Setpoint.hold([0.0, 0.0, -2.0])
    pushed = Setpoint.hold([0.0, 0.0, -2.0])
    pushed.acc_ned_m_s2 = np.array([1.5, -0.5, 0.0])
    figures = []
    for sp in (hold, pushed):
        core = FlightCore(load_autopilot_airframe("quad_x"), {})
        t = feed(core, 0, 300)                            # the estimate settles, disarmed
        feed(core, t, 1, sp, armed=True)
        figures.append(core.outputs.accel_sp_ned_m_s2.copy())
    difference = figures[1] - figures[0]
    assert difference == pytest.approx([1.5, -0.5, 0.0], abs=1e-9), figures


def test_every_packaged_airframe_loads_and_builds_a_core():
    names = list_autopilot_airframes()
    assert {"quad_x", "quad_plus", "hex_x", "tri", "tcopter"} <= set(names)
    for name in names:
        core = FlightCore(load_autopilot_airframe(name), {})
        assert core.airframe.name == name


def _minimal() -> dict:
    return {"name": "m", "description": "d", "mav_type": "QUADROTOR",
            "body": {"mass_kg": 1.0, "inertia_frd_kg_m2": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.02]]},
            "rotors": [{"name": "r", "position_frd_m": [0.1, 0.0, 0.0], "axis_frd": [0.0, 0.0, -1.0], "spin": 1,
                        "kf_n_s2": 1e-5, "km_nm_s2": 1e-7, "w_max_rad_s": 1000.0, "radius_m": 0.1}],
            "channels": [{"index": 0, "kind": "motor", "target": 0}]}


@pytest.mark.parametrize("mutate, field", [
    (lambda d: d["rotors"][0].update(spin=2), "rotors[0].spin"),
    (lambda d: d["rotors"][0].update(axis_frd=[0.0, 0.0, -2.0]), "rotors[0].axis_frd"),
    (lambda d: d["body"].pop("mass_kg"), "body.mass_kg"),
    (lambda d: d["rotors"][0].pop("radius_m"), "rotors[0].radius_m"),          # the rotor power model needs it
    (lambda d: d["rotors"][0].update(radius_m=0.0), "rotors[0].radius_m"),
    (lambda d: d["rotors"][0].update(radius_m=float("nan")), "rotors[0].radius_m"),
    (lambda d: d["channels"].append({"index": 0, "kind": "motor", "target": 0}), "channels[1].index"),
    (lambda d: d.update(extra=1), "extra"),
    (lambda d: d.update(params={"MPC_XY_P": "x"}), "params.MPC_XY_P"),
    (lambda d: d["body"].update(inertia_frd_kg_m2=[[1, 0, 0], [0, -1, 0], [0, 0, 1]]), "body.inertia_frd_kg_m2"),
])
def test_airframe_errors_name_the_field(mutate, field):
    data = _minimal()
    mutate(data)
    with pytest.raises(AirframeConfigError, match=field.replace("[", r"\[").replace("]", r"\]")):
        autopilot_airframe_from_dict(data, source="test.toml")


def test_unknown_airframe_and_bad_toml(tmp_path):
    with pytest.raises(AirframeConfigError, match="no such airframe"):
        load_autopilot_airframe("octo_nonexistent")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [unclosed")
    with pytest.raises(AirframeConfigError, match="not valid TOML"):
        load_autopilot_airframe(str(bad))


@pytest.mark.parametrize("name", ["quad_x", "quad_plus", "hex_x", "tri", "tcopter"])
def test_autopilot_airframe_geometry_matches_the_simulator(name):
    from sitl.airframe import load_airframe   # tests may import both packages
    sitl_airframe = load_airframe(name)
    ours = load_autopilot_airframe(name)
    assert ours.mass_kg == sitl_airframe.mass_kg and ours.mav_type == sitl_airframe.mav_type
    np.testing.assert_allclose(ours.inertia_frd_kg_m2, sitl_airframe.inertia_frd_kg_m2)
    assert len(ours.rotors) == len(sitl_airframe.rotors) and len(ours.servos) == len(sitl_airframe.servos)
    for a, b in zip(ours.rotors, sitl_airframe.rotors):
        np.testing.assert_allclose(a.position_frd_m, b.position_frd_m, err_msg=f"{name} {a.name}")
        np.testing.assert_allclose(a.axis_frd, b.axis_frd, err_msg=f"{name} {a.name}")
        assert (a.spin, a.kf_n_s2, a.km_nm_s2, a.w_max_rad_s, a.servo) == \
            (b.spin, b.kf_n_s2, b.km_nm_s2, b.w_max_rad_s, b.servo), f"{name} {a.name}"
    for a, b in zip(ours.servos, sitl_airframe.servos):
        np.testing.assert_allclose(a.tilt_axis_frd, b.tilt_axis_frd)
        assert (a.min_rad, a.max_rad, a.rate_rad_s) == (b.min_rad, b.max_rad, b.rate_rad_s)
    assert [(c.index, c.kind, c.target) for c in ours.channels] == \
        [(c.index, c.kind, c.target) for c in sitl_airframe.channels]


def test_ground_truth_mode_replaces_the_estimate():
    from types import SimpleNamespace
    core = FlightCore(load_autopilot_airframe("quad_x"), {}, ground_truth=True)
    t = feed(core, 0, 50)
    truth = SimpleNamespace(q_ned_frd=(math.cos(0.25), 0.0, 0.0, math.sin(0.25)), omega_frd_rad_s=(0.0, 0.0, 0.1),
                            lat_deg=47.397742, lon_deg=8.545594, alt_m=500.0, vel_ned_m_s=(1.0, 0.0, 0.0),
                            accel_frd_m_s2=(0.0, 0.0, -G))
    core.on_ground_truth(t, truth)
    feed(core, t, 5)
    e = core.estimate
    assert e.flags.converged and e.yaw_rad == pytest.approx(0.5) and e.vel_ned_m_s[0] == 1.0
    np.testing.assert_allclose(e.pos_ned_m, 0.0, atol=1e-9)
    np.testing.assert_allclose(e.accel_ned_m_s2, 0.0, atol=1e-9)


def test_gps_with_unknown_accuracy_is_used():
    core = FlightCore(load_autopilot_airframe("quad_x"), {"EKF2_REQ_GPS_H": 1.0})
    t = 0
    for _ in range(250 * 4):
        t += 4000
        core.on_sensor(t, (0.0, 0.0, -G), (0.0, 0.0, 0.0), MAG_GAUSS, 955.0, 15.0, ALL_FIELDS)
        if t % 100_000 == 0:
            core.on_gps(t, 47.397742, 8.545594, 488.0, (0.0, 0.0, 0.0), math.nan, math.nan, 3, 10)
    assert core.estimate.flags.gps_ok and core.estimate.flags.position_ok


def test_live_state_view_matches_the_snapshot_and_is_read_only():
    core = FlightCore(load_autopilot_airframe("quad_x"), {})
    view = core.state
    assert view is core.state, "one view for the core's life"
    t = 0
    for _ in range(3):
        t = feed(core, t, 1500, Setpoint.hold([0.0, 0.0, -2.0]), armed=True)
        snap = core.estimate
        for name in ("q_ned_frd", "omega_frd_rad_s", "pos_ned_m", "vel_ned_m_s", "accel_ned_m_s2"):
            assert np.array_equal(getattr(view, name), getattr(snap, name)), name
        for name in ("t_us", "roll_rad", "pitch_rad", "yaw_rad", "lat_deg", "lon_deg", "alt_m"):
            a, b = getattr(view, name), getattr(snap, name)
            assert a == pytest.approx(b, abs=1e-12) or (math.isnan(a) and math.isnan(b)), (name, a, b)
        assert view.flags == snap.flags and view.origin == snap.origin
    assert snap.flags.converged and math.isfinite(view.lat_deg), snap.flags
    with pytest.raises(ValueError):
        view.pos_ned_m[0] = 1.0                  # a reader cannot write the estimator's state
    before = view.vel_ned_m_s.copy()
    for k in range(1, 26):                       # 0.1 s of 1 m/s^2 upward specific force surplus
        core.on_sensor(t + 4000 * k, (0.0, 0.0, -G - 1.0), (0.0, 0.0, 0.0), MAG_GAUSS, 955.0, 15.0, ALL_FIELDS)
    assert view.vel_ned_m_s[2] < before[2] - 0.05, ("the view reads the live state", before, view.vel_ned_m_s)
    assert core.collective_thrust == core.outputs.collective_thrust


def test_warm_up_stops_when_a_stop_is_requested():
    """SIGINT / SIGTERM during the start-up warm-up ends it within one iteration, so a stack
    stopped while its autopilots still compile exits cleanly instead of being killed."""
    import pytest

    from autopilot.airframe import load_autopilot_airframe
    from autopilot.params.definitions import all_param_defs
    from autopilot.warmup import WARM_UP_STEPS, StartupCancelled, warm_up_flight_core

    calls = []

    def stop_after_100() -> bool:
        calls.append(1)
        return len(calls) > 100

    params = {d.name: d.default for d in all_param_defs()}
    with pytest.raises(StartupCancelled, match="stop requested during the warm-up"):
        warm_up_flight_core(load_autopilot_airframe("quad_x"), params, stop_after_100)
    assert len(calls) == 101 < WARM_UP_STEPS, f"{len(calls)} stop checks for {WARM_UP_STEPS} steps"
