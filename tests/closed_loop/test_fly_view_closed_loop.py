"""QGroundControl's Fly-view actions flown closed loop (commander + navigator + real flight core on
the simulator's physics and sensors, quad_x, default noise, in process), measured on the
simulator's ground truth:

- takeoff to an altitude below home + MIS_TAKEOFF_ALT climbs to MIS_TAKEOFF_ALT;
- a reposition without a location (QGC's Change Altitude) changes only the altitude;
- an orbit of radius 10 m at 3 m/s, nose to the centre: radius error, speed, yaw toward the centre;
- DO_CHANGE_SPEED during a long reposition changes the ground speed.

The commander flies in the estimate's frame; positions asked for in it are mapped onto the truth
by the offset truth - estimate when the manoeuvre starts (the simulated GPS wanders ~0.3 m a
minute, which no estimator sees).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from commander_flight import Flight

NAN = math.nan
CHECKS_TIMEOUT_S = 60.0
ARM_AFTER_READY_S = 2.0          # as the demo flight: the estimate settles a little after the checks pass
TAKEOFF_ASKED_M = 1.0            # below MIS_TAKEOFF_ALT (2.5 m, PX4 mission_params.c)
ALTITUDE_TOLERANCE_M = 0.3       # truth height against MIS_TAKEOFF_ALT after settling
TRUTH_DRIFT_BOUND_M = 1.0        # m: the navigator's drift plus the GPS error's wander over the climb
DRIFT_BOUND_M = 0.3              # m: horizontal drift of an altitude-only reposition in the estimate's frame
ORBIT_RADIUS_M, ORBIT_SPEED_M_S = 10.0, 3.0
ORBIT_RADIUS_RMS_M = 0.5         # brief: radius error RMS (ground truth)
ORBIT_SPEED_TOLERANCE = 0.10     # brief: speed within 10 %
ORBIT_YAW_BOUND_DEG = 10.0       # brief: nose toward the centre within 10 deg
ORBIT_MEASURE_S = 25.0           # more than one lap (2 pi 10 m / 3 m/s = 21 s)
SPEED_TOLERANCE = 0.10           # brief: ground speed within 10 % of the DO_CHANGE_SPEED value
NEW_SPEED_M_S = 8.0              # from MPC_XY_CRUISE 5 m/s
SETTLE_S = 4.0


def _airborne(height_m: float) -> Flight:
    f = Flight()
    f.until(lambda: f.cmd.home is not None and f.cmd.status.checks_ok, CHECKS_TIMEOUT_S, "arming checks pass")
    f.run(ARM_AFTER_READY_S)
    assert f.cmd.request_arm().ok, f.log[-3:]
    assert f.cmd.request_takeoff_above_home(height_m).ok, f.log[-3:]
    f.until(lambda: f.cmd.mode_name == "AUTO.LOITER", 30.0, "takeoff complete")
    f.run(2.0)
    return f


def _offset_truth_minus_estimate(f: Flight) -> np.ndarray:
    return f.loop.truth().pos_ned_m - f.loop.core.estimate.pos_ned_m


def _truth_height_m(f: Flight, home_truth_d: float) -> float:
    return home_truth_d - float(f.loop.truth().pos_ned_m[2])


def _yaw_rad(q) -> float:
    return math.atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] ** 2 + q[3] ** 2))


# ---------------------------------------------------------------- takeoff below the minimum
@lru_cache(maxsize=None)
def takeoff_below_minimum() -> tuple[float, tuple[str, ...]]:
    """(truth height above home after the takeoff settled, event texts)."""
    f = Flight()
    f.until(lambda: f.cmd.home is not None and f.cmd.status.checks_ok, CHECKS_TIMEOUT_S, "arming checks pass")
    f.run(ARM_AFTER_READY_S)
    assert f.cmd.request_arm().ok, f.log[-3:]
    home_truth_d = float(f.loop.truth().pos_ned_m[2])
    assert f.cmd.request_takeoff(f.cmd.home.alt_m + TAKEOFF_ASKED_M).ok, f.log[-3:]
    f.until(lambda: f.cmd.mode_name == "AUTO.LOITER", 30.0, "takeoff complete")
    f.run(SETTLE_S)
    height = _truth_height_m(f, home_truth_d)
    print(f"\ntakeoff asked {TAKEOFF_ASKED_M} m above home: truth height {height:.2f} m after {SETTLE_S} s of hold")
    return height, tuple(text for _, text in f.log)


def test_takeoff_below_the_minimum_reaches_mis_takeoff_alt():
    height, events = takeoff_below_minimum()
    assert "Using minimum takeoff altitude: 2.50 m" in events, events
    assert abs(height - 2.5) <= ALTITUDE_TOLERANCE_M, f"truth height {height:.2f} m, MIS_TAKEOFF_ALT 2.5 m"


# ---------------------------------------------------------------- altitude-only reposition
@lru_cache(maxsize=None)
def altitude_change() -> tuple[float, float, float, float]:
    """(max horizontal drift m in truth, the same in the estimate's frame, final height m above
    home, asked height m). The truth drift also holds how far the GPS error wanders meanwhile
    (tenths of a metre over the 20 s); the estimate's is what the navigator kept."""
    f = _airborne(5.0)
    home_truth_d = float(f.cmd.home.pos_ned_m[2] + _offset_truth_minus_estimate(f)[2])
    start = f.loop.truth().pos_ned_m.copy()
    est_start = np.array(f.loop.core.estimate.pos_ned_m)
    i0 = len(f.loop.log.t_s)
    asked_m = 12.0
    assert f.cmd.request_reposition(NAN, NAN, f.cmd.home.alt_m + asked_m).ok, f.log[-3:]
    f.until(lambda: f.cmd.status.nav_phase == "hold", 20.0, "altitude reached")
    f.run(SETTLE_S)
    pos = np.asarray(f.loop.log.pos[i0:])
    est = np.asarray(f.loop.log.est_pos[i0:])
    drift = float(np.max(np.hypot(pos[:, 0] - start[0], pos[:, 1] - start[1])))
    est_drift = float(np.max(np.hypot(est[:, 0] - est_start[0], est[:, 1] - est_start[1])))
    height = _truth_height_m(f, home_truth_d)
    print(f"\naltitude-only reposition 5 -> {asked_m} m: horizontal drift at most {drift:.2f} m (truth), "
          f"{est_drift:.2f} m (estimate), height {height:.2f} m")
    return drift, est_drift, height, asked_m


def test_reposition_without_a_location_changes_only_the_altitude():
    drift, est_drift, height, asked = altitude_change()
    assert est_drift < DRIFT_BOUND_M, f"horizontal drift {est_drift:.2f} m in the estimate's frame"
    assert drift < TRUTH_DRIFT_BOUND_M, f"horizontal drift {drift:.2f} m in truth"
    assert abs(height - asked) <= ALTITUDE_TOLERANCE_M + 0.2, f"height {height:.2f} m, asked {asked} m"


# ---------------------------------------------------------------- orbit
@dataclass(frozen=True)
class OrbitFigures:
    radius_rms_m: float          # truth distance to the truth centre minus the radius, RMS
    radius_max_err_m: float
    speed_mean_m_s: float        # truth horizontal speed
    speed_min_m_s: float
    speed_max_m_s: float
    yaw_err_max_deg: float       # nose against the direction of the centre, truth
    yaw_err_mean_deg: float
    approach_s: float            # from the command to "on the circle"
    laps: float

    def report(self) -> str:
        return (f"orbit r {ORBIT_RADIUS_M} m at {ORBIT_SPEED_M_S} m/s: radius error RMS {self.radius_rms_m:.3f} m "
                f"(max {self.radius_max_err_m:.2f} m), speed {self.speed_mean_m_s:.2f} m/s "
                f"({self.speed_min_m_s:.2f}..{self.speed_max_m_s:.2f}), yaw to centre error mean "
                f"{self.yaw_err_mean_deg:.1f} deg, max {self.yaw_err_max_deg:.1f} deg; on the circle "
                f"{self.approach_s:.1f} s after the command; {self.laps:.2f} laps measured")


@lru_cache(maxsize=None)
def orbit() -> OrbitFigures:
    f = _airborne(10.0)
    est = f.loop.core.estimate
    centre_est = est.pos_ned_m + np.array([15.0, 0.0, 0.0])
    lat, lon, _ = est.origin.to_geodetic(centre_est)
    t_cmd = f.t_s
    result = f.cmd.request_orbit(ORBIT_RADIUS_M, ORBIT_SPEED_M_S, 0.0, lat, lon, NAN)
    assert result.ok and f.cmd.mode_name == "POSCTL.ORBIT", (result, f.log[-3:])
    f.until(lambda: not f.cmd._nav._orbit.approaching, 30.0, "on the circle")
    approach_s = f.t_s - t_cmd
    f.run(SETTLE_S)
    centre_truth = centre_est + _offset_truth_minus_estimate(f)
    dist, speed, yaw_err, angle = [], [], [], []
    for _ in range(int(round(ORBIT_MEASURE_S * 250))):
        f.step()
        truth = f.loop.truth()
        d = truth.pos_ned_m - centre_truth
        dist.append(math.hypot(d[0], d[1]))
        speed.append(math.hypot(truth.vel_ned_m_s[0], truth.vel_ned_m_s[1]))
        toward = math.atan2(-d[1], -d[0])
        yaw_err.append(math.degrees((_yaw_rad(truth.q_ned_frd) - toward + math.pi) % (2 * math.pi) - math.pi))
        angle.append(math.atan2(d[1], d[0]))
    err = np.asarray(dist) - ORBIT_RADIUS_M
    yaw = np.asarray(yaw_err)
    laps = float((np.unwrap(angle)[-1] - angle[0]) / (2 * math.pi))
    figures = OrbitFigures(float(np.sqrt(np.mean(err ** 2))), float(np.max(np.abs(err))), float(np.mean(speed)),
                           float(np.min(speed)), float(np.max(speed)), float(np.max(np.abs(yaw))),
                           float(np.mean(yaw)), approach_s, laps)
    print("\n" + figures.report())
    return figures


def test_orbit_radius_error_in_ground_truth():
    f = orbit()
    assert f.radius_rms_m <= ORBIT_RADIUS_RMS_M, f.report()
    assert f.laps > 1.0, f"clockwise (positive radius), at least one lap: {f.report()}"


def test_orbit_speed_within_ten_percent():
    f = orbit()
    assert abs(f.speed_mean_m_s - ORBIT_SPEED_M_S) <= ORBIT_SPEED_TOLERANCE * ORBIT_SPEED_M_S, f.report()
    assert f.speed_min_m_s >= (1 - 1.5 * ORBIT_SPEED_TOLERANCE) * ORBIT_SPEED_M_S, f.report()


def test_orbit_nose_toward_the_centre():
    f = orbit()
    assert f.yaw_err_max_deg <= ORBIT_YAW_BOUND_DEG, f.report()


# ---------------------------------------------------------------- DO_CHANGE_SPEED
@lru_cache(maxsize=None)
def change_speed() -> tuple[float, float]:
    """(mean truth ground speed before, after the change) over SETTLE_S windows."""
    f = _airborne(5.0)
    est = f.loop.core.estimate
    lat, lon, _ = est.origin.to_geodetic(est.pos_ned_m + np.array([300.0, 0.0, 0.0]))
    assert f.cmd.request_reposition(lat, lon).ok, f.log[-3:]
    f.run(12.0)                                  # at MPC_XY_CRUISE
    i0 = len(f.loop.log.t_s)
    f.run(SETTLE_S)
    before = float(np.mean(np.hypot(*np.asarray(f.loop.log.vel[i0:])[:, :2].T)))
    assert f.cmd.request_change_speed(NEW_SPEED_M_S).ok, f.log[-3:]
    f.run(SETTLE_S)                              # accelerate
    i1 = len(f.loop.log.t_s)
    f.run(SETTLE_S)
    after = float(np.mean(np.hypot(*np.asarray(f.loop.log.vel[i1:])[:, :2].T)))
    assert f.cmd.status.nav_phase == "reposition", "still on the way"
    print(f"\nDO_CHANGE_SPEED during a reposition: ground speed {before:.2f} m/s at MPC_XY_CRUISE 5 m/s, "
          f"{after:.2f} m/s after the change to {NEW_SPEED_M_S} m/s (truth, {SETTLE_S} s means)")
    return before, after


def test_change_speed_during_a_long_reposition():
    before, after = change_speed()
    assert abs(before - 5.0) <= SPEED_TOLERANCE * 5.0, f"before {before:.2f} m/s"
    assert abs(after - NEW_SPEED_M_S) <= SPEED_TOLERANCE * NEW_SPEED_M_S, f"after {after:.2f} m/s"
