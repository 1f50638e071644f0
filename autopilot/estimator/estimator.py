"""Estimator: attitude MEKF + delayed-horizon position/velocity KF, GPS checks, health flags.

Inputs come through on_sensor (every HIL_SENSOR) and on_gps (every HIL_GPS). The filters' state
lives in float64 arrays laid out as estimator/layout.py says (att_state, att_cov, pos_state,
pos_cov, params, status, the delay rings and the pending GPS fix), updated in place by the
compiled imu_step; the current estimate the controllers and the view read is `nav` (layout
NAV_*); snapshot() copies it with the covariances into an Estimate. GroundTruthEstimator
(ground_truth.py) has the same interface and flies on the simulator's truth instead.
"""
from __future__ import annotations

import logging
import math
from typing import Mapping

import numpy as np

from autopilot.estimator import attitude_filter as af
from autopilot.estimator import imu_step as ims
from autopilot.estimator import position_filter as pf
from autopilot.estimator.baro import pressure_altitude_m
from autopilot.estimator.estimate import Estimate, EstimatorFlags, TestRatios
from autopilot.estimator.layout import (ATT_ERR_GYRO_BIAS_FRD_RAD_S, ATT_ERR_ROT_FRD_RAD,
                                        ATT_Q_NED_FRD, G_ALT_M, G_POS_E_M, G_POS_N_M, G_VEL_D_M_S, G_VEL_E_M_S,
                                        G_VEL_N_M_S, GPS_MEAS, GPS_PENDING, GPS_T_US, GPS_USE_HGT, GPS_USE_POS,
                                        GPS_USE_VEL, GPS_VAR, HGT_OFFSET_M, IN_ACCEL_FRD_M_S2, IN_BARO_HGT_M,
                                        IN_BARO_T_US, IN_DT_S, IN_GYRO_FRD_RAD_S, IN_MAG_FRD_GAUSS, IN_MAG_MODE,
                                        IN_T_US, K_ACCEL_BIAS_LIM_M_S2, K_ACCEL_BIAS_VAR_RATE_M2_S5,
                                        K_ACCEL_RANGE2_M2_S4, K_BARO_VAR_M2, K_GPS_DELAY_US, K_GRAVITY_DIR_VAR_RAD2,
                                        K_GYRO_ANGLE_VAR_RATE_RAD2_S, K_GYRO_BIAS_LIM_RAD_S,
                                        K_GYRO_BIAS_VAR_RATE_RAD2_S3, K_GYRO_RANGE2_RAD2_S2, K_HEADING_GATE_SD,
                                        K_HEADING_VAR_RAD2, K_HGT_GATE_SD, K_HGT_OFFSET_VAR_RATE_M2_S, K_HGT_REF_GPS,
                                        K_MAG_DECL_RAD, K_MAG_MAX_GAUSS, K_MAG_MIN_GAUSS, K_MAG_REF_GAUSS,
                                        K_MAG_TOL_GAUSS, K_POS_GATE_SD, K_TILT_VAR_RATE_RAD2_S,
                                        K_VEL_GATE_SD, K_VEL_VAR_RATE_M2_S3, K_XY_AIDED, N_ATT_ERR, N_ATT_STATE, N_IN,
                                        N_NAV, N_PARAMS, N_POS_STATE, N_SAMPLE, N_SNAPSHOT, N_STATUS,
                                        NAV_Q_NED_FRD, POS_NED_M, ROW_HORIZON, ROW_NOW, SMP_ACCEL_FRD_M_S2,
                                        SMP_GYRO_FRD_RAD_S, SMP_MAG_FRD_GAUSS, ST_HEAD_RATIO, ST_RATIO_BARO,
                                        ST_RATIO_GPS_HGT, ST_RATIO_POS, ST_RATIO_VEL, ST_T_BARO_FUSED_US,
                                        ST_T_GPS_HGT_FUSED_US, ST_T_HGT_REJECT_US, ST_T_HORIZON_US,
                                        ST_T_POS_FUSED_US, ST_T_POS_REJECT_US, ST_T_VEL_FUSED_US, V_POS_NED_M,
                                        V_TILT_STD_RAD, V_YAW_STD_RAD, VEL_NED_M_S)
from autopilot.estimator.gps_data_checks import GpsDataChecks
from autopilot.estimator.stale_data import StaleWatch
from autopilot.estimator.local_frame import LocalOrigin, geodetic_to_local
from autopilot.estimator.snapshot import estimate_from_snapshot, pack_snapshot

_log = logging.getLogger("autopilot.estimator")
GRAVITY_M_S2 = af.STANDARD_GRAVITY_M_S2
NOMINAL_IMU_PERIOD_S = 0.004        # 250 Hz HIL_SENSOR (PX4 Gazebo classic lockstep rate)
MAX_IMU_PERIOD_S = 0.02             # longer gaps are integrated as 20 ms (and flagged by timing)
ALIGN_SAMPLES = 10                  # accel samples averaged for the initial tilt
GYRO_RANGE_RAD_S = 35.0             # ~2000 deg/s, a common MEMS gyro full scale
ACCEL_RANGE_M_S2 = 16.0 * GRAVITY_M_S2   # +-16 g, a common MEMS accelerometer full scale
MAG_RANGE_GAUSS = (0.1, 1.5)        # plausible Earth field magnitude band at the sensor
SENSOR_TIMEOUT_US = 1_000_000       # mag/baro/GPS "recent" window
HGT_FUSION_TIMEOUT_US = 5_000_000   # PX4 EKF2 hgt_fusion_timeout_max (5 s)
RESET_TIMEOUT_US = 7_000_000        # PX4 EKF2 reset_timeout_max (7 s): rejected GPS -> reset to it
HEADING_RESET_TIMEOUT_US = 5_000_000   # heading rejected this long -> reset yaw to the mag heading
BARO_BIAS_NSD_M_S = 0.13            # PX4 EKF2 baro_bias_nsd (EKF/common.h), m/s/sqrt(Hz)
GPS_VERTICAL_NOISE_FACTOR = 1.5     # PX4 EKF2: GPS height noise floor = 1.5 x EKF2_GPS_P_NOISE
ATTITUDE_TILT_STD_OK_RAD = 0.05     # attitude_ok thresholds
ATTITUDE_YAW_STD_OK_RAD = 0.2
CONVERGED_POS_STD_M = 2.0           # converged thresholds (1-sigma)
CONVERGED_VEL_STD_M_S = 0.5
FIX_TYPE_3D = 3                     # MAVLink GPS_FIX_TYPE_3D_FIX



def load_vector(values, out: np.ndarray, offset: int) -> bool:
    """out[offset:offset + 3] <- a float64 array of shape (3,) or the first three numbers of a
    sequence; False (out partly written) if it is not one."""
    if type(values) is np.ndarray and values.dtype == np.float64 and values.shape == (3,):
        out[offset:offset + 3] = values
        return True
    try:
        out[offset], out[offset + 1], out[offset + 2] = float(values[0]), float(values[1]), float(values[2])
    except (TypeError, ValueError, IndexError):
        return False
    return True


def _float64_array_not_3(values) -> bool:
    return type(values) is np.ndarray and values.dtype == np.float64 and values.shape != (3,)


def read_imu(accel, gyro, sample: np.ndarray) -> bool:
    """Check one IMU sample (three finite numbers each, within the sensor ranges) and store it in
    sample (layout SMP_*); False, sample unchanged, if it fails."""
    try:
        ax, ay, az = float(accel[0]), float(accel[1]), float(accel[2])
        gx, gy, gz = float(gyro[0]), float(gyro[1]), float(gyro[2])
    except (TypeError, ValueError, IndexError):
        return False
    if not (math.isfinite(ax + ay + az) and math.isfinite(gx + gy + gz)):
        return False
    if ax * ax + ay * ay + az * az > ACCEL_RANGE_M_S2 ** 2 or gx * gx + gy * gy + gz * gz > GYRO_RANGE_RAD_S ** 2:
        return False
    a, g = SMP_ACCEL_FRD_M_S2, SMP_GYRO_FRD_RAD_S
    sample[a], sample[a + 1], sample[a + 2] = ax, ay, az
    sample[g], sample[g + 1], sample[g + 2] = gx, gy, gz
    return True


class Estimator:
    """See the module docstring; FlightCore owns one (or a GroundTruthEstimator)."""

    needs_gps = True     # position fusion needs HIL_GPS fixes: the commander checks them before arming

    def __init__(self, params: Mapping[str, float]) -> None:
        self.att_state = np.zeros(N_ATT_STATE)
        self.att_state[ATT_Q_NED_FRD] = 1.0
        self.att_cov = np.zeros((N_ATT_ERR, N_ATT_ERR))
        self.nav = np.zeros(N_NAV)             # the estimate the controllers and the view read
        self.nav[NAV_Q_NED_FRD] = 1.0
        self.sample = np.zeros(N_SAMPLE)       # the last accepted accel, gyro and mag samples
        self.inputs = np.zeros(N_IN)           # the sample handed to imu_step
        self.params = np.zeros(N_PARAMS)
        self.status = np.zeros(N_STATUS)
        buffers = pf.new_buffers()
        self.pos_state = buffers["pos_state"]  # rows ROW_HORIZON, ROW_NOW
        self.pos_cov = buffers["pos_cov"]
        self.imu_ring = buffers["imu_ring"]
        self.baro_ring = buffers["baro_ring"]
        self.ring_index = buffers["ring_index"]
        self.gps = buffers["gps"]
        self.q_ned_frd = self.att_state[ATT_Q_NED_FRD:ATT_Q_NED_FRD + 4]   # views of the filter state
        self.x_horizon = self.pos_state[ROW_HORIZON]
        self.x_now = self.pos_state[ROW_NOW]
        self._std = np.zeros(2)
        self._packed = np.zeros(N_SNAPSHOT)
        self._settings: dict[str, float] = {}
        self.apply_params(params)
        self._reset_state()

    # ------------------------------------------------------------------ configuration
    def apply_params(self, params: Mapping[str, float]) -> None:
        p = dict(params)
        self._settings = p
        px4 = af.PX4_PREDICT_PERIOD_S
        k = self.params
        k[K_GYRO_ANGLE_VAR_RATE_RAD2_S] = p["EKF2_GYR_NOISE"] ** 2 * px4
        k[K_GYRO_BIAS_VAR_RATE_RAD2_S3] = p["EKF2_GYR_B_NOISE"] ** 2 * px4
        k[K_GRAVITY_DIR_VAR_RAD2] = p["EKF2_GRAV_NOISE"] ** 2
        k[K_HEADING_VAR_RAD2] = p["EKF2_HEAD_NOISE"] ** 2
        k[K_HEADING_GATE_SD] = p["EKF2_HDG_GATE"]
        k[K_MAG_DECL_RAD] = math.radians(p["EKF2_MAG_DECL"])
        k[K_GYRO_BIAS_LIM_RAD_S] = p["EKF2_GYR_B_LIM"]
        k[K_VEL_VAR_RATE_M2_S3] = p["EKF2_ACC_NOISE"] ** 2 * px4
        k[K_ACCEL_BIAS_VAR_RATE_M2_S5] = p["EKF2_ACC_B_NOISE"] ** 2 * px4
        k[K_HGT_OFFSET_VAR_RATE_M2_S] = BARO_BIAS_NSD_M_S ** 2
        k[K_BARO_VAR_M2] = p["EKF2_BARO_NOISE"] ** 2
        k[K_POS_GATE_SD] = p["EKF2_GPS_P_GATE"]
        k[K_VEL_GATE_SD] = p["EKF2_GPS_V_GATE"]
        k[K_HGT_GATE_SD] = p["EKF2_BARO_GATE"]
        k[K_HGT_REF_GPS] = 1.0 if int(p["EKF2_HGT_REF"]) == 1 else 0.0
        k[K_GPS_DELAY_US] = p["EKF2_GPS_DELAY"] * 1000.0
        k[K_ACCEL_BIAS_LIM_M_S2] = p["EKF2_ABL_LIM"]
        k[K_TILT_VAR_RATE_RAD2_S] = k[K_GYRO_ANGLE_VAR_RATE_RAD2_S]
        k[K_MAG_MIN_GAUSS], k[K_MAG_MAX_GAUSS] = MAG_RANGE_GAUSS
        k[K_MAG_TOL_GAUSS] = p["EKF2_MAG_CHK_STR"]
        k[K_ACCEL_RANGE2_M2_S4] = ACCEL_RANGE_M_S2 ** 2
        k[K_GYRO_RANGE2_RAD2_S2] = GYRO_RANGE_RAD_S ** 2
        self._baro_delay_us = int(p["EKF2_BARO_DELAY"] * 1000.0)
        self._gps_delay_us = int(p["EKF2_GPS_DELAY"] * 1000.0)

    def _reset_state(self) -> None:
        p = self._settings
        self.revision = 0                  # counts updates: views cache derived values per revision
        self.t_us = 0
        self._t_last_us: int | None = None
        self.aligned = False
        self.mag_aligned = False
        self._align_sum = np.zeros(3)
        self._align_count = 0
        self._have_mag = False
        self.params[K_MAG_REF_GAUSS] = math.nan   # field strength at the heading alignment
        self._t_mag_ok_us = -SENSOR_TIMEOUT_US
        self._t_head_reject_us: int | None = None
        self.bad_imu_samples = 0
        self.bad_time_samples = 0
        self._imu_ok = False
        self._h_ref_baro_m = math.nan
        self._h_ref_gps_m = math.nan
        self._t_baro_us = -SENSOR_TIMEOUT_US
        self.origin: LocalOrigin | None = None
        self._gps_checks_since_us: int | None = None
        self._t_gps_us = -SENSOR_TIMEOUT_US
        self._gps_pass = False
        self.gps_data_checks = GpsDataChecks()
        self._gps_problem: str | None = None
        self.in_air = False                # told by the commander's land detector (PX4 EKF2 in_air)
        self._mag_stale, self._baro_stale = StaleWatch(3), StaleWatch(1)
        self._mag_in = self.inputs[IN_MAG_FRD_GAUSS:IN_MAG_FRD_GAUSS + 3]   # a view: the sample just loaded
        for array in (self.pos_state, self.ring_index, self.status):
            array[:] = 0
        self.gps[GPS_USE_POS:GPS_PENDING + 1] = 0.0
        pf.reset_covariance(self.pos_cov, p["EKF2_BARO_NOISE"] ** 2, 0.25, p["EKF2_ABIAS_INIT"] ** 2, 0.01,
                            p["EKF2_ANGERR_INIT"] ** 2)
        st = self.status
        st[ST_T_POS_REJECT_US] = -1.0
        st[ST_T_HGT_REJECT_US] = -1.0
        for key in (ST_T_POS_FUSED_US, ST_T_VEL_FUSED_US, ST_T_GPS_HGT_FUSED_US, ST_T_BARO_FUSED_US):
            st[key] = -1e18
        self.params[K_XY_AIDED] = 0.0

    def _publish(self) -> None:
        """nav <- the filters' attitude, position and velocity after a change outside imu_step."""
        ims.publish_nav(self.att_state, self.pos_state, self.nav)

    # ------------------------------------------------------------------ inputs
    def on_ground_truth(self, t_us: int, q_ned_frd, omega_frd_rad_s, lat_deg, lon_deg, alt_m, vel_ned_m_s,
                        accel_frd_m_s2) -> None:
        raise RuntimeError("this estimator runs the filters: fly on ground truth with a GroundTruthEstimator "
                           "(FlightCore(..., ground_truth=True))")

    def on_sensor(self, t_us: int, accel, gyro, mag, abs_pressure_hpa, temperature_c) -> None:
        self.revision += 1
        if self._t_last_us is not None:
            dt_us = t_us - self._t_last_us
            if dt_us <= 0:
                self.bad_time_samples += 1
                return
            dt = min(dt_us * 1e-6, MAX_IMU_PERIOD_S)
        else:
            dt = NOMINAL_IMU_PERIOD_S
        if not self.aligned:
            self._on_sensor_unaligned(t_us, accel, gyro, mag)
            return
        inputs = self.inputs
        if _float64_array_not_3(accel) or _float64_array_not_3(gyro) \
                or not load_vector(accel, inputs, IN_ACCEL_FRD_M_S2) \
                or not load_vector(gyro, inputs, IN_GYRO_FRD_RAD_S):
            self._bad_imu(t_us)
            return
        mag_mode = ims.MAG_NONE
        if mag is not None:
            if not load_vector(mag, inputs, IN_MAG_FRD_GAUSS):
                self._have_mag = False
            elif not self._mag_stale.is_stale(self._mag_in, self.in_air):     # stale_data.py: not fused
                mag_mode = ims.MAG_FUSE if self.mag_aligned else ims.MAG_CHECK
        inputs[IN_T_US] = t_us
        inputs[IN_DT_S] = dt
        inputs[IN_MAG_MODE] = mag_mode
        inputs[IN_BARO_HGT_M] = self._baro_height_rel(t_us, abs_pressure_hpa)
        inputs[IN_BARO_T_US] = t_us - self._baro_delay_us
        result = ims.imu_step(inputs, self.params, self.att_state, self.att_cov, self.sample, self.nav, self.status,
                              self.pos_state, self.pos_cov, self.imu_ring, self.baro_ring, self.gps, self.ring_index)
        if result & ims.BAD_IMU:
            self._bad_imu(t_us)
            return
        self._imu_ok = True
        self._t_last_us = t_us
        self.t_us = t_us
        if mag_mode != ims.MAG_NONE:
            self._have_mag = bool(result & ims.HAVE_MAG)
            if self._have_mag:
                self._after_heading(t_us, mag_mode, bool(result & ims.HEADING_FUSED))
        if result & ims.GPS_DONE:
            self._check_gps_resets()

    def _on_sensor_unaligned(self, t_us: int, accel, gyro, mag) -> None:
        """Before alignment: read and check the sample, align."""
        if not read_imu(accel, gyro, self.sample):
            self._bad_imu(t_us)
            return
        self._imu_ok = True
        self._t_last_us = t_us
        self.t_us = t_us
        if mag is not None:
            self._read_mag(mag)
        self._accumulate_alignment()

    def _bad_imu(self, t_us: int) -> None:
        self.bad_imu_samples += 1
        self._imu_ok = False
        self._t_last_us = t_us

    def _baro_height_rel(self, t_us: int, abs_pressure_hpa) -> float:
        """Baro height above the baro datum (NaN: no usable sample); sets the datum at the first."""
        if abs_pressure_hpa is None:
            return math.nan
        try:
            pressure = float(abs_pressure_hpa)
            h = pressure_altitude_m(pressure)
        except (TypeError, ValueError):
            return math.nan
        if self._baro_stale.is_stale((pressure,), self.in_air):
            return math.nan                      # stale (stale_data.py): not fused
        if not math.isfinite(h):
            return math.nan
        if math.isnan(self._h_ref_baro_m):
            self._h_ref_baro_m = h
        self._t_baro_us = t_us
        return h - self._h_ref_baro_m

    def _mag(self) -> np.ndarray:
        return self.sample[SMP_MAG_FRD_GAUSS:SMP_MAG_FRD_GAUSS + 3]

    def _after_heading(self, t_us: int, mag_mode: int, fused: bool) -> None:
        """Heading bookkeeping after the compiled step: first alignment, or the rejection timer."""
        if mag_mode == ims.MAG_CHECK:          # heading not aligned yet: align it to this sample
            af.fuse_heading(self.att_state, self.att_cov, self._mag(), self.params, self.status, True)
            self._publish()
            self._set_yaw_variance(self._settings["EKF2_HEAD_NOISE"] ** 2)
            self.params[K_MAG_REF_GAUSS] = float(np.linalg.norm(self._mag()))
            self.mag_aligned = True
            self._t_mag_ok_us = t_us
        elif fused:
            self._t_mag_ok_us = t_us
            self._t_head_reject_us = None
        elif self._t_head_reject_us is None:
            self._t_head_reject_us = t_us
        elif t_us - self._t_head_reject_us > HEADING_RESET_TIMEOUT_US:
            af.fuse_heading(self.att_state, self.att_cov, self._mag(), self.params, self.status, True)
            self._publish()
            self._t_head_reject_us = None

    def _read_mag(self, mag) -> None:
        try:
            mx, my, mz = float(mag[0]), float(mag[1]), float(mag[2])
        except (TypeError, ValueError, IndexError):
            self._have_mag = False
            return
        strength = math.sqrt(mx * mx + my * my + mz * mz)
        self._have_mag = math.isfinite(strength) and MAG_RANGE_GAUSS[0] <= strength <= MAG_RANGE_GAUSS[1]
        ref = self.params[K_MAG_REF_GAUSS]
        if self._have_mag and math.isfinite(ref):
            self._have_mag = abs(strength - ref) <= self._settings["EKF2_MAG_CHK_STR"]
        if self._have_mag:
            m = SMP_MAG_FRD_GAUSS
            self.sample[m], self.sample[m + 1], self.sample[m + 2] = mx, my, mz

    def _accumulate_alignment(self) -> None:
        self._align_sum += self.sample[SMP_ACCEL_FRD_M_S2:SMP_ACCEL_FRD_M_S2 + 3]
        self._align_count += 1
        if self._align_count < ALIGN_SAMPLES:
            return
        mean = self._align_sum / self._align_count
        if not af.align_from_accel_mag(mean, self._mag(), self._have_mag, self.params[K_MAG_DECL_RAD],
                                       self.q_ned_frd):
            self._align_sum[:] = 0.0
            self._align_count = 0
            return
        self._publish()
        p = self._settings
        P = self.att_cov
        P[:] = 0.0
        for i in range(3):
            P[ATT_ERR_ROT_FRD_RAD + i, ATT_ERR_ROT_FRD_RAD + i] = p["EKF2_ANGERR_INIT"] ** 2
            P[ATT_ERR_GYRO_BIAS_FRD_RAD_S + i, ATT_ERR_GYRO_BIAS_FRD_RAD_S + i] = p["EKF2_GBIAS_INIT"] ** 2
        self._set_yaw_variance(p["EKF2_HEAD_NOISE"] ** 2 if self._have_mag else math.pi ** 2)
        self.mag_aligned = self._have_mag
        if self._have_mag:
            self.params[K_MAG_REF_GAUSS] = float(np.linalg.norm(self._mag()))
            self._t_mag_ok_us = self.t_us
        self.aligned = True

    def _set_yaw_variance(self, var: float) -> None:
        """Set the variance of rotation about NED down (body-frame error covariance)."""
        R = np.empty((3, 3))
        af.quat_to_dcm(self.q_ned_frd, R)
        d = R[2, :]  # body-frame direction of NED down
        P = self.att_cov
        Pw = R @ P[:3, :3] @ R.T
        Pw[2, :] = 0.0
        Pw[:, 2] = 0.0
        Pw[2, 2] = var
        P[:3, :3] = R.T @ Pw @ R
        P[:3, 3:] -= np.outer(d, d @ P[:3, 3:])
        P[3:, :3] = P[:3, 3:].T

    def on_gps(self, t_us: int, lat_deg, lon_deg, alt_m, vel_ned_m_s, eph_m, epv_m, fix_type: int,
               satellites: int) -> None:
        self.revision += 1
        try:
            lat, lon, alt = float(lat_deg), float(lon_deg), float(alt_m)
            vn, ve, vd = float(vel_ned_m_s[0]), float(vel_ned_m_s[1]), float(vel_ned_m_s[2])
            eph, epv = float(eph_m), float(epv_m)
        except (TypeError, ValueError, IndexError):
            self._gps_pass = False
            return
        p = self._settings
        # unknown accuracy (NaN, HIL_GPS 65535) passes the accuracy checks and uses the noise floors
        eph = p["EKF2_GPS_P_NOISE"] if math.isnan(eph) else eph
        epv = GPS_VERTICAL_NOISE_FACTOR * p["EKF2_GPS_P_NOISE"] if math.isnan(epv) else epv
        ok = (fix_type >= FIX_TYPE_3D and satellites >= p["EKF2_REQ_NSATS"]
              and math.isfinite(lat + lon + alt + vn + ve + vd + eph + epv)
              and -90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0
              and eph <= p["EKF2_REQ_EPH"] and epv <= p["EKF2_REQ_EPV"])
        self._gps_pass = ok
        if not ok:
            self._gps_checks_since_us = None
            return
        if self.origin is not None and not self._gps_data_consistent(t_us, lat, lon, alt, vn, ve, vd):
            self._gps_pass = False       # not fused; the healthy time (EKF2_REQ_GPS_H) is not restarted
            return
        self._t_gps_us = t_us
        if self._gps_checks_since_us is None:
            self._gps_checks_since_us = t_us
        if t_us - self._gps_checks_since_us < p["EKF2_REQ_GPS_H"] * 1e6 or not self.aligned \
                or math.isnan(self._h_ref_baro_m):
            return
        if self.origin is None:
            self._start_gps_aiding(lat, lon, alt, vn, ve, vd, eph, t_us)
        pos = geodetic_to_local(self.origin, lat, lon, alt)
        gps = self.gps
        meas, var = gps[GPS_MEAS:GPS_MEAS + 6], gps[GPS_VAR:GPS_VAR + 6]
        meas[G_POS_N_M], meas[G_POS_E_M] = pos[0], pos[1]
        meas[G_ALT_M] = alt - self._h_ref_gps_m
        meas[G_VEL_N_M_S], meas[G_VEL_E_M_S], meas[G_VEL_D_M_S] = vn, ve, vd
        var_h = max(eph, p["EKF2_GPS_P_NOISE"]) ** 2
        var[G_POS_N_M] = var[G_POS_E_M] = var_h
        var[G_ALT_M] = max(epv, GPS_VERTICAL_NOISE_FACTOR * p["EKF2_GPS_P_NOISE"]) ** 2
        var[G_VEL_N_M_S] = var[G_VEL_E_M_S] = var[G_VEL_D_M_S] = p["EKF2_GPS_V_NOISE"] ** 2
        gps[GPS_T_US] = t_us - self._gps_delay_us
        gps[GPS_USE_POS] = gps[GPS_USE_VEL] = gps[GPS_USE_HGT] = gps[GPS_PENDING] = 1.0

    def _gps_data_consistent(self, t_us: int, lat, lon, alt, vn, ve, vd) -> bool:
        """gps_data_checks.py: a stale fix in the air, or positions that do not move as the velocity says."""
        north, east = (float(v) for v in geodetic_to_local(self.origin, lat, lon, alt)[:2])
        passed = self.gps_data_checks.check(t_us, (lat, lon, alt, vn, ve, vd), north, east, vn, ve, self.in_air)
        if not passed and self._gps_problem is None:          # once per failing stretch
            _log.warning("GPS fix not used: %s", self.gps_data_checks.problem)
        self._gps_problem = self.gps_data_checks.problem
        return passed

    def _start_gps_aiding(self, lat, lon, alt, vn, ve, vd, eph, t_us) -> None:
        """First good fix: it becomes the local origin (its lat/lon, the baro datum's altitude)."""
        x, P = self.x_horizon, self.pos_cov
        hgt_ref_gps = self.params[K_HGT_REF_GPS] > 0.5
        self._h_ref_gps_m = alt + x[POS_NED_M + 2]   # GPS altitude of local down = 0, so h_off starts at 0
        origin_alt = self._h_ref_gps_m if hgt_ref_gps else self._h_ref_baro_m
        self.origin = LocalOrigin(lat, lon, origin_alt)
        # the fix describes the horizon: position 0 there, velocity the GPS's
        for i, v in ((0, vn), (1, ve)):
            p_i, v_i = POS_NED_M + i, VEL_NED_M_S + i
            x[p_i] = 0.0
            x[v_i] = v
            for j in range(N_POS_STATE):
                P[p_i, j] = P[j, p_i] = 0.0
                P[v_i, j] = P[j, v_i] = 0.0
            P[p_i, p_i] = max(eph, self._settings["EKF2_GPS_P_NOISE"]) ** 2
            P[v_i, v_i] = self._settings["EKF2_GPS_V_NOISE"] ** 2
        self.params[K_XY_AIDED] = 1.0
        self._replay_current()

    def _replay_current(self) -> None:
        pf.replay_current(self.pos_state, self.imu_ring, self.ring_index)
        self._publish()

    def _check_gps_resets(self) -> None:
        """GPS rejected for longer than RESET_TIMEOUT_US: reset position/height to it. The horizontal
        reset needs the GPS velocity rejected as long too (PX4 EKF2 gps_control.cpp
        shouldResetGpsFusion: horizontal aiding timed out, position and velocity), so a position
        jump with a consistent velocity (a spoofer's step) stays rejected, the position carried by
        the fused velocity."""
        st, x, P, gps = self.status, self.x_horizon, self.pos_cov, self.gps
        horizon_us = st[ST_T_HORIZON_US]
        meas, var = gps[GPS_MEAS:GPS_MEAS + 6], gps[GPS_VAR:GPS_VAR + 6]
        if (st[ST_T_POS_REJECT_US] >= 0.0 and horizon_us - st[ST_T_POS_REJECT_US] > RESET_TIMEOUT_US
                and horizon_us - st[ST_T_VEL_FUSED_US] > RESET_TIMEOUT_US):
            for i in range(2):
                p_i, v_i = POS_NED_M + i, VEL_NED_M_S + i
                x[p_i] = meas[G_POS_N_M + i]
                x[v_i] = meas[G_VEL_N_M_S + i]
                for j in range(N_POS_STATE):
                    P[p_i, j] = P[j, p_i] = P[v_i, j] = P[j, v_i] = 0.0
                P[p_i, p_i] = var[G_POS_N_M + i]
                P[v_i, v_i] = var[G_VEL_N_M_S + i]
            st[ST_T_POS_REJECT_US] = -1.0
        if st[ST_T_HGT_REJECT_US] >= 0.0 and horizon_us - st[ST_T_HGT_REJECT_US] > RESET_TIMEOUT_US:
            if self.params[K_HGT_REF_GPS] > 0.5:   # GPS is the reference: move the height to it
                x[POS_NED_M + 2] = -meas[G_ALT_M]
            else:                                   # baro is the reference: re-anchor the GPS offset
                x[HGT_OFFSET_M] = meas[G_ALT_M] + x[POS_NED_M + 2]
            st[ST_T_HGT_REJECT_US] = -1.0
        self._replay_current()

    # ------------------------------------------------------------------ outputs
    @property
    def height_reference_m(self) -> float:
        """Altitude AMSL of local down = 0 (the baro datum, or the GPS one with EKF2_HGT_REF 1);
        NaN until set."""
        return self._h_ref_gps_m if self.params[K_HGT_REF_GPS] > 0.5 else self._h_ref_baro_m

    @property
    def yaw_rad(self) -> float:
        q = self.nav
        return math.atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]))

    def flags(self) -> EstimatorFlags:
        af.world_attitude_std(self.q_ned_frd, self.att_cov, self._std)
        return self._flags(float(self._std[0]), float(self._std[1]))

    def _flags(self, tilt_std: float, yaw_std: float) -> EstimatorFlags:
        st = self.status
        t = self.t_us
        horizon = st[ST_T_HORIZON_US]
        p = self._settings
        imu_ok = self._imu_ok and self.aligned
        mag_ok = self.mag_aligned and t - self._t_mag_ok_us <= SENSOR_TIMEOUT_US
        baro_ok = t - self._t_baro_us <= SENSOR_TIMEOUT_US and horizon - st[ST_T_BARO_FUSED_US] <= SENSOR_TIMEOUT_US
        gps_ok = (self._gps_pass and t - self._t_gps_us <= SENSOR_TIMEOUT_US and self._gps_checks_since_us is not None
                  and t - self._gps_checks_since_us >= p["EKF2_REQ_GPS_H"] * 1e6)
        attitude_ok = (self.aligned and self.mag_aligned and tilt_std < ATTITUDE_TILT_STD_OK_RAD
                       and yaw_std < ATTITUDE_YAW_STD_OK_RAD)
        xy_aided = self.params[K_XY_AIDED] > 0.5
        noaid = p["EKF2_NOAID_TOUT"]
        velocity_ok = xy_aided and horizon - st[ST_T_VEL_FUSED_US] <= noaid
        # PX4 EKF2 updateDeadReckoningStatus: GPS position or velocity fused within EKF2_NOAID_TOUT
        pos_xy_ok = xy_aided and horizon - max(st[ST_T_POS_FUSED_US], st[ST_T_VEL_FUSED_US]) <= noaid
        pos_z_ok = horizon - max(st[ST_T_BARO_FUSED_US], st[ST_T_GPS_HGT_FUSED_US]) <= HGT_FUSION_TIMEOUT_US
        P = self.pos_cov
        pv, vv = POS_NED_M, VEL_NED_M_S
        converged = (imu_ok and attitude_ok and mag_ok and baro_ok and gps_ok and velocity_ok and pos_xy_ok
                     and pos_z_ok and max(P[pv, pv], P[pv + 1, pv + 1], P[pv + 2, pv + 2]) < CONVERGED_POS_STD_M ** 2
                     and max(P[vv, vv], P[vv + 1, vv + 1], P[vv + 2, vv + 2]) < CONVERGED_VEL_STD_M_S ** 2)
        return EstimatorFlags(gyro_ok=imu_ok, accel_ok=imu_ok, mag_ok=bool(mag_ok), baro_ok=bool(baro_ok),
                              gps_ok=bool(gps_ok), attitude_ok=bool(attitude_ok), velocity_ok=bool(velocity_ok),
                              position_xy_ok=bool(pos_xy_ok), position_z_ok=bool(pos_z_ok),
                              position_ok=bool(pos_xy_ok and pos_z_ok), converged=bool(converged))

    def snapshot(self) -> Estimate:
        origin = self.origin
        v = self._packed
        pack_snapshot(self.nav, self.att_state, self.att_cov, self.x_now, self.pos_cov,
                      math.nan if origin is None else origin.lat_deg, 0.0 if origin is None else origin.lon_deg, v)
        v = v.copy()
        hgt_ref_gps = self.params[K_HGT_REF_GPS] > 0.5
        hgt_ref = self._h_ref_gps_m if hgt_ref_gps else self._h_ref_baro_m
        alt = hgt_ref - v[V_POS_NED_M + 2] if math.isfinite(hgt_ref) else math.nan
        baro_offset = 0.0  # baro altitude minus GPS altitude as the filter sees them
        if math.isfinite(self._h_ref_gps_m):
            sign = 1.0 if hgt_ref_gps else -1.0
            baro_offset = self._h_ref_baro_m - self._h_ref_gps_m + sign * self.x_now[HGT_OFFSET_M]
        st = self.status
        ratios = TestRatios(mag_heading=float(st[ST_HEAD_RATIO]), gps_vel=float(st[ST_RATIO_VEL]),
                            gps_pos=float(st[ST_RATIO_POS]), gps_hgt=float(st[ST_RATIO_GPS_HGT]),
                            baro_hgt=float(st[ST_RATIO_BARO]))
        flags = self._flags(float(v[V_TILT_STD_RAD]), float(v[V_YAW_STD_RAD]))
        return estimate_from_snapshot(v, self.t_us, origin, alt, baro_offset, flags, ratios)
