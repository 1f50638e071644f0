"""Preflight (arming) checks: each a named pass/fail with a short message.

The commander runs them in this order and refuses arming with the first failing one named:
"Arming denied: <name>: <message>". Sensor and estimator health come from the estimator's
flags (autopilot/estimator/estimate.py EstimatorFlags); the GPS fix from the last HIL_GPS.
"""
from __future__ import annotations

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


def preflight_checks(flags, gps_fix_type: int, gps_fix_age_us: int, home_set: bool) -> tuple[Check, ...]:
    """All preflight checks, in the order they are reported.

    flags: EstimatorFlags (or None before the estimator produced one); gps_fix_type: fix type
    of the last HIL_GPS (-1 if none); gps_fix_age_us: its age in simulation time.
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
        _check("GPS fix", gps_fresh and gps_fix_type >= GPS_FIX_TYPE_3D, gps_msg),
        Check("GPS quality", f("gps_ok"), "" if f("gps_ok") else "accuracy or satellites below EKF2_REQ_*"),
        Check("attitude estimate", f("attitude_ok"), "" if f("attitude_ok") else "not aligned"),
        Check("position estimate", f("position_ok"), "" if f("position_ok") else "not valid"),
        Check("estimator", f("converged"), "" if f("converged") else "not converged"),
        Check("home position", home_set, "" if home_set else "not set"),
    )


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
