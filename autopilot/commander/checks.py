"""Preflight (arming) checks: each a named pass/fail with a short message.

The commander runs them in this order and refuses arming with the first failing one named:
"Arming denied: <name>: <message>". Sensor and estimator health come from the estimator's
flags (autopilot/estimator/estimate.py EstimatorFlags); the GPS fix from the last HIL_GPS.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

# A GPS fix older than this counts as lost: ten missed fixes of the 10 Hz HIL_GPS stream
# (our choice), in simulation time.
GPS_FIX_TIMEOUT_US = 1_000_000
GPS_FIX_TYPE_3D = 3  # GPS_FIX_TYPE_3D_FIX (MAVLink common.xml)


@dataclass(frozen=True)
class Check:
    name: str       # e.g. "gyro", "GPS fix", "home position"
    ok: bool
    message: str    # why it fails ("" when ok)


@dataclass(frozen=True)
class AttitudeLimits:
    """The failure detector's attitude limits (FD_FAIL_R / FD_FAIL_P, deg; 0 = not checked)."""
    max_roll_deg: float
    max_pitch_deg: float


NO_ATTITUDE_LIMITS = AttitudeLimits(0.0, 0.0)


def preflight_checks(flags, gps_fix_type: int, gps_fix_age_us: int, home_set: bool,
                     roll_rad: float = math.nan, pitch_rad: float = math.nan,
                     limits: AttitudeLimits = NO_ATTITUDE_LIMITS, gps_needed: bool = True) -> tuple[Check, ...]:
    """All preflight checks, in the order they are reported.

    flags: EstimatorFlags (or None before the estimator produced one); gps_fix_type: fix type
    of the last HIL_GPS (-1 if none); gps_fix_age_us: its age in simulation time; roll_rad /
    pitch_rad: the estimated ZYX Euler angles, checked against limits (PX4's failure detector:
    a vehicle lying tilted or upside down must not arm); gps_needed: False when the estimate
    does not come from GPS (ground truth): the GPS fix check then passes, the others stand.
    """
    def f(name: str) -> bool:
        return bool(getattr(flags, name)) if flags is not None else False

    gps_fresh = 0 <= gps_fix_age_us <= GPS_FIX_TIMEOUT_US
    if gps_fix_type < 0:
        gps_msg = "no GPS data"
    elif not gps_fresh:
        gps_msg = f"last fix {gps_fix_age_us / 1e6:.1f} s old"
    else:
        gps_msg = f"fix type {gps_fix_type}, need 3D"
    return (
        Check("gyro", f("gyro_ok"), "" if f("gyro_ok") else "no healthy data"),
        Check("accel", f("accel_ok"), "" if f("accel_ok") else "no healthy data"),
        Check("mag", f("mag_ok"), "" if f("mag_ok") else "not fused or implausible"),
        Check("baro", f("baro_ok"), "" if f("baro_ok") else "not fused or implausible"),
        _check("GPS fix", not gps_needed or (gps_fresh and gps_fix_type >= GPS_FIX_TYPE_3D), gps_msg),
        Check("GPS quality", f("gps_ok"), "" if f("gps_ok") else "accuracy or satellites below EKF2_REQ_*"),
        Check("attitude estimate", f("attitude_ok"), "" if f("attitude_ok") else "not aligned"),
        attitude_failure_check(roll_rad, pitch_rad, limits),
        Check("position estimate", f("position_ok"), "" if f("position_ok") else "not valid"),
        Check("estimator", f("converged"), "" if f("converged") else "not converged"),
        Check("home position", home_set, "" if home_set else "not set"),
    )


def attitude_failure_check(roll_rad: float, pitch_rad: float, limits: AttitudeLimits) -> Check:
    """"attitude failure" (PX4 "Preflight Fail: Attitude failure (roll)"): |roll| beyond FD_FAIL_R
    or |pitch| beyond FD_FAIL_P, as PX4's failure detector compares the Euler angles."""
    name = "attitude failure"
    if limits.max_roll_deg <= 0.0 and limits.max_pitch_deg <= 0.0:
        return Check(name, True, "")
    if not (math.isfinite(roll_rad) and math.isfinite(pitch_rad)):
        return Check(name, False, "no attitude estimate to check the tilt")
    roll_deg, pitch_deg = math.degrees(roll_rad), math.degrees(pitch_rad)
    if limits.max_roll_deg > 0.0 and abs(roll_deg) > limits.max_roll_deg:
        return Check(name, False, f"roll {roll_deg:.0f} deg beyond FD_FAIL_R {limits.max_roll_deg:g} deg "
                                  "(vehicle tilted or upside down)")
    if limits.max_pitch_deg > 0.0 and abs(pitch_deg) > limits.max_pitch_deg:
        return Check(name, False, f"pitch {pitch_deg:.0f} deg beyond FD_FAIL_P {limits.max_pitch_deg:g} deg "
                                  "(vehicle tilted)")
    return Check(name, True, "")


def first_failure(checks: tuple[Check, ...]) -> Check | None:
    for c in checks:
        if not c.ok:
            return c
    return None


def refusal_text(check: Check) -> str:
    """The STATUSTEXT of an arming refusal naming the failing check."""
    return f"Arming denied: {check.name}: {check.message}"


def _check(name: str, ok: bool, failure_message: str) -> Check:
    return Check(name, ok, "" if ok else failure_message)
