"""Return and land after a horizontal move, closed loop (commander + navigator + real flight core
on the simulator's physics and sensors, default noise, in process).

Flight: converge -> arm -> take off to 5 m -> reposition 15 m north at 5 m/s (the navigator's
reposition task, MAV_CMD_DO_REPOSITION) -> then either Return (climb to RTL_RETURN_ALT, fly home,
descend to RTL_DESCEND_ALT, land at home) or a plain Land where the vehicle stopped.

Positions are compared in the truth frame: the estimate's frame maps onto it by the offset
truth - estimate at arming (see flight_profile.py); "home" is the truth position at arming.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pytest

from commander_flight import Flight
from fleet.flight_metrics import CALM_AIR_BOUNDS

MOVE_NORTH_M = 15.0
MOVE_SPEED_M_S = 5.0
TAKEOFF_M = 5.0
LAND_ERROR_M = CALM_AIR_BOUNDS.landing_distance_m   # within 0.5 m of home (Return) / of the stopping point (Land)
NAV_ERROR_M = 1.5             # |truth - estimate| beyond the arming offset, anywhere in the flight
SPEED_MARGIN = 1.15           # the reposition's 5 m/s, overshoot allowed
RETURN_ALT_TOLERANCE_M = 1.0  # Return's climb ends within NAV_MC_ALT_RAD (0.8 m) of RTL_RETURN_ALT
DETECT_AFTER_TOUCHDOWN_S = 2.5   # brief: "within ~1-2 s of touchdown" (measured 1.05 s, 2.03 s with an IMU sampling instantaneously)
# The reposition and Return's leg home fly smooth, jerk-limited paths with acceleration feed-forward
# (navigator/path_smoothing.py) that brake into the point: measured 0.03 m past it (issue 9 asks
# <= 0.5 m; with the former carrot and no acceleration feed-forward it was 1.8 m).
OVERSHOOT_M = 0.2
SETTLE_S = 5.0                # held at the reposition target this long before it is measured


@dataclass(frozen=True)
class MoveFigures:
    max_speed_m_s: float           # truth, horizontal, during the reposition
    arrival_error_m: float         # estimate's distance from the reposition target after SETTLE_S of hold
    max_nav_error_m: float         # horizontal |truth - estimate - offset| over the whole flight
    max_height_m: float            # truth, above home
    landing_error_m: float         # truth horizontal distance from the landing reference
    landing_error_est_m: float     # the same in the estimate's frame (what the controllers saw)
    nav_error_landed_m: float      # horizontal |truth - estimate - offset| on the ground at the end
    overshoot_m: float             # how far past the reposition target the vehicle went (estimate)
    return_overshoot_m: float      # how far past home, along the leg home, Return went before landing (estimate; NaN: no Return)
    touchdown_s: float             # first truth ground contact after the landing began
    detected_s: float              # "Landing detected"
    disarmed_s: float              # "Disarmed (auto: landed)"
    phases: tuple[str, ...]        # navigator phases in the order they were seen

    def report(self) -> str:
        return (f"reposition max speed {self.max_speed_m_s:.2f} m/s, arrival error {self.arrival_error_m:.2f} m; "
                f"max height {self.max_height_m:.1f} m; max navigation error {self.max_nav_error_m:.2f} m; landing "
                f"{self.landing_error_m:.2f} m from the reference ({self.landing_error_est_m:.2f} m in the estimate, "
                f"navigation error there {self.nav_error_landed_m:.2f} m); overshoot {self.overshoot_m:.2f} m, past home "
                f"{self.return_overshoot_m:.2f} m; touchdown at {self.touchdown_s:.2f} s, landing "
                f"detected {self.detected_s - self.touchdown_s:.2f} s later, disarmed "
                f"{self.disarmed_s - self.detected_s:.2f} s after that; phases {' > '.join(self.phases)}")


def _fly(then: str) -> MoveFigures:
    f = Flight()
    f.wait_ready()
    assert f.cmd.request_arm().ok, f.log[-3:]
    est = f.loop.core.estimate
    offset = f.loop.truth().pos_ned_m - est.pos_ned_m          # truth = estimate + offset
    home_truth = f.loop.truth().pos_ned_m.copy()
    i_armed = len(f.loop.log.t_s)
    assert f.cmd.request_takeoff_above_home(TAKEOFF_M).ok
    f.until(lambda: f.cmd.mode_name == "AUTO.LOITER", 20.0, "takeoff complete")
    f.run(2.0)

    target_est = f.loop.core.estimate.pos_ned_m + np.array([MOVE_NORTH_M, 0.0, 0.0])
    lat, lon, _ = f.loop.core.estimate.origin.to_geodetic(target_est)
    i_move = len(f.loop.log.t_s)
    result = f.cmd.request_reposition(lat, lon, math.nan, MOVE_SPEED_M_S)
    assert result.ok, result
    f.until(lambda: f.cmd.status.nav_phase == "hold", 15.0, "reposition reached")
    f.run(SETTLE_S)
    _, pos, vel, est_pos, _, _ = f.loop.log.arrays()
    max_speed = float(np.max(np.hypot(vel[i_move:, 0], vel[i_move:, 1])))
    arrival = float(np.hypot(*(est_pos[-1] - target_est)[:2]))
    overshoot = float(np.max(est_pos[i_move:, 0] - target_est[0]))

    phases = [f.cmd.status.nav_phase]
    if then == "rtl":
        assert f.cmd.request_rtl().ok, f.log[-3:]
        reference, reference_est = home_truth, home_truth - offset
    else:
        assert f.cmd.request_land().ok, f.log[-3:]
        reference, reference_est = pos[-1].copy(), est_pos[-1].copy()     # where it stopped
    t_land_cmd = f.t_s
    phases.append(f.cmd.status.nav_phase)
    touchdown_s = math.nan
    leg_home = []                  # log indices of Return's leg home and of its descent
    while f.cmd.armed:
        if f.t_s - t_land_cmd > 150.0:
            raise AssertionError(f"not disarmed within 150 s after the {then}; phase {f.cmd.status.nav_phase}, "
                                 f"alt {f.alt_m:.2f} m, events {f.log[-6:]}")
        f.step()
        phase = f.cmd.status.nav_phase
        if phase != phases[-1]:
            phases.append(phase)
        if phase in ("rtl_return", "rtl_descend"):
            leg_home.append(len(f.loop.log.t_s) - 1)
        if math.isnan(touchdown_s) and f.loop.truth().on_ground and f.cmd.status.nav_phase in ("land", "rtl_land"):
            touchdown_s = f.t_s
    _, pos, _, est_pos, _, _ = f.loop.log.arrays()
    nav = pos[i_armed:] - est_pos[i_armed:] - offset
    return_overshoot = math.nan
    if leg_home:
        home_est = (home_truth - offset)[:2]
        u = home_est - est_pos[leg_home[0], :2]
        u /= np.linalg.norm(u)
        return_overshoot = float(max(0.0, np.max((est_pos[leg_home, :2] - home_est) @ u)))
    detected = f.event_time("Landing detected", t_land_cmd)
    disarmed = f.event_time("Disarmed (auto: landed)", t_land_cmd)
    assert detected is not None and disarmed is not None, f.log[-8:]
    return MoveFigures(
        max_speed_m_s=max_speed, arrival_error_m=arrival,
        max_nav_error_m=float(np.max(np.hypot(nav[:, 0], nav[:, 1]))),
        max_height_m=float(np.max(home_truth[2] - pos[i_armed:, 2])),
        landing_error_m=float(np.hypot(*(pos[-1] - reference)[:2])),
        landing_error_est_m=float(np.hypot(*(est_pos[-1] - reference_est)[:2])),
        nav_error_landed_m=float(np.hypot(nav[-1, 0], nav[-1, 1])), overshoot_m=overshoot,
        return_overshoot_m=return_overshoot,
        touchdown_s=touchdown_s, detected_s=detected, disarmed_s=disarmed, phases=tuple(phases))


@lru_cache(maxsize=None)
def flown(then: str) -> MoveFigures:
    figures = _fly(then)
    print(f"\n{then}: {figures.report()}")
    return figures


@pytest.mark.parametrize("then", ["rtl", "land"])
def test_reposition_15_m_north_at_5_m_s(then):
    f = flown(then)
    assert f.max_speed_m_s <= MOVE_SPEED_M_S * SPEED_MARGIN, f.report()
    assert f.max_speed_m_s >= 0.9 * MOVE_SPEED_M_S, f"never reached the cruise speed: {f.report()}"
    assert f.arrival_error_m <= LAND_ERROR_M, f.report()
    assert f.overshoot_m <= OVERSHOOT_M, f.report()


def test_rtl_climbs_to_the_return_altitude_and_lands_at_home():
    from autopilot.commander.params import PARAMS
    return_alt = next(p.default for p in PARAMS if p.name == "RTL_RETURN_ALT")
    f = flown("rtl")
    # RTL_LAND_DELAY 0: the loiter at RTL_DESCEND_ALT ends within the step it starts
    assert f.phases[:5] == ("hold", "rtl_climb", "rtl_return", "rtl_descend", "rtl_land"), f.report()
    assert abs(f.max_height_m - return_alt) <= RETURN_ALT_TOLERANCE_M, f"RTL_RETURN_ALT {return_alt} m: {f.report()}"
    assert f.return_overshoot_m <= OVERSHOOT_M, f.report()
    _assert_landed_on_reference(f)


def _assert_landed_on_reference(f: MoveFigures) -> None:
    """Within LAND_ERROR_M of the reference as the estimator knows it, and in truth up to the
    navigation error there (the simulated GPS wanders ~0.3 m per axis a minute: no estimator sees it)."""
    assert f.landing_error_est_m <= LAND_ERROR_M, f.report()
    assert f.landing_error_m <= LAND_ERROR_M + f.nav_error_landed_m, f.report()


@pytest.mark.parametrize("then", ["rtl", "land"])
def test_navigation_holds_through_the_flight(then):
    f = flown(then)
    assert f.max_nav_error_m <= NAV_ERROR_M, f.report()


def test_plain_land_after_the_move_lands_where_it_stopped():
    f = flown("land")
    assert f.phases[:2] == ("hold", "land"), f.report()
    _assert_landed_on_reference(f)


@pytest.mark.parametrize("then", ["rtl", "land"])
def test_landing_detected_soon_after_touchdown(then):
    f = flown(then)
    delay_s = f.detected_s - f.touchdown_s
    assert 0.0 < delay_s <= DETECT_AFTER_TOUCHDOWN_S, f.report()
    assert abs(f.disarmed_s - f.detected_s - 2.0) <= 0.05, f"COM_DISARM_LAND 2 s: {f.report()}"

