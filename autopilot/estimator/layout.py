"""Index layout of the flat float64 arrays the estimator's numba kernels share with `Estimator`.

As sitl/dynamics/layout.py: one array per role, every slot named once here with its unit and
frame, the arrays passed whole to the kernels (imu_step, position_step, pack_snapshot).
"""

# ---- attitude filter state (Estimator.att_state)
ATT_Q_NED_FRD = 0                # 4: [w, x, y, z], rotation body FRD -> NED, unit
ATT_GYRO_BIAS_FRD_RAD_S = 4      # 3: gyro bias, body FRD, rad/s
N_ATT_STATE = 7

# ---- attitude error state: rows and columns of the attitude covariance (Estimator.att_cov)
ATT_ERR_ROT_FRD_RAD = 0          # 3: rotation error, body FRD, rad (q_true = q exp(dtheta))
ATT_ERR_GYRO_BIAS_FRD_RAD_S = 3  # 3: gyro bias error, body FRD, rad/s
N_ATT_ERR = 6

# ---- position filter state: one row per time (Estimator.pos_state), the same slots index the
# rows and columns of its covariance (Estimator.pos_cov, of the delayed-horizon row)
POS_NED_M = 0                    # 3: position from the local origin, NED, m
VEL_NED_M_S = 3                  # 3: velocity, NED, m/s
ACCEL_BIAS_FRD_M_S2 = 6          # 3: accelerometer bias, body FRD, m/s^2
HGT_OFFSET_M = 9                 # offset of the height sensor that is not the reference, m
TILT_ERR_NE_RAD = 10             # 2: attitude tilt error about north and east, rad
N_POS_STATE = 12
ROW_HORIZON = 0                  # pos_state row: the delayed horizon (t_now - EKF2_GPS_DELAY)
ROW_NOW = 1                      # pos_state row: the current time (horizon replayed through the ring)
N_POS_ROWS = 2

# ---- filter parameters (Estimator.params: set by apply_params, read by both filters)
K_GYRO_ANGLE_VAR_RATE_RAD2_S = 0       # gyro angle random walk variance rate
K_GYRO_BIAS_VAR_RATE_RAD2_S3 = 1       # gyro bias random walk variance rate, (rad/s)^2/s
K_GRAVITY_DIR_VAR_RAD2 = 2             # direction noise of the accelerometer as a gravity observation
K_HEADING_VAR_RAD2 = 3                 # magnetic heading noise
K_HEADING_GATE_SD = 4
K_MAG_DECL_RAD = 5
K_GYRO_BIAS_LIM_RAD_S = 6
K_VEL_VAR_RATE_M2_S3 = 7               # velocity random walk variance rate, (m/s)^2/s
K_ACCEL_BIAS_VAR_RATE_M2_S5 = 8        # accelerometer bias random walk variance rate, (m/s^2)^2/s
K_HGT_OFFSET_VAR_RATE_M2_S = 9
K_BARO_VAR_M2 = 10
K_POS_GATE_SD = 11
K_VEL_GATE_SD = 12
K_HGT_GATE_SD = 13
K_HGT_REF_GPS = 14                     # 1.0: GPS is the height reference (EKF2_HGT_REF 1)
K_GPS_DELAY_US = 15
K_ACCEL_BIAS_LIM_M_S2 = 16
K_XY_AIDED = 17                        # 1.0 once horizontal aiding started (else north/east held at 0)
K_TILT_VAR_RATE_RAD2_S = 18            # tilt error random walk variance rate
K_MAG_MIN_GAUSS = 19                   # plausible field strength band
K_MAG_MAX_GAUSS = 20
K_MAG_REF_GAUSS = 21                   # field strength at the heading alignment (NaN before)
K_MAG_TOL_GAUSS = 22                   # allowed deviation from K_MAG_REF_GAUSS (EKF2_MAG_CHK_STR)
K_ACCEL_RANGE2_M2_S4 = 23              # accelerometer full scale, squared
K_GYRO_RANGE2_RAD2_S2 = 24             # gyro full scale, squared
N_PARAMS = 25

# ---- filter status (Estimator.status: written by the kernels)
ST_HEAD_RATIO = 0                # heading innovation test ratio
ST_HEAD_INNOV_RAD = 1
ST_HEAD_FUSED = 2                # 1.0 if the last heading sample was fused
ST_GRAV_ANGLE_RAD = 3            # between measured and predicted down (last sample fused)
ST_T_HORIZON_US = 4              # time of the delayed horizon
ST_RATIO_POS = 5                 # GPS position test ratio (max of north, east)
ST_RATIO_VEL = 6                 # GPS velocity test ratio (max of the three axes)
ST_RATIO_GPS_HGT = 7
ST_RATIO_BARO = 8
ST_T_POS_FUSED_US = 9            # horizon time of the last accepted fusion of each kind
ST_T_VEL_FUSED_US = 10
ST_T_GPS_HGT_FUSED_US = 11
ST_T_BARO_FUSED_US = 12
ST_GPS_DONE = 13                 # 1.0 when the pending fix has been processed
ST_T_POS_REJECT_US = 14          # first rejection of a run of rejected GPS positions (-1: none)
ST_T_HGT_REJECT_US = 15
ST_TILT_CORR_N_RAD = 16          # tilt correction about north not yet applied to the attitude
ST_TILT_CORR_E_RAD = 17          # ... about east
N_STATUS = 18

# ---- one IMU sample handed to imu_step (Estimator's input buffer)
IN_T_US = 0                      # sample time (an integer, exact in float64)
IN_DT_S = 1                      # integration step
IN_ACCEL_FRD_M_S2 = 2            # 3: specific force, body FRD
IN_GYRO_FRD_RAD_S = 5            # 3: body rate, FRD
IN_MAG_FRD_GAUSS = 8             # 3: field, body FRD
IN_MAG_MODE = 11                 # MAG_NONE / MAG_FUSE / MAG_CHECK (imu_step.py)
IN_BARO_HGT_M = 12               # baro height above the baro datum (NaN: no sample)
IN_BARO_T_US = 13                # measurement time of the baro sample (t - EKF2_BARO_DELAY)
N_IN = 14

# ---- the last accepted sensor samples (Estimator.sample)
SMP_ACCEL_FRD_M_S2 = 0           # 3
SMP_GYRO_FRD_RAD_S = 3           # 3
SMP_MAG_FRD_GAUSS = 6            # 3: the last mag sample that passed the strength checks
N_SAMPLE = 9

# ---- the estimate the controllers and the view read (Estimator.nav), current time
NAV_Q_NED_FRD = 0                # 4: [w, x, y, z], body FRD -> NED
NAV_OMEGA_FRD_RAD_S = 4          # 3: bias-corrected body rate
NAV_POS_NED_M = 7                # 3: from the local origin
NAV_VEL_NED_M_S = 10             # 3
NAV_ACCEL_NED_M_S2 = 13          # 3: kinematic acceleration (gravity removed, bias corrected)
N_NAV = 16

# ---- delayed IMU samples (Estimator.imu_ring, one row per sample waiting for the horizon)
RING_T_US = 0
RING_DT_S = 1
RING_ACCEL_NED_M_S2 = 2          # 3: R f + g, the kinematic acceleration the accelerometer implies, NED
RING_R_NED_FRD = 5               # 9: row-major rotation body FRD -> NED the sample was rotated with
N_RING_COLS = 14
IMU_RING = 128                   # rows: > EKF2_GPS_DELAY max 300 ms at 250 Hz (75 samples)

# ---- delayed baro samples (Estimator.baro_ring)
BARO_T_US = 0                    # measurement time
BARO_HGT_M = 1                   # height above the baro datum
N_BARO_COLS = 2
BARO_RING = 128

# ---- ring heads and counts (Estimator.ring_index, int64)
RI_IMU_HEAD = 0
RI_IMU_COUNT = 1
RI_BARO_HEAD = 2
RI_BARO_COUNT = 3
N_RING_INDEX = 4

# ---- the pending GPS fix (Estimator.gps)
GPS_T_US = 0                     # measurement time of the pending fix (receive time - EKF2_GPS_DELAY)
GPS_MEAS = 1                     # 6: measurement, slots G_* below
GPS_VAR = 7                      # 6: its variances, slots G_* below, m^2 and (m/s)^2
GPS_USE_POS = 13                 # 1.0: fuse the horizontal position
GPS_USE_VEL = 14                 # 1.0: fuse the velocity
GPS_USE_HGT = 15                 # 1.0: fuse the height
GPS_PENDING = 16                 # 1.0 while the fix waits for the horizon
N_GPS = 17
G_POS_N_M = 0                    # within GPS_MEAS / GPS_VAR: local north
G_POS_E_M = 1                    # local east
G_ALT_M = 2                      # altitude above the GPS height datum
G_VEL_N_M_S = 3
G_VEL_E_M_S = 4
G_VEL_D_M_S = 5
N_G = 6

# ---- the packed snapshot an Estimate's arrays are views of (snapshot.pack_snapshot)
V_Q_NED_FRD = 0                  # 4: [w, x, y, z]
V_OMEGA_FRD_RAD_S = 4            # 3
V_POS_NED_M = 7                  # 3
V_VEL_NED_M_S = 10               # 3
V_ACCEL_NED_M_S2 = 13            # 3: kinematic acceleration
V_GYRO_BIAS_FRD_RAD_S = 16       # 3
V_ACCEL_BIAS_NED_M_S2 = 19       # 3: the filter's body-frame bias rotated into NED
V_POS_STD_NED_M = 22             # 3: 1-sigma
V_VEL_STD_NED_M_S = 25           # 3: 1-sigma
V_ROLL_RAD = 28
V_PITCH_RAD = 29
V_YAW_RAD = 30
V_TILT_STD_RAD = 31              # 1-sigma, max of the rotation about NED north and east
V_YAW_STD_RAD = 32               # 1-sigma, rotation about NED down
V_LAT_DEG = 33                   # NaN until the origin is set
V_LON_DEG = 34
N_SNAPSHOT = 35
