"""Land detector: stage timing in simulation time, conditions, disarmed and free-fall cases."""
from __future__ import annotations

import math

from autopilot.commander.params import CommanderConfig, DefaultParams
from autopilot.commander.landing_detector import Hysteresis, LandDetector, ThrustModel

DT_US = 4000          # 250 Hz, the HIL_SENSOR rate
HOVER = ThrustModel(hover=0.5, minimum=0.12, hover_estimated=False)
G_UP_FRD = (0.0, 0.0, -9.80665)   # accelerometer at rest, FRD, m/s^2
STILL = (0.0, 0.0, 0.0)


def _run(det, t0_us, duration_us, **kw):
    """Feed identical inputs for duration_us; return (t_end_us, first time each stage rose)."""
    args = dict(armed=True, vel=STILL, omega=STILL, accel=G_UP_FRD, thrust=0.13, vz_sp=math.nan)
    args.update(kw)
    first = {}
    t = t0_us
    while t < t0_us + duration_us:
        det.update(t, args["armed"], args["vel"], args["omega"], args["accel"], args["thrust"], HOVER,
                   args["vz_sp"])
        for name in ("ground_contact", "maybe_landed", "landed"):
            if getattr(det, name) and name not in first:
                first[name] = t
        t += DT_US
    return t, first


def _airborne_detector(config=None):
    """A detector that has seen a climb (all stages dropped)."""
    det = LandDetector(config or CommanderConfig.defaults())
    det.update(0, True, (0.0, 0.0, -1.5), STILL, G_UP_FRD, 0.6, HOVER, -1.5)
    assert not det.landed and not det.maybe_landed and not det.ground_contact, vars(det)
    return det


def test_stages_rise_one_third_of_trigger_time_apart():
    trig_s = 1.2
    cfg = CommanderConfig.from_params(DefaultParams({"LNDMC_TRIG_TIME": trig_s}))
    det = _airborne_detector(cfg)
    _, first = _run(det, DT_US, 3_000_000, vz_sp=0.7)   # commanded descent, vehicle still, low thrust
    stage_us = trig_s * 1e6 / 3
    gc, ml, ld = first["ground_contact"], first["maybe_landed"], first["landed"]
    assert abs((gc - DT_US) - stage_us) <= DT_US, f"ground contact after {(gc - DT_US)/1e6} s, want {stage_us/1e6}"
    assert abs((ml - gc) - stage_us) <= DT_US, f"maybe landed {(ml - gc)/1e6} s after ground contact"
    assert abs((ld - ml) - stage_us) <= DT_US, f"landed {(ld - ml)/1e6} s after maybe landed"


def test_high_thrust_is_ground_contact_only_when_the_commanded_descent_stalls():
    det = _airborne_detector()
    _, first = _run(det, DT_US, 2_000_000, thrust=0.5, vz_sp=0.0)   # hover thrust, holding altitude
    assert first == {}, f"stages rose at hover thrust without a descent: {first}"
    # commanded down at 0.7 m/s, not moving: it hit the ground (PX4 v1.10 hit_ground); hover
    # thrust still keeps maybe landed off
    _, first = _run(det, 2_000_000, 2_000_000, thrust=0.5, vz_sp=0.7)
    assert "ground_contact" in first and "maybe_landed" not in first, first


def test_z_deriv_overrules_a_velocity_estimate_still_descending():
    """After an unseen touchdown the velocity estimate keeps descending while the height stops:
    |z_deriv| below LNDMC_Z_VEL_MAX is no vertical movement (PX4)."""
    det = _airborne_detector()
    t = DT_US
    pd = -2.0
    first = {}
    while t < 3_000_000:
        moving = t < 1_000_000
        pd += 0.7 * DT_US * 1e-6 if moving else 0.0                     # truly stops at 1 s
        det.update(t, True, (0.0, 0.0, 0.6), STILL, G_UP_FRD, 0.13, HOVER, 0.7, pd)   # vz estimate 0.6
        for name in ("ground_contact", "maybe_landed", "landed"):
            if getattr(det, name) and name not in first:
                first[name] = t
        t += DT_US
    assert "ground_contact" in first, f"z_deriv {det.z_deriv_m_s}: {first}"
    delay_s = (first["ground_contact"] - 1_000_000) / 1e6
    # the z_deriv window (0.3 s) plus a third of LNDMC_TRIG_TIME
    assert 0.3 <= delay_s <= 0.3 + 1.0 / 3 + 0.01, f"ground contact {delay_s:.3f} s after the stop"
    det2 = _airborne_detector()
    _, first = _run(det2, DT_US, 2_000_000, vel=(0.0, 0.0, 0.6), vz_sp=0.7)   # no height given
    assert first == {}, f"without a height, vz 0.6 m/s must block ground contact: {first}"


def test_landed_widens_the_vertical_speed_and_rotation_limits():
    det = _airborne_detector()
    t, first = _run(det, DT_US, 2_000_000, vz_sp=0.7)
    assert det.landed, first
    # 0.5 m/s and 40 deg/s are beyond LNDMC_Z_VEL_MAX / LNDMC_ROT_MAX but within 2.5x of them
    det.update(t, True, (0.0, 0.0, 0.5), (math.radians(40.0), 0.0, 0.0), G_UP_FRD, 0.13, HOVER, math.nan)
    assert det.landed, vars(det)
    det.update(t + DT_US, True, (0.0, 0.0, 0.7), STILL, G_UP_FRD, 0.13, HOVER, math.nan)
    assert not det.landed, "0.7 m/s > 2.5 x 0.25 m/s must end landed"


def test_thrust_between_bands_gives_ground_contact_only():
    # threshold ground contact: 0.12 + 0.38 * 0.3 = 0.234; maybe landed: 0.12 + 0.038 = 0.158
    det = _airborne_detector()
    _, first = _run(det, DT_US, 2_000_000, thrust=0.2, vz_sp=0.7)
    assert "ground_contact" in first and "maybe_landed" not in first, first


def test_hover_estimate_widens_ground_contact_band():
    det = _airborne_detector()
    model = ThrustModel(hover=0.5, minimum=0.12, hover_estimated=True)   # threshold 0.348
    for k in range(200):
        det.update(DT_US * (k + 1), True, STILL, STILL, G_UP_FRD, 0.3, model, 0.7)
    assert det.ground_contact, "thrust 0.30 < 0.348 should give ground contact with a hover estimate"


def test_climb_rate_control_needs_descent_intent_until_landed():
    det = _airborne_detector()
    _, first = _run(det, DT_US, 2_000_000, vz_sp=0.0)      # holding altitude, low thrust, still
    assert first == {}, f"ground contact without descent intent: {first}"
    _, first = _run(det, 2_000_000, 2_000_000, vz_sp=0.2)  # slower than 1.1 * 0.25 m/s
    assert first == {}, f"ground contact with descent below 1.1 * LNDMC_Z_VEL_MAX: {first}"


def test_vertical_and_horizontal_motion_block_ground_contact():
    det = _airborne_detector()
    _, first = _run(det, DT_US, 1_000_000, vel=(0.0, 0.0, 0.3), vz_sp=0.7)
    assert first == {}, f"vertical speed 0.3 > 0.25 m/s gave {first}"
    _, first = _run(det, 1_000_000, 1_000_000, vel=(1.2, 1.2, 0.0), vz_sp=0.7)
    assert first == {}, f"horizontal speed 1.7 > 1.5 m/s gave {first}"


def test_rotation_blocks_maybe_landed():
    det = _airborne_detector()
    _, first = _run(det, DT_US, 2_000_000, omega=(math.radians(25.0), 0.0, 0.0), vz_sp=0.7)
    assert "ground_contact" in first and "maybe_landed" not in first, first


def test_failing_condition_drops_landed_at_once():
    det = _airborne_detector()
    t, first = _run(det, DT_US, 2_000_000, vz_sp=0.7)
    assert det.landed, first
    det.update(t, True, STILL, STILL, G_UP_FRD, 0.6, HOVER, math.nan)   # thrust up for takeoff
    assert not det.landed and not det.maybe_landed and not det.ground_contact, vars(det)


def test_disarmed_is_landed_and_freefall_blocks_maybe_landed():
    det = _airborne_detector()
    det.update(DT_US, False, (0.0, 0.0, 3.0), STILL, G_UP_FRD, 0.0, HOVER, math.nan)
    assert det.landed and det.maybe_landed and det.ground_contact, vars(det)
    det = _airborne_detector()
    _, first = _run(det, DT_US, 2_000_000, accel=(0.0, 0.0, -0.5), vz_sp=0.7)   # 0.5 < 2 m/s^2
    assert det.freefall and "maybe_landed" not in first, (det.freefall, first)


def test_hysteresis_rise_time_and_reset():
    h = Hysteresis(10_000)
    assert not h.update(0, True)
    assert not h.update(9_999, True)
    assert h.update(10_000, True)
    assert not h.update(10_001, False)
    assert not h.update(15_000, True) and h.update(25_000, True)
