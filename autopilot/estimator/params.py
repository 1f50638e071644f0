"""Estimator parameters (PX4 EKF2 names; defaults are PX4's unless the description says why not).

Sources: PX4-Autopilot src/modules/ekf2/module.yaml, params_gnss.yaml, params_barometer.yaml,
params_magnetometer.yaml, params_gyro_bias.yaml, params_accel_bias.yaml, params_gravity.yaml.
"""
from __future__ import annotations

from autopilot.params.definitions import ParamDef

ESTIMATOR_PARAMS: tuple[ParamDef, ...] = (
    # --- IMU noise: process noise of both filters
    ParamDef("EKF2_GYR_NOISE", 0.015, "rad/s", 0.0001, 0.1,
             "Rate gyro noise for covariance prediction (attitude filter process noise)"),
    ParamDef("EKF2_ACC_NOISE", 0.35, "m/s^2", 0.01, 1.0,
             "Accelerometer noise for covariance prediction (velocity filter process noise)"),
    ParamDef("EKF2_GYR_B_NOISE", 0.001, "rad/s^2", 0.0, 0.01,
             "Process noise for IMU rate gyro bias prediction"),
    ParamDef("EKF2_ACC_B_NOISE", 0.003, "m/s^3", 0.0, 0.01,
             "Process noise for IMU accelerometer bias prediction"),
    ParamDef("EKF2_GBIAS_INIT", 0.1, "rad/s", 0.0, 0.2, "1-sigma IMU gyro switch-on bias"),
    ParamDef("EKF2_ABIAS_INIT", 0.2, "m/s^2", 0.0, 0.5, "1-sigma IMU accelerometer switch-on bias"),
    ParamDef("EKF2_ANGERR_INIT", 0.1, "rad", 0.0, 0.5,
             "1-sigma tilt angle uncertainty after gravity vector alignment"),
    ParamDef("EKF2_GYR_B_LIM", 0.15, "rad/s", 0.0, 0.4, "Gyro bias learning limit"),
    ParamDef("EKF2_ABL_LIM", 0.4, "m/s^2", 0.0, 0.8, "Accelerometer bias learning limit"),
    ParamDef("EKF2_GRAV_NOISE", 0.1, "g0", 0.1, 10.0,
             "Accelerometer direction noise as an observation of gravity (tilt correction), fused "
             "only while no GPS velocity aids (as PX4 EKF2): before the first fix and after GPS "
             "loss. Default differs from PX4 (1.0): 0.1 g0 gives a ~4 s correction time constant "
             "for the alignment on the ground and the gyro bias learnt there"),
    # --- magnetometer heading
    ParamDef("EKF2_HEAD_NOISE", 0.3, "rad", 0.01, 1.0, "Measurement noise for magnetic heading fusion"),
    ParamDef("EKF2_HDG_GATE", 2.6, "SD", 1.0, 100.0, "Gate size for heading fusion"),
    ParamDef("EKF2_MAG_DECL", 3.547, "deg", -180.0, 180.0,
             "Magnetic declination, east of true north. Default: the value at PX4's default home "
             "(47.397742 N 8.545594 E, 488 m), WMM2025 at 2026.0 per NOAA's wmm-calculator; set it "
             "for other places (this stack has no declination table)"),
    ParamDef("EKF2_MAG_CHK_STR", 0.2, "gauss", 0.0, 1.0,
             "Magnetic field strength check tolerance around the strength seen at alignment"),
    # --- GNSS
    ParamDef("EKF2_GPS_DELAY", 110.0, "ms", 0.0, 300.0, "GPS measurement delay relative to IMU measurements"),
    ParamDef("EKF2_GPS_P_NOISE", 0.5, "m", 0.01, 10.0, "Measurement noise for GNSS position (floor under eph)"),
    ParamDef("EKF2_GPS_V_NOISE", 0.3, "m/s", 0.01, 5.0, "Measurement noise for GNSS velocity"),
    ParamDef("EKF2_GPS_P_GATE", 5.0, "SD", 1.0, 100.0, "Gate size for GNSS position fusion"),
    ParamDef("EKF2_GPS_V_GATE", 5.0, "SD", 1.0, 100.0, "Gate size for GNSS velocity fusion"),
    ParamDef("EKF2_REQ_EPH", 3.0, "m", 2.0, 100.0, "Required EPH to use GPS"),
    ParamDef("EKF2_REQ_EPV", 5.0, "m", 2.0, 100.0, "Required EPV to use GPS"),
    ParamDef("EKF2_REQ_NSATS", 6.0, "", 4.0, 12.0, "Required satellite count to use GPS", is_int=True),
    ParamDef("EKF2_REQ_GPS_H", 10.0, "s", 0.1, 100.0, "Required GPS health time on startup"),
    ParamDef("EKF2_NOAID_TOUT", 5000000.0, "us", 500000.0, 10000000.0,
             "Maximum inertial dead-reckoning time before the horizontal solution is reported invalid",
             is_int=True),
    # --- barometer and height reference
    ParamDef("EKF2_BARO_DELAY", 0.0, "ms", 0.0, 300.0, "Barometer measurement delay relative to IMU measurements"),
    ParamDef("EKF2_BARO_NOISE", 3.5, "m", 0.01, 15.0, "Measurement noise for barometric altitude"),
    ParamDef("EKF2_BARO_GATE", 5.0, "SD", 1.0, 100.0, "Gate size for barometric and GPS height fusion"),
    ParamDef("EKF2_HGT_REF", 0.0, "enum", 0.0, 1.0,
             "Height reference: 0 barometer, 1 GPS. The other sensor's offset is estimated. Default "
             "differs from PX4 (GPS): the barometer's error wanders over minutes, the GPS height's "
             "over tens of seconds, so the barometer gives the steadier hover", is_int=True),
)
