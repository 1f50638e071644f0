"""The standard closed-loop flight and the figures measured on it.

Profile: disarmed until the estimator reports converged -> arm, 1 s at idle -> 10 m step
climb (position setpoint 10 m above the estimate at arming) flown 8 s in calm air -> the wind
of the condition (if any) rises over 3 s -> 5 s settling -> 10 s hover (measured) -> land at MPC_LAND_SPEED with the horizontal position held -> 3 s on
the ground with the descent setpoint still applied.

Reference frame of the truth: the estimator's local frame is tied to its own sensors (GPS
fix at the origin, baro datum), the truth to the simulator's home. At arming, the offset
truth - estimate is taken as the mapping between the two (it contains the rest height of the
centre of mass and the sensors' errors at that moment). The hover figures then separate
  - hover RMS: truth about the setpoint after removing the mean navigation error of the
    window (what an observer sees as position-hold precision);
  - navigation error: mean |truth - estimate| over the window beyond the arming offset, i.e.
    the GPS and baro drift the estimator cannot observe (bounded separately);
  - control RMS: estimate about the setpoint (what the controllers achieve on their input).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.setpoint import Setpoint
from closed_loop_harness import ClosedLoop
from fleet.flight_metrics import REACH_TOLERANCE_M

CONVERGE_TIMEOUT_S = 40.0
CLIMB_M = 10.0
CLIMB_WINDOW_S = 8.0
CLIMB_TOLERANCE_M = REACH_TOLERANCE_M   # "within 0.3 m of 10 m"
SETTLE_S = 5.0
WIND_RAMP_S = 3.0             # the wind's mean rises from 0 over this time (a gust front)
HOVER_S = 10.0
LAND_TIMEOUT_S = 30.0
ON_GROUND_AFTER_S = 3.0
TOUCHDOWN_WINDOW_STEPS = 50   # 0.2 s of sensor steps before the first ground contact
LANDED_STEADY_M = 0.02        # height band over the last second that counts as resting


@dataclass(frozen=True)
class FlightFigures:
    airframe: str
    condition: str
    converge_s: float
    climb_time_within_s: float      # truth: time after which |error| <= 0.3 m for the rest of the window
    climb_overshoot_m: float        # truth
    climb_final_error_m: float      # truth, at the end of the 8 s window
    climb_est_time_within_s: float  # the same three figures on the estimate (the controllers' input)
    climb_est_overshoot_m: float
    climb_est_final_error_m: float
    climb_nav_error_max_m: float    # max |truth - estimate| (beyond the arming offset) during the climb
    hover_rms_h_m: float
    hover_rms_v_m: float
    nav_error_h_m: float
    nav_error_v_m: float
    control_rms_h_m: float
    control_rms_v_m: float
    hover_max_tilt_deg: float
    touchdown_s: float
    touchdown_speed_m_s: float
    landed_tilt_deg: float
    landed_on_ground: bool          # on the ground at the end, height steady (2 cm) over the last second
    bounce_m: float                 # highest rise above the first-contact height after touchdown
    us_per_step: float

    def report(self) -> str:
        return (f"{self.airframe}/{self.condition}: converged {self.converge_s:.1f} s; climb 10 m within 0.3 m "
                f"after {self.climb_time_within_s:.2f} s, overshoot {self.climb_overshoot_m:.3f} m, error at 8 s "
                f"{self.climb_final_error_m:.3f} m (estimate: {self.climb_est_time_within_s:.2f} s, "
                f"{self.climb_est_overshoot_m:.3f} m, {self.climb_est_final_error_m:.3f} m; navigation error up to "
                f"{self.climb_nav_error_max_m:.3f} m); hover RMS h {self.hover_rms_h_m:.3f} m v {self.hover_rms_v_m:.3f} m "
                f"(control RMS h {self.control_rms_h_m:.3f} v {self.control_rms_v_m:.3f}, navigation error "
                f"h {self.nav_error_h_m:.3f} v {self.nav_error_v_m:.3f}, max tilt {self.hover_max_tilt_deg:.1f} deg); "
                f"touchdown after {self.touchdown_s:.1f} s at {self.touchdown_speed_m_s:.2f} m/s, bounce "
                f"{self.bounce_m:.3f} m, then on ground {self.landed_on_ground} tilt {self.landed_tilt_deg:.1f} deg; "
                f"{self.us_per_step:.0f} us per step")


def _time_within(t_rel: np.ndarray, err: np.ndarray, tol: float) -> float:
    outside = np.nonzero(err > tol)[0]
    if len(outside) == 0:
        return 0.0
    last = outside[-1]
    return math.inf if last + 1 >= len(t_rel) else float(t_rel[last + 1])


def fly_standard_profile(airframe: str, noise: bool, wind_ned_m_s=(0.0, 0.0, 0.0), turbulence_m_s=0.0,
                         seed: int = 1, params: dict | None = None) -> FlightFigures:
    condition = ("noise" if noise else "perfect") + (f", wind {tuple(wind_ned_m_s)} m/s" if any(wind_ned_m_s) else "")
    cl = ClosedLoop(airframe, noise=noise, seed=seed, params=params)
    ground = Setpoint.on_ground_idle()
    converge_s = cl.run_until(lambda: cl.core.estimate.flags.converged, CONVERGE_TIMEOUT_S, ground)
    cl.armed = True
    cl.core.reset_control()
    cl.run(1.0, ground)
    est = cl.core.estimate
    offset = cl.truth().pos_ned_m - est.pos_ned_m      # truth = estimate + offset at arming
    sp = Setpoint.hold([est.pos_ned_m[0], est.pos_ned_m[1], est.pos_ned_m[2] - CLIMB_M])
    ref_truth = sp.pos_ned_m + offset

    i0 = len(cl.log.t_s)
    cl.run(CLIMB_WINDOW_S, sp)
    t, pos, _, est_pos, tilt, on_ground = cl.log.arrays()
    err_z = np.abs(pos[i0:, 2] - ref_truth[2])
    climb_within = _time_within(t[i0:] - t[i0], err_z, CLIMB_TOLERANCE_M)
    overshoot = max(0.0, float(ref_truth[2] - pos[i0:, 2].min()))
    err_est = np.abs(est_pos[i0:, 2] - sp.pos_ned_m[2])
    climb_est_within = _time_within(t[i0:] - t[i0], err_est, CLIMB_TOLERANCE_M)
    est_overshoot = max(0.0, float(sp.pos_ned_m[2] - est_pos[i0:, 2].min()))
    climb_nav = float(np.max(np.abs(pos[i0:, 2] - est_pos[i0:, 2] - offset[2])))

    if any(wind_ned_m_s) or np.any(turbulence_m_s):
        cl.set_wind(wind_ned_m_s, turbulence_m_s, WIND_RAMP_S, seed)
        cl.run(WIND_RAMP_S, sp)
    cl.run(SETTLE_S, sp)
    i1 = len(cl.log.t_s)
    cl.run(HOVER_S, sp)
    t, pos, _, est_pos, tilt, on_ground = cl.log.arrays()
    p, pe = pos[i1:], est_pos[i1:]
    nav = (p - pe - offset).mean(axis=0)               # drift of the navigation error since arming
    dev = p - ref_truth - nav
    ctrl = pe - sp.pos_ned_m

    land = Setpoint(pos_ned_m=np.array([sp.pos_ned_m[0], sp.pos_ned_m[1], np.nan]),
                    vel_ned_m_s=np.array([0.0, 0.0, cl.core.params["MPC_LAND_SPEED"]]))
    touchdown_s = cl.run_until(lambda: cl.truth().on_ground, LAND_TIMEOUT_S, land)
    touchdown_speed = max(float(v[2]) for v in cl.log.vel[-TOUCHDOWN_WINDOW_STEPS:])
    i2 = len(cl.log.t_s) - 1
    cl.run(ON_GROUND_AFTER_S, land)
    _, pos_all, _, _, tilt_all, on_ground_all = cl.log.arrays()
    z_after = pos_all[i2:, 2]
    bounce = max(0.0, float(z_after[0] - z_after.min()))
    last_s = z_after[-int(1.0 / 0.004):]
    settled = bool(on_ground_all[-1]) and float(np.max(np.abs(last_s - last_s[-1]))) <= LANDED_STEADY_M
    return FlightFigures(
        airframe=airframe, condition=condition, converge_s=converge_s, climb_time_within_s=climb_within,
        climb_overshoot_m=overshoot, climb_final_error_m=float(err_z[-1]),
        climb_est_time_within_s=climb_est_within, climb_est_overshoot_m=est_overshoot,
        climb_est_final_error_m=float(err_est[-1]), climb_nav_error_max_m=climb_nav,
        hover_rms_h_m=float(np.sqrt(np.mean(np.sum(dev[:, :2] ** 2, axis=1)))),
        hover_rms_v_m=float(np.sqrt(np.mean(dev[:, 2] ** 2))),
        nav_error_h_m=float(np.hypot(nav[0], nav[1])), nav_error_v_m=float(abs(nav[2])),
        control_rms_h_m=float(np.sqrt(np.mean(np.sum(ctrl[:, :2] ** 2, axis=1)))),
        control_rms_v_m=float(np.sqrt(np.mean(ctrl[:, 2] ** 2))),
        hover_max_tilt_deg=float(tilt[i1:].max()), touchdown_s=touchdown_s, touchdown_speed_m_s=touchdown_speed,
        landed_tilt_deg=float(tilt_all[-1]), landed_on_ground=settled, bounce_m=bounce,
        us_per_step=cl.us_per_step)


TRANSIT_M = 25.0            # north and back
TRANSIT_SPEED_M_S = 5.0     # horizontal speed limit of the setpoint (a typical mission cruise)
TRANSIT_LEG_S = 12.0        # time given to each leg (5 s at speed plus acceleration and settling)


@dataclass(frozen=True)
class TransitFigures:
    airframe: str
    max_nav_error_h_m: float     # max horizontal |truth - estimate| beyond the arming offset
    arrival_error_m: float       # horizontal truth error at the end of each leg (worst), nav offset removed
    back_home_error_m: float     # horizontal truth distance from the start after the return leg
    max_tilt_deg: float
    max_speed_m_s: float

    def report(self) -> str:
        return (f"{self.airframe}/transit {TRANSIT_M:.0f} m at {TRANSIT_SPEED_M_S:.0f} m/s and back: max navigation "
                f"error {self.max_nav_error_h_m:.2f} m, arrival error {self.arrival_error_m:.2f} m, back home within "
                f"{self.back_home_error_m:.2f} m, max tilt {self.max_tilt_deg:.1f} deg, max speed "
                f"{self.max_speed_m_s:.2f} m/s")


def fly_transit(airframe: str, seed: int = 1) -> TransitFigures:
    """Take off to 5 m, fly 25 m north at 5 m/s, then back, with default sensor noise."""
    cl = ClosedLoop(airframe, noise=True, seed=seed)
    ground = Setpoint.on_ground_idle()
    cl.run_until(lambda: cl.core.estimate.flags.converged, CONVERGE_TIMEOUT_S, ground)
    cl.armed = True
    cl.core.reset_control()
    cl.run(1.0, ground)
    est = cl.core.estimate
    offset = cl.truth().pos_ned_m - est.pos_ned_m
    start = est.pos_ned_m.copy()
    start[2] -= 5.0
    cl.run(8.0, Setpoint.hold(start))
    i0 = len(cl.log.t_s)
    arrival = []
    for north in (TRANSIT_M, 0.0):
        target = start + np.array([north, 0.0, 0.0])
        cl.run(TRANSIT_LEG_S, Setpoint(pos_ned_m=target, vel_ned_m_s=np.zeros(3), max_speed_xy_m_s=TRANSIT_SPEED_M_S))
        _, pos, _, est_pos, _, _ = cl.log.arrays()
        nav = pos[-1] - est_pos[-1] - offset
        arrival.append(float(np.hypot(*(pos[-1] - target - offset - nav)[:2])))
    _, pos, vel, est_pos, tilt, _ = cl.log.arrays()
    nav_err = pos[i0:] - est_pos[i0:] - offset
    home = pos[-1] - start - offset
    return TransitFigures(
        airframe=airframe, max_nav_error_h_m=float(np.max(np.hypot(nav_err[:, 0], nav_err[:, 1]))),
        arrival_error_m=max(arrival), back_home_error_m=float(np.hypot(home[0], home[1])),
        max_tilt_deg=float(tilt[i0:].max()), max_speed_m_s=float(np.max(np.hypot(vel[i0:, 0], vel[i0:, 1]))))
