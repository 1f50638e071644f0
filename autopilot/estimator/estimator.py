"""Estimator: attitude MEKF + delayed-horizon position/velocity KF, GPS checks, health flags.

Inputs come through on_sensor (every HIL_SENSOR) and on_gps (every HIL_GPS); the current
state lives in small numpy arrays that the control cascade reads directly (q, omega_frd,
xc = [p, v, b_acc, h_off], accel_ned); snapshot() copies them into an Estimate.
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from autopilot.estimator import attitude_filter as af
from autopilot.estimator import imu_step as ims
from autopilot.estimator import position_filter as pf
from autopilot.estimator.baro import pressure_altitude_m
from autopilot.estimator.estimate import Estimate, EstimatorFlags, TestRatios
from autopilot.estimator.local_frame import LocalOrigin, geodetic_to_local
from autopilot.estimator.snapshot import (V_ABIAS, V_ACC, V_GBIAS, V_LAT, V_LON, V_OMEGA, V_PITCH, V_POS,
                                          V_POS_STD, V_Q, V_ROLL, V_SIZE, V_TILT_STD, V_VEL, V_VEL_STD, V_YAW,
                                          V_YAW_STD, pack_snapshot)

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


class Estimator:
    """See the module docstring; FlightCore owns one."""

    def __init__(self, params: Mapping[str, float]) -> None:
        self.q = np.array([1.0, 0.0, 0.0, 0.0])
        self.bias_gyro = np.zeros(3)
        self.P_att = np.zeros((6, 6))
        self.omega_frd = np.zeros(3)
        self.accel_ned = np.zeros(3)       # kinematic acceleration, bias corrected
        self._a_ned_raw = np.zeros(3)      # R f + g (input of the position filter)
        self._R = np.eye(3)                # body FRD -> NED of the attitude the sample was rotated with
        self._accel = np.zeros(3)
        self._accel_corr = np.zeros(3)     # accelerometer minus the estimated body-frame bias
        self._in_accel = np.zeros(3)       # inputs given as sequences, as float64 arrays
        self._in_gyro = np.zeros(3)
        self._in_mag = np.zeros(3)
        self._gyro = np.zeros(3)
        self._mag = np.zeros(3)
        self._att_cfg = np.zeros(af.CFG_SIZE)
        self._att_status = np.zeros(af.ST_SIZE)
        self._std = np.zeros(2)
        self._packed = np.zeros(V_SIZE)
        b = pf.new_buffers()
        self._pf = b
        self.xc = b["xc"]                  # current-time [p, v, b_acc, h_off]
        self._params: dict[str, float] = {}
        self.apply_params(params)
        self._reset_state()

    # ------------------------------------------------------------------ configuration
    def apply_params(self, params: Mapping[str, float]) -> None:
        p = dict(params)
        self._params = p
        px4 = af.PX4_PREDICT_PERIOD_S
        c = self._att_cfg
        c[af.CFG_Q_ANGLE] = p["EKF2_GYR_NOISE"] ** 2 * px4
        c[af.CFG_Q_BIAS] = p["EKF2_GYR_B_NOISE"] ** 2 * px4
        c[af.CFG_GRAV_VAR] = p["EKF2_GRAV_NOISE"] ** 2
        c[af.CFG_HEAD_VAR] = p["EKF2_HEAD_NOISE"] ** 2
        c[af.CFG_HEAD_GATE] = p["EKF2_HDG_GATE"]
        c[af.CFG_DECL_RAD] = math.radians(p["EKF2_MAG_DECL"])
        c[af.CFG_BIAS_LIM] = p["EKF2_GYR_B_LIM"]
        k = self._pf["cfg"]
        k[pf.CFG_Q_VEL] = p["EKF2_ACC_NOISE"] ** 2 * px4
        k[pf.CFG_Q_ABIAS] = p["EKF2_ACC_B_NOISE"] ** 2 * px4
        k[pf.CFG_Q_HOFF] = BARO_BIAS_NSD_M_S ** 2
        k[pf.CFG_BARO_VAR] = p["EKF2_BARO_NOISE"] ** 2
        k[pf.CFG_POS_GATE] = p["EKF2_GPS_P_GATE"]
        k[pf.CFG_VEL_GATE] = p["EKF2_GPS_V_GATE"]
        k[pf.CFG_HGT_GATE] = p["EKF2_BARO_GATE"]
        k[pf.CFG_HGT_REF_GPS] = 1.0 if int(p["EKF2_HGT_REF"]) == 1 else 0.0
        k[pf.CFG_DELAY_US] = p["EKF2_GPS_DELAY"] * 1000.0
        k[pf.CFG_ABIAS_LIM] = p["EKF2_ABL_LIM"]
        k[pf.CFG_Q_TILT] = c[af.CFG_Q_ANGLE]
        k[pf.CFG_TILT_VAR0] = p["EKF2_ANGERR_INIT"] ** 2
        self._baro_delay_us = int(p["EKF2_BARO_DELAY"] * 1000.0)
        self._gps_delay_us = int(p["EKF2_GPS_DELAY"] * 1000.0)

    def _reset_state(self) -> None:
        p = self._params
        self.revision = 0                  # counts updates: views cache derived values per revision
        self.t_us = 0
        self._t_last: int | None = None
        self.aligned = False
        self.mag_aligned = False
        self._align_sum = np.zeros(3)
        self._align_count = 0
        self._mag_last = np.zeros(3)
        self._have_mag = False
        self._mag_strength_ref = math.nan
        self._t_mag_ok = -SENSOR_TIMEOUT_US
        self._t_head_reject: int | None = None
        self.truth_mode = False
        self._t_truth = -SENSOR_TIMEOUT_US
        self.bad_imu_samples = 0
        self.bad_time_samples = 0
        self._imu_ok = False
        self._h_ref_baro = math.nan
        self._h_ref_gps = math.nan
        self._t_baro = -SENSOR_TIMEOUT_US
        self.origin: LocalOrigin | None = None
        self._gps_checks_since: int | None = None
        self._t_gps = -SENSOR_TIMEOUT_US
        self._gps_pass = False
        b = self._pf
        for key in ("x", "xc", "ring_idx", "baro_idx", "gps_flags", "status"):
            b[key][:] = 0
        pf.reset_covariance(b["P"], p["EKF2_BARO_NOISE"] ** 2, 0.25, p["EKF2_ABIAS_INIT"] ** 2, 0.01,
                            p["EKF2_ANGERR_INIT"] ** 2)
        st = b["status"]
        st[pf.ST_T_POS_REJECT] = -1.0
        st[pf.ST_T_HGT_REJECT] = -1.0
        for key in (pf.ST_T_POS_FUSED, pf.ST_T_VEL_FUSED, pf.ST_T_GPS_HGT_FUSED, pf.ST_T_BARO_FUSED):
            st[key] = -1e18
        b["cfg"][pf.CFG_XY_AIDED] = 0.0

    # ------------------------------------------------------------------ inputs
    def on_ground_truth(self, t_us: int, q_ned_frd, omega_frd_rad_s, lat_deg, lon_deg, alt_m, vel_ned_m_s,
                        accel_frd_m_s2) -> None:
        """Replace the estimate by the simulator's truth (debugging: flying without the filters).
        The first call sets the origin at the truth position; from then on on_sensor only keeps
        the time and the IMU health, and every flag reports the truth as valid."""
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
            self._h_ref_baro = self._h_ref_gps = alt
        self.truth_mode = True
        self._t_truth = t_us
        self.t_us = max(self.t_us, t_us)
        self.q[:] = q / norm
        self.omega_frd[:] = omega
        pos = geodetic_to_local(self.origin, lat, lon, alt)
        xc = self._pf["xc"]
        xc[:] = 0.0
        xc[0:3] = pos
        xc[3:6] = vel
        af.specific_force_to_ned(self.q, acc, self.accel_ned)   # HIL_STATE acc as specific force
        self.aligned = self.mag_aligned = True

    def on_sensor(self, t_us: int, accel, gyro, mag, abs_pressure_hpa, temperature_c) -> None:
        self.revision += 1
        if self._t_last is not None:
            dt_us = t_us - self._t_last
            if dt_us <= 0:
                self.bad_time_samples += 1
                return
            dt = min(dt_us * 1e-6, MAX_IMU_PERIOD_S)
        else:
            dt = NOMINAL_IMU_PERIOD_S
        if not self.aligned or self.truth_mode:
            self._on_sensor_unaligned(t_us, accel, gyro, mag)
            return
        a = accel if type(accel) is np.ndarray and accel.dtype == np.float64 else self._vector(accel, self._in_accel)
        g = gyro if type(gyro) is np.ndarray and gyro.dtype == np.float64 else self._vector(gyro, self._in_gyro)
        if a is None or g is None or a.shape != (3,) or g.shape != (3,):
            self._bad_imu(t_us)
            return
        m = self._in_mag
        mag_mode = ims.MAG_NONE
        if mag is not None:
            m = mag if type(mag) is np.ndarray and mag.dtype == np.float64 and mag.shape == (3,) \
                else self._vector(mag, self._in_mag)
            if m is None:
                m = self._in_mag
                self._have_mag = False
            else:
                mag_mode = ims.MAG_FUSE if self.mag_aligned else ims.MAG_CHECK
        h_rel = self._baro_height_rel(t_us, abs_pressure_hpa)
        b = self._pf
        result = ims.imu_step(
            t_us, dt, a, g, m, mag_mode, MAG_RANGE_GAUSS[0], MAG_RANGE_GAUSS[1], self._mag_strength_ref,
            self._params["EKF2_MAG_CHK_STR"], h_rel, t_us - self._baro_delay_us, ACCEL_RANGE_M_S2 ** 2,
            GYRO_RANGE_RAD_S ** 2, self.q, self.bias_gyro, self.P_att, self._att_cfg, self._att_status,
            self.omega_frd, self._accel, self._gyro, self._mag, self._accel_corr, self.accel_ned, self._a_ned_raw,
            self._R, b["x"], b["P"], b["xc"], b["ring_t"], b["ring_a"], b["ring_R"], b["ring_dt"], b["ring_idx"],
            b["baro_t"], b["baro_h"], b["baro_idx"], b["gps_t"], b["gps_meas"], b["gps_var"], b["gps_flags"],
            b["cfg"], b["status"])
        if result & ims.BAD_IMU:
            self._bad_imu(t_us)
            return
        self._imu_ok = True
        self._t_last = t_us
        self.t_us = t_us
        if mag_mode != ims.MAG_NONE:
            self._have_mag = bool(result & ims.HAVE_MAG)
            if self._have_mag:
                self._after_heading(t_us, mag_mode, bool(result & ims.HEADING_FUSED))
        if result & ims.GPS_DONE:
            self._check_gps_resets()

    def _on_sensor_unaligned(self, t_us: int, accel, gyro, mag) -> None:
        """Before alignment (and in ground-truth mode): read and check the sample, align."""
        if not self._read_imu(accel, gyro):
            self._bad_imu(t_us)
            return
        self._imu_ok = True
        self._t_last = t_us
        self.t_us = t_us
        if self.truth_mode:
            return
        if mag is not None:
            self._read_mag(mag)
        self._accumulate_alignment()

    def _bad_imu(self, t_us: int) -> None:
        self.bad_imu_samples += 1
        self._imu_ok = False
        self._t_last = t_us

    @staticmethod
    def _vector(values, out: np.ndarray) -> np.ndarray | None:
        """A sequence of three numbers as `out` (float64); None if it is not one."""
        try:
            out[0], out[1], out[2] = float(values[0]), float(values[1]), float(values[2])
        except (TypeError, ValueError, IndexError):
            return None
        return out

    def _baro_height_rel(self, t_us: int, abs_pressure_hpa) -> float:
        """Baro height above the baro datum (NaN: no usable sample); sets the datum at the first."""
        if abs_pressure_hpa is None:
            return math.nan
        try:
            h = pressure_altitude_m(float(abs_pressure_hpa))
        except (TypeError, ValueError):
            return math.nan
        if not math.isfinite(h):
            return math.nan
        if math.isnan(self._h_ref_baro):
            self._h_ref_baro = h
        self._t_baro = t_us
        return h - self._h_ref_baro

    def _after_heading(self, t_us: int, mag_mode: int, fused: bool) -> None:
        """Heading bookkeeping after the compiled step: first alignment, or the rejection timer."""
        if mag_mode == ims.MAG_CHECK:          # heading not aligned yet: align it to this sample
            af.fuse_heading(self.q, self.bias_gyro, self.P_att, self._mag, self._att_cfg, self._att_status, True)
            self._set_yaw_variance(self._params["EKF2_HEAD_NOISE"] ** 2)
            self._mag_strength_ref = float(np.linalg.norm(self._mag))
            self.mag_aligned = True
            self._t_mag_ok = t_us
        elif fused:
            self._t_mag_ok = t_us
            self._t_head_reject = None
        elif self._t_head_reject is None:
            self._t_head_reject = t_us
        elif t_us - self._t_head_reject > HEADING_RESET_TIMEOUT_US:
            af.fuse_heading(self.q, self.bias_gyro, self.P_att, self._mag, self._att_cfg, self._att_status, True)
            self._t_head_reject = None

    def _read_imu(self, accel, gyro) -> bool:
        try:
            ax, ay, az = float(accel[0]), float(accel[1]), float(accel[2])
            gx, gy, gz = float(gyro[0]), float(gyro[1]), float(gyro[2])
        except (TypeError, ValueError, IndexError):
            return False
        if not (math.isfinite(ax + ay + az) and math.isfinite(gx + gy + gz)):
            return False
        if ax * ax + ay * ay + az * az > ACCEL_RANGE_M_S2 ** 2 or gx * gx + gy * gy + gz * gz > GYRO_RANGE_RAD_S ** 2:
            return False
        a, g = self._accel, self._gyro
        a[0], a[1], a[2] = ax, ay, az
        g[0], g[1], g[2] = gx, gy, gz
        return True

    def _read_mag(self, mag) -> None:
        try:
            mx, my, mz = float(mag[0]), float(mag[1]), float(mag[2])
        except (TypeError, ValueError, IndexError):
            self._have_mag = False
            return
        strength = math.sqrt(mx * mx + my * my + mz * mz)
        self._have_mag = math.isfinite(strength) and MAG_RANGE_GAUSS[0] <= strength <= MAG_RANGE_GAUSS[1]
        if self._have_mag and math.isfinite(self._mag_strength_ref):
            self._have_mag = abs(strength - self._mag_strength_ref) <= self._params["EKF2_MAG_CHK_STR"]
        if self._have_mag:
            m = self._mag
            m[0], m[1], m[2] = mx, my, mz

    def _accumulate_alignment(self) -> None:
        self._align_sum += self._accel
        self._align_count += 1
        if self._align_count < ALIGN_SAMPLES:
            return
        mean = self._align_sum / self._align_count
        if not af.align_from_accel_mag(mean, self._mag, self._have_mag, self._att_cfg[af.CFG_DECL_RAD], self.q):
            self._align_sum[:] = 0.0
            self._align_count = 0
            return
        p = self._params
        self.P_att[:] = 0.0
        for i in range(3):
            self.P_att[i, i] = p["EKF2_ANGERR_INIT"] ** 2
            self.P_att[3 + i, 3 + i] = p["EKF2_GBIAS_INIT"] ** 2
        self._set_yaw_variance(p["EKF2_HEAD_NOISE"] ** 2 if self._have_mag else math.pi ** 2)
        self.mag_aligned = self._have_mag
        if self._have_mag:
            self._mag_strength_ref = float(np.linalg.norm(self._mag))
            self._t_mag_ok = self.t_us
        self.aligned = True

    def _set_yaw_variance(self, var: float) -> None:
        """Set the variance of rotation about NED down (body-frame error covariance)."""
        R = np.empty((3, 3))
        af.quat_to_dcm(self.q, R)
        d = R[2, :]  # body-frame direction of NED down
        Pw = R @ self.P_att[:3, :3] @ R.T
        Pw[2, :] = 0.0
        Pw[:, 2] = 0.0
        Pw[2, 2] = var
        self.P_att[:3, :3] = R.T @ Pw @ R
        self.P_att[:3, 3:] -= np.outer(d, d @ self.P_att[:3, 3:])
        self.P_att[3:, :3] = self.P_att[:3, 3:].T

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
        p = self._params
        # unknown accuracy (NaN, HIL_GPS 65535) passes the accuracy checks and uses the noise floors
        eph = p["EKF2_GPS_P_NOISE"] if math.isnan(eph) else eph
        epv = GPS_VERTICAL_NOISE_FACTOR * p["EKF2_GPS_P_NOISE"] if math.isnan(epv) else epv
        ok = (fix_type >= FIX_TYPE_3D and satellites >= p["EKF2_REQ_NSATS"]
              and math.isfinite(lat + lon + alt + vn + ve + vd + eph + epv)
              and -90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0
              and eph <= p["EKF2_REQ_EPH"] and epv <= p["EKF2_REQ_EPV"])
        self._gps_pass = ok
        if not ok:
            self._gps_checks_since = None
            return
        self._t_gps = t_us
        if self._gps_checks_since is None:
            self._gps_checks_since = t_us
        if t_us - self._gps_checks_since < p["EKF2_REQ_GPS_H"] * 1e6 or not self.aligned \
                or math.isnan(self._h_ref_baro):
            return
        b = self._pf
        if self.origin is None:
            self._start_gps_aiding(lat, lon, alt, vn, ve, vd, eph, t_us)
        pos = geodetic_to_local(self.origin, lat, lon, alt)
        meas, var = b["gps_meas"], b["gps_var"]
        meas[pf.G_PN], meas[pf.G_PE] = pos[0], pos[1]
        meas[pf.G_ALT] = alt - self._h_ref_gps
        meas[pf.G_VN], meas[pf.G_VE], meas[pf.G_VD] = vn, ve, vd
        var_h = max(eph, p["EKF2_GPS_P_NOISE"]) ** 2
        var[pf.G_PN] = var[pf.G_PE] = var_h
        var[pf.G_ALT] = max(epv, GPS_VERTICAL_NOISE_FACTOR * p["EKF2_GPS_P_NOISE"]) ** 2
        var[pf.G_VN] = var[pf.G_VE] = var[pf.G_VD] = p["EKF2_GPS_V_NOISE"] ** 2
        b["gps_t"][0] = t_us - self._gps_delay_us
        b["gps_flags"][:] = (1, 1, 1, 1)
        self._gps_fix = (lat, lon, alt, vn, ve, vd, eph, epv)

    def _start_gps_aiding(self, lat, lon, alt, vn, ve, vd, eph, t_us) -> None:
        """First good fix: it becomes the local origin (its lat/lon, the baro datum's altitude)."""
        b = self._pf
        x, xc, P = b["x"], b["xc"], b["P"]
        hgt_ref_gps = b["cfg"][pf.CFG_HGT_REF_GPS] > 0.5
        self._h_ref_gps = alt + x[2]   # GPS altitude of local down = 0, so h_off starts at 0
        origin_alt = self._h_ref_gps if hgt_ref_gps else self._h_ref_baro
        self.origin = LocalOrigin(lat, lon, origin_alt)
        # the fix describes the horizon: position 0 there, velocity the GPS's
        for i, v in ((0, vn), (1, ve)):
            x[i] = 0.0
            x[3 + i] = v
            for j in range(pf.N_STATES):
                P[i, j] = P[j, i] = 0.0
                P[3 + i, j] = P[j, 3 + i] = 0.0
            P[i, i] = max(eph, self._params["EKF2_GPS_P_NOISE"]) ** 2
            P[3 + i, 3 + i] = self._params["EKF2_GPS_V_NOISE"] ** 2
        b["cfg"][pf.CFG_XY_AIDED] = 1.0
        self._replay_current()

    def _replay_current(self) -> None:
        b = self._pf
        pf.replay_current(b["x"], b["xc"], b["ring_t"], b["ring_a"], b["ring_R"], b["ring_dt"], b["ring_idx"])

    def _check_gps_resets(self) -> None:
        """GPS rejected for longer than RESET_TIMEOUT_US: reset position/height to it."""
        b = self._pf
        st, x, xc, P = b["status"], b["x"], b["xc"], b["P"]
        horizon = st[pf.ST_T_HORIZON]
        meas = b["gps_meas"]
        if st[pf.ST_T_POS_REJECT] >= 0.0 and horizon - st[pf.ST_T_POS_REJECT] > RESET_TIMEOUT_US:
            for i in range(2):
                x[i] = meas[i]
                x[3 + i] = meas[3 + i]
                for j in range(pf.N_STATES):
                    P[i, j] = P[j, i] = P[3 + i, j] = P[j, 3 + i] = 0.0
                P[i, i] = b["gps_var"][i]
                P[3 + i, 3 + i] = b["gps_var"][3 + i]
            st[pf.ST_T_POS_REJECT] = -1.0
        if st[pf.ST_T_HGT_REJECT] >= 0.0 and horizon - st[pf.ST_T_HGT_REJECT] > RESET_TIMEOUT_US:
            if b["cfg"][pf.CFG_HGT_REF_GPS] > 0.5:   # GPS is the reference: move the height to it
                x[2] = -meas[pf.G_ALT]
            else:                                     # baro is the reference: re-anchor the GPS offset
                x[pf.IX_OFF] = meas[pf.G_ALT] + x[2]
            st[pf.ST_T_HGT_REJECT] = -1.0
        self._replay_current()

    # ------------------------------------------------------------------ outputs
    @property
    def height_reference_m(self) -> float:
        """Altitude AMSL of local down = 0 (the baro datum, or the GPS one with EKF2_HGT_REF 1);
        NaN until set."""
        return self._h_ref_gps if self._pf["cfg"][pf.CFG_HGT_REF_GPS] > 0.5 else self._h_ref_baro

    @property
    def yaw_rad(self) -> float:
        q = self.q
        return math.atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]))

    def flags(self) -> EstimatorFlags:
        af.world_attitude_std(self.q, self.P_att, self._std)
        return self._flags(float(self._std[0]), float(self._std[1]))

    def _flags(self, tilt_std: float, yaw_std: float) -> EstimatorFlags:
        if self.truth_mode:
            ok = self.t_us - self._t_truth <= SENSOR_TIMEOUT_US
            return EstimatorFlags(gyro_ok=ok, accel_ok=ok, mag_ok=ok, baro_ok=ok, gps_ok=ok, attitude_ok=ok,
                                  velocity_ok=ok, position_xy_ok=ok, position_z_ok=ok, position_ok=ok, converged=ok)
        st = self._pf["status"]
        t = self.t_us
        horizon = st[pf.ST_T_HORIZON]
        p = self._params
        imu_ok = self._imu_ok and self.aligned
        mag_ok = self.mag_aligned and t - self._t_mag_ok <= SENSOR_TIMEOUT_US
        baro_ok = t - self._t_baro <= SENSOR_TIMEOUT_US and horizon - st[pf.ST_T_BARO_FUSED] <= SENSOR_TIMEOUT_US
        gps_ok = (self._gps_pass and t - self._t_gps <= SENSOR_TIMEOUT_US and self._gps_checks_since is not None
                  and t - self._gps_checks_since >= p["EKF2_REQ_GPS_H"] * 1e6)
        attitude_ok = (self.aligned and self.mag_aligned and tilt_std < ATTITUDE_TILT_STD_OK_RAD
                       and yaw_std < ATTITUDE_YAW_STD_OK_RAD)
        xy_aided = self._pf["cfg"][pf.CFG_XY_AIDED] > 0.5
        noaid = p["EKF2_NOAID_TOUT"]
        velocity_ok = xy_aided and horizon - st[pf.ST_T_VEL_FUSED] <= noaid
        pos_xy_ok = xy_aided and horizon - st[pf.ST_T_POS_FUSED] <= noaid
        pos_z_ok = horizon - max(st[pf.ST_T_BARO_FUSED], st[pf.ST_T_GPS_HGT_FUSED]) <= HGT_FUSION_TIMEOUT_US
        P = self._pf["P"]
        converged = (imu_ok and attitude_ok and mag_ok and baro_ok and gps_ok and velocity_ok and pos_xy_ok
                     and pos_z_ok and max(P[0, 0], P[1, 1], P[2, 2]) < CONVERGED_POS_STD_M ** 2
                     and max(P[3, 3], P[4, 4], P[5, 5]) < CONVERGED_VEL_STD_M_S ** 2)
        return EstimatorFlags(gyro_ok=imu_ok, accel_ok=imu_ok, mag_ok=bool(mag_ok), baro_ok=bool(baro_ok),
                              gps_ok=bool(gps_ok), attitude_ok=bool(attitude_ok), velocity_ok=bool(velocity_ok),
                              position_xy_ok=bool(pos_xy_ok), position_z_ok=bool(pos_z_ok),
                              position_ok=bool(pos_xy_ok and pos_z_ok), converged=bool(converged))

    def snapshot(self) -> Estimate:
        b = self._pf
        xc, st = b["xc"], b["status"]
        origin = self.origin
        v = self._packed
        pack_snapshot(self.q, self.omega_frd, xc, self.accel_ned, self.bias_gyro, self.P_att, b["P"],
                      math.nan if origin is None else origin.lat_deg, 0.0 if origin is None else origin.lon_deg, v)
        v = v.copy()
        v.flags.writeable = False
        hgt_ref_gps = b["cfg"][pf.CFG_HGT_REF_GPS] > 0.5
        hgt_ref = self._h_ref_gps if hgt_ref_gps else self._h_ref_baro
        alt = hgt_ref - v[V_POS + 2] if math.isfinite(hgt_ref) else math.nan
        baro_offset = 0.0  # baro altitude minus GPS altitude as the filter sees them
        if math.isfinite(self._h_ref_gps):
            baro_offset = self._h_ref_baro - self._h_ref_gps + (1.0 if hgt_ref_gps else -1.0) * xc[pf.IX_OFF]
        ratios = TestRatios(mag_heading=float(self._att_status[af.ST_HEAD_RATIO]),
                            gps_vel=float(st[pf.ST_RATIO_VEL]), gps_pos=float(st[pf.ST_RATIO_POS]),
                            gps_hgt=float(st[pf.ST_RATIO_GPS_HGT]), baro_hgt=float(st[pf.ST_RATIO_BARO]))
        tilt_std, yaw_std = float(v[V_TILT_STD]), float(v[V_YAW_STD])
        return Estimate(
            t_us=self.t_us, q_ned_frd=v[V_Q:V_Q + 4], roll_rad=float(v[V_ROLL]), pitch_rad=float(v[V_PITCH]),
            yaw_rad=float(v[V_YAW]), omega_frd_rad_s=v[V_OMEGA:V_OMEGA + 3], pos_ned_m=v[V_POS:V_POS + 3],
            vel_ned_m_s=v[V_VEL:V_VEL + 3], accel_ned_m_s2=v[V_ACC:V_ACC + 3], lat_deg=float(v[V_LAT]),
            lon_deg=float(v[V_LON]), alt_m=float(alt), origin=origin, gyro_bias_frd_rad_s=v[V_GBIAS:V_GBIAS + 3],
            accel_bias_ned_m_s2=v[V_ABIAS:V_ABIAS + 3], baro_offset_m=float(baro_offset),
            pos_std_ned_m=v[V_POS_STD:V_POS_STD + 3], vel_std_ned_m_s=v[V_VEL_STD:V_VEL_STD + 3],
            tilt_std_rad=tilt_std, yaw_std_rad=yaw_std, flags=self._flags(tilt_std, yaw_std), test_ratios=ratios)
