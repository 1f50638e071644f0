"""EstimateView: the estimator's current state read in place, for the loop's per-iteration readers.

An Estimate (estimate.py) is a snapshot: a packing kernel, a copy, a dataclass, the health flags
and test ratios, about 15 us. The commander (50 Hz), the MAVLink streams and the Zenoh estimate
read a few fields and use them at once, so they read this view instead: the arrays are read-only
views of the estimator's own arrays (no copy, no allocation), the angles are computed from the
quaternion when read, and the flags and the geodetic position are computed at most once per
estimator update. The values change with the next sensor sample: a reader that keeps one copies it.
`nav` is the whole packed estimate (layout.py NAV_*), read-only, for the compiled control cascade.
Any estimator with the Estimator interface works (Estimator, GroundTruthEstimator): nav, t_us,
revision, origin, height_reference_m, flags().

Same attribute names as Estimate for: t_us, q_ned_frd, roll_rad, pitch_rad, yaw_rad,
omega_frd_rad_s, pos_ned_m, vel_ned_m_s, accel_ned_m_s2, lat_deg, lon_deg, alt_m, origin, flags.
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.estimator.layout import (N_SNAPSHOT, NAV_ACCEL_NED_M_S2, NAV_OMEGA_FRD_RAD_S, NAV_POS_NED_M,
                                        NAV_Q_NED_FRD, NAV_VEL_NED_M_S, V_LAT_DEG, V_LON_DEG)
from autopilot.estimator.snapshot import reproject_into


def _read_only(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v


class EstimateView:
    __slots__ = ("_est", "nav", "q_ned_frd", "omega_frd_rad_s", "pos_ned_m", "vel_ned_m_s", "accel_ned_m_s2",
                 "_flags", "_flags_rev", "_geo", "_geo_rev")

    def __init__(self, estimator) -> None:
        self._est = estimator
        nav = _read_only(estimator.nav)
        self.nav = nav
        self.q_ned_frd = nav[NAV_Q_NED_FRD:NAV_Q_NED_FRD + 4]
        self.omega_frd_rad_s = nav[NAV_OMEGA_FRD_RAD_S:NAV_OMEGA_FRD_RAD_S + 3]
        self.pos_ned_m = nav[NAV_POS_NED_M:NAV_POS_NED_M + 3]
        self.vel_ned_m_s = nav[NAV_VEL_NED_M_S:NAV_VEL_NED_M_S + 3]
        self.accel_ned_m_s2 = nav[NAV_ACCEL_NED_M_S2:NAV_ACCEL_NED_M_S2 + 3]
        self._flags = None
        self._flags_rev = -1
        self._geo = np.zeros(N_SNAPSHOT)
        self._geo_rev = -1

    @property
    def t_us(self) -> int:
        return self._est.t_us

    @property
    def origin(self):
        return self._est.origin

    @property
    def roll_rad(self) -> float:
        w, x, y, z = self.q_ned_frd
        return math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))

    @property
    def pitch_rad(self) -> float:
        w, x, y, z = self.q_ned_frd
        return math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))

    @property
    def yaw_rad(self) -> float:
        w, x, y, z = self.q_ned_frd
        return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))

    @property
    def flags(self):
        est = self._est
        if self._flags_rev != est.revision:
            self._flags = est.flags()
            self._flags_rev = est.revision
        return self._flags

    def _geodetic(self) -> np.ndarray:
        est = self._est
        if self._geo_rev != est.revision:
            origin = est.origin
            if origin is None:
                self._geo[V_LAT_DEG] = self._geo[V_LON_DEG] = math.nan
            else:
                reproject_into(origin.lat_deg, origin.lon_deg, est.nav[NAV_POS_NED_M], est.nav[NAV_POS_NED_M + 1],
                               self._geo)
            self._geo_rev = est.revision
        return self._geo

    @property
    def lat_deg(self) -> float:
        return float(self._geodetic()[V_LAT_DEG])

    @property
    def lon_deg(self) -> float:
        return float(self._geodetic()[V_LON_DEG])

    @property
    def alt_m(self) -> float:
        ref = self._est.height_reference_m
        return ref - float(self._est.nav[NAV_POS_NED_M + 2]) if math.isfinite(ref) else math.nan
