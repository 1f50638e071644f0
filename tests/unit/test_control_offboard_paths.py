"""The cascade's offboard paths (autopilot/control/cascade.py): an attitude setpoint enters at
attitude control with its collective along its body -z axis, a body-rate setpoint at rate control
(as given: MC_*RATE_MAX bounds the attitude controller's output only); an axis with only an
acceleration flies its feed-forward alone; a NaN yaw with a yaw rate turns instead of holding; and what Setpoint refuses."""
from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.airframe import load_autopilot_airframe
from autopilot.commander.offboard_signal import OffboardSetpoint
from autopilot.control.allocation import Allocator
from autopilot.control.cascade import ControlCascade
from autopilot.estimator.layout import N_NAV, NAV_ACCEL_NED_M_S2, NAV_Q_NED_FRD, NAV_VEL_NED_M_S
from autopilot.flight_core import resolve_params
from autopilot.setpoint import UNIT_QUATERNION_TOLERANCE, Setpoint

AIRFRAME = load_autopilot_airframe("quad_x")
PARAMS = resolve_params(AIRFRAME, {})


class State:
    """What the cascade reads of the estimate: the nav array (estimator/layout.py NAV_*)."""

    def __init__(self, yaw_rad: float = 0.0) -> None:
        self.nav = np.zeros(N_NAV)
        self.set_yaw(yaw_rad)

    def set_yaw(self, yaw_rad: float) -> None:
        self.nav[NAV_Q_NED_FRD:NAV_Q_NED_FRD + 4] = (math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2))


def run(setpoint: Setpoint, state: State | None = None, steps: int = 1, cascade: ControlCascade | None = None):
    cascade = cascade or ControlCascade(AIRFRAME, Allocator(AIRFRAME), PARAMS)
    state = state or State()
    controls = np.zeros(16)
    for k in range(steps):
        cascade.run(4000 * (k + 1), state, setpoint, True, controls)
    return cascade.snapshot(), cascade


def test_an_attitude_setpoint_tilts_the_thrust_and_asks_the_rates_toward_it():
    roll = math.radians(10.0)
    q = np.array([math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0])
    out, _ = run(Setpoint(q_ned_frd=q, thrust=0.6))
    np.testing.assert_allclose(out.q_sp_ned_frd, q, atol=1e-12)
    assert out.collective_thrust == pytest.approx(0.6), out.collective_thrust
    # body -z of a 10 deg right roll, in NED: (0, sin 10 deg, -cos 10 deg) (east and up)
    np.testing.assert_allclose(out.thrust_sp_ned, 0.6 * np.array([0.0, math.sin(roll), -math.cos(roll)]), atol=1e-12)
    assert out.rate_sp_frd_rad_s[0] > 0.5 and abs(out.rate_sp_frd_rad_s[1]) < 1e-9, out.rate_sp_frd_rad_s
    assert all(math.isnan(v) for v in (*out.vel_sp_ned_m_s, *out.accel_sp_ned_m_s2)), "no outer loops"
    assert out.roll_sp_rad == pytest.approx(roll)


def test_an_attitude_setpoints_yaw_rate_is_a_feed_forward():
    level = np.array([1.0, 0.0, 0.0, 0.0])
    out, _ = run(Setpoint(q_ned_frd=level, thrust=0.5, yawspeed_rad_s=0.4))
    assert out.rate_sp_frd_rad_s[2] == pytest.approx(0.4), out.rate_sp_frd_rad_s


def test_a_body_rate_setpoint_is_flown_as_given_beyond_mc_rate_max():
    out, _ = run(Setpoint(rate_frd_rad_s=np.array([0.2, -0.1, 0.3]), thrust=0.45))
    np.testing.assert_allclose(out.rate_sp_frd_rad_s, [0.2, -0.1, 0.3])
    assert out.collective_thrust == pytest.approx(0.45) and out.q_sp_ned_frd[0] == pytest.approx(1.0)
    # PX4: MC_*RATE_MAX limits the attitude controller's output only; ACRO's 720 deg/s and an offboard
    # client's rates reach the rate controller unlimited (attitude_control.py docstring)
    fast = np.radians([700.0, -500.0, -530.0])
    assert np.all(np.abs(fast) > np.radians([PARAMS["MC_ROLLRATE_MAX"], PARAMS["MC_PITCHRATE_MAX"],
                                             PARAMS["MC_YAWRATE_MAX"]]))
    out, _ = run(Setpoint(rate_frd_rad_s=fast, thrust=0.45))
    np.testing.assert_allclose(out.rate_sp_frd_rad_s, fast, err_msg="rates beyond MC_*RATE_MAX passed as given")
    assert out.torque_sp_frd_nm[0] > 0.0, "a positive roll rate error gives a positive roll torque"


def test_thrust_is_the_collective_and_at_mpc_thr_min_flags_it():
    out, _ = run(Setpoint(rate_frd_rad_s=np.zeros(3), thrust=0.05))
    assert out.collective_thrust == pytest.approx(0.05) and out.thrust_at_min, "below MPC_THR_MIN 0.12"


def test_an_acceleration_only_axis_flies_the_feed_forward_alone():
    # moving north at 2 m/s and accelerating (-0.8, 0.3) m/s^2 (what a D term would act on), the
    # velocity integrator wound up by a velocity phase; then 1 m/s^2 north and nothing else
    # horizontally, z held by velocity 0: north and east are the feed-forward exactly (PX4
    # PositionControl::_velocityControl drops the NaN PID term), the quad_x rotors' in-plane force
    # being zero; the integrator is held meanwhile
    state = State()
    state.nav[NAV_VEL_NED_M_S] = 2.0
    state.nav[NAV_ACCEL_NED_M_S2:NAV_ACCEL_NED_M_S2 + 2] = (-0.8, 0.3)
    stop = Setpoint(vel_ned_m_s=np.zeros(3))
    settled = 250                     # 1 s: the D term's low-pass (MPC_VELD_LP 5 Hz) has settled
    braked, cascade = run(stop, state, steps=settled)
    assert braked.accel_sp_ned_m_s2[0] < -3.0, f"with a velocity setpoint the same state brakes: {braked.accel_sp_ned_m_s2}"
    sp = Setpoint(acc_ned_m_s2=np.array([1.0, 0.0, math.nan]), vel_ned_m_s=np.array([math.nan, math.nan, 0.0]))
    out, _ = run(sp, state, steps=50, cascade=cascade)
    assert math.isnan(out.vel_sp_ned_m_s[0]) and math.isnan(out.vel_sp_ned_m_s[1]), out.vel_sp_ned_m_s
    np.testing.assert_allclose(out.accel_sp_ned_m_s2[:2], [1.0, 0.0], atol=1e-9,
                               err_msg="no P, I or D term on an acceleration-controlled axis")
    again, _ = run(stop, state, steps=1, cascade=cascade)
    first, _ = run(stop, state, steps=settled + 1)
    np.testing.assert_allclose(again.accel_sp_ned_m_s2, first.accel_sp_ned_m_s2, atol=1e-9,
                               err_msg="the integrator was held: velocity control resumes where it stopped")


def test_a_nan_yaw_with_a_yaw_rate_turns_instead_of_holding():
    state = State(0.0)
    cascade = None
    held = Setpoint(vel_ned_m_s=np.zeros(3))
    out, cascade = run(held, state)
    state.set_yaw(0.5)
    out, _ = run(held, state, cascade=cascade)
    assert out.yaw_sp_rad == pytest.approx(0.0), "NaN yaw alone: the yaw of the moment it became NaN is held"
    turning = Setpoint(vel_ned_m_s=np.zeros(3), yawspeed_rad_s=0.3)
    out, _ = run(turning, state, cascade=cascade)
    assert out.yaw_sp_rad == pytest.approx(0.5) and out.rate_sp_frd_rad_s[2] == pytest.approx(0.3, abs=1e-9), \
        (out.yaw_sp_rad, out.rate_sp_frd_rad_s)


@pytest.mark.parametrize("kwargs, field", [
    (dict(q_ned_frd=np.array([1.0, 0.0, 0.0])), "q_ned_frd"),
    (dict(q_ned_frd=np.array([1.0, math.nan, 0.0, 0.0]), thrust=0.5), "q_ned_frd"),
    (dict(q_ned_frd=np.array([0.5, 0.0, 0.0, 0.0]), thrust=0.5), "unit quaternion"),
    (dict(q_ned_frd=np.array([1.0, 0.0, 0.0, 0.0])), "thrust"),
    (dict(rate_frd_rad_s=np.zeros(3), thrust=1.5), "thrust"),
    (dict(rate_frd_rad_s=np.array([0.0, math.inf, 0.0]), thrust=0.5), "rate_frd_rad_s"),
    (dict(thrust=math.inf), "thrust"),
])
def test_setpoint_refuses_broken_attitude_fields(kwargs, field):
    with pytest.raises(ValueError, match=field):
        Setpoint(**kwargs)


@pytest.mark.parametrize("make", [lambda q: Setpoint(q_ned_frd=np.array(q), thrust=0.5).q_ned_frd,
                                  lambda q: OffboardSetpoint(q_ned_frd=q, thrust=0.5).q_ned_frd])
def test_one_quaternion_tolerance_normalises_within_and_refuses_beyond(make):
    inside = (1.0 + 0.9 * UNIT_QUATERNION_TOLERANCE, 0.0, 0.0, 0.0)
    np.testing.assert_allclose(make(inside), (1.0, 0.0, 0.0, 0.0), atol=1e-12)
    with pytest.raises(ValueError, match="unit quaternion"):
        make((1.0 + 1.1 * UNIT_QUATERNION_TOLERANCE, 0.0, 0.0, 0.0))
