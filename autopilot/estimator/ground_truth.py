"""GroundTruthEstimator: the simulator's truth (HIL_STATE_QUATERNION) as the estimate, no filters.

For debugging: flying on it separates the control cascade from the estimator. It has the
interface of Estimator (estimator.py) that FlightCore, the view and the snapshot use: on_sensor
only keeps the time and the IMU health, on_gps is ignored, on_ground_truth replaces the estimate
(the first call sets the local origin at the truth position), and every flag reports the truth
as valid while it keeps arriving (SENSOR_TIMEOUT_US).
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from autopilot.estimator import attitude_filter as af
from autopilot.estimator.estimate import Estimate, EstimatorFlags, TestRatios
from autopilot.estimator.estimator import SENSOR_TIMEOUT_US, read_imu
from autopilot.estimator.layout import (ATT_Q_NED_FRD, N_ATT_ERR, N_ATT_STATE, N_NAV, N_POS_STATE, N_SAMPLE,
                                        N_SNAPSHOT, NAV_ACCEL_NED_M_S2, NAV_OMEGA_FRD_RAD_S, NAV_POS_NED_M,
                                        NAV_Q_NED_FRD, NAV_VEL_NED_M_S, POS_NED_M, V_POS_NED_M)
from autopilot.estimator.local_frame import LocalOrigin, geodetic_to_local
from autopilot.estimator.snapshot import estimate_from_snapshot, pack_snapshot

NO_RATIOS = TestRatios(mag_heading=0.0, gps_vel=0.0, gps_pos=0.0, gps_hgt=0.0, baro_hgt=0.0)


class GroundTruthEstimator:
    """See the module docstring; FlightCore(..., ground_truth=True) owns one."""

    # HIL_STATE_QUATERNION carries the position: no HIL_GPS is needed to arm or fly (the PX4
    # bridges of several Python simulators send accelerometer and gyro in HIL_SENSOR and no GPS)
    needs_gps = False

    def __init__(self, params: Mapping[str, float]) -> None:
        self.nav = np.zeros(N_NAV)
        self.nav[NAV_Q_NED_FRD] = 1.0
        self.sample = np.zeros(N_SAMPLE)
        # what the snapshot reports for the filters: no bias, no uncertainty
        self._att_state = np.zeros(N_ATT_STATE)
        self._att_state[ATT_Q_NED_FRD] = 1.0
        self._att_cov = np.zeros((N_ATT_ERR, N_ATT_ERR))
        self._pos_now = np.zeros(N_POS_STATE)
        self._pos_cov = np.zeros((N_POS_STATE, N_POS_STATE))
        self._packed = np.zeros(N_SNAPSHOT)
        self.revision = 0
        self.t_us = 0
        self._t_last_us: int | None = None
        self._t_truth_us = -SENSOR_TIMEOUT_US
        self._imu_ok = False
        self.bad_imu_samples = 0
        self.bad_time_samples = 0
        self.origin: LocalOrigin | None = None
        self._h_ref_m = math.nan
        self.aligned = self.mag_aligned = False

    def apply_params(self, params: Mapping[str, float]) -> None:
        """The truth has no parameters."""

    # ------------------------------------------------------------------ inputs
    def on_sensor(self, t_us: int, accel, gyro, mag, abs_pressure_hpa, temperature_c) -> None:
        """Keeps the time and the IMU health (as Estimator: bad time and bad samples counted)."""
        self.revision += 1
        if self._t_last_us is not None and t_us - self._t_last_us <= 0:
            self.bad_time_samples += 1
            return
        self._t_last_us = t_us
        if not read_imu(accel, gyro, self.sample):
            self.bad_imu_samples += 1
            self._imu_ok = False
            return
        self._imu_ok = True
        self.t_us = t_us

    def on_gps(self, t_us: int, lat_deg, lon_deg, alt_m, vel_ned_m_s, eph_m, epv_m, fix_type: int,
               satellites: int) -> None:
        self.revision += 1

    def on_ground_truth(self, t_us: int, q_ned_frd, omega_frd_rad_s, lat_deg, lon_deg, alt_m, vel_ned_m_s,
                        accel_frd_m_s2) -> None:
        """Replace the estimate by the truth (all SI; accel_frd_m_s2 is the specific force)."""
        self.revision += 1
        try:
            q = np.array([float(v) for v in q_ned_frd])
            omega = [float(v) for v in omega_frd_rad_s]
            vel = [float(v) for v in vel_ned_m_s]
            acc = np.array([float(v) for v in accel_frd_m_s2])
            lat, lon, alt = float(lat_deg), float(lon_deg), float(alt_m)
        except (TypeError, ValueError, IndexError):
            return
        norm = float(np.linalg.norm(q))
        if not (q.shape == (4,) and norm > 0.5 and math.isfinite(norm + sum(omega) + sum(vel) + lat + lon + alt)
                and np.all(np.isfinite(acc)) and -90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
            return
        if self.origin is None:
            self.origin = LocalOrigin(lat, lon, alt)
            self._h_ref_m = alt
        self._t_truth_us = t_us
        self.t_us = max(self.t_us, t_us)
        nav = self.nav
        nav[NAV_Q_NED_FRD:NAV_Q_NED_FRD + 4] = q / norm
        nav[NAV_OMEGA_FRD_RAD_S:NAV_OMEGA_FRD_RAD_S + 3] = omega
        pos = geodetic_to_local(self.origin, lat, lon, alt)
        nav[NAV_POS_NED_M:NAV_POS_NED_M + 3] = pos
        nav[NAV_VEL_NED_M_S:NAV_VEL_NED_M_S + 3] = vel
        self._pos_now[POS_NED_M:POS_NED_M + 3] = pos   # for the snapshot's geodetic position
        self._att_state[ATT_Q_NED_FRD:ATT_Q_NED_FRD + 4] = nav[NAV_Q_NED_FRD:NAV_Q_NED_FRD + 4]
        # HIL_STATE acc as specific force
        af.specific_force_to_ned(nav[NAV_Q_NED_FRD:NAV_Q_NED_FRD + 4], acc,
                                 nav[NAV_ACCEL_NED_M_S2:NAV_ACCEL_NED_M_S2 + 3])
        self.aligned = self.mag_aligned = True

    # ------------------------------------------------------------------ outputs
    @property
    def height_reference_m(self) -> float:
        """Altitude AMSL of local down = 0: the first truth's; NaN before it."""
        return self._h_ref_m

    @property
    def yaw_rad(self) -> float:
        q = self.nav
        return math.atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]))

    def flags(self) -> EstimatorFlags:
        ok = self.t_us - self._t_truth_us <= SENSOR_TIMEOUT_US
        return EstimatorFlags(gyro_ok=ok, accel_ok=ok, mag_ok=ok, baro_ok=ok, gps_ok=ok, attitude_ok=ok,
                              velocity_ok=ok, position_xy_ok=ok, position_z_ok=ok, position_ok=ok, converged=ok)

    def snapshot(self) -> Estimate:
        origin = self.origin
        v = self._packed
        pack_snapshot(self.nav, self._att_state, self._att_cov, self._pos_now, self._pos_cov,
                      math.nan if origin is None else origin.lat_deg, 0.0 if origin is None else origin.lon_deg, v)
        v = v.copy()
        alt = self._h_ref_m - v[V_POS_NED_M + 2] if math.isfinite(self._h_ref_m) else math.nan
        return estimate_from_snapshot(v, self.t_us, origin, alt, 0.0, self.flags(), NO_RATIOS)
