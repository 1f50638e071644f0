"""SensorSuite: readings at rest, rotation, latency, determinism, flags, bad input."""

import dataclasses
import math

import numpy as np
import pytest

from sitl.airframe import load_airframe
from sitl.dynamics import Truth, Vehicle
from sitl.environment import GRAVITY_M_S2, isa, magnetic_field_ned_gauss
from sitl.geo import DEFAULT_HOME, geodetic_to_ned
from sitl.sensors import (
    STANDALONE_GPS,
    GpsParams,
    HilSensorSample,
    SensorParams,
    BarometerParams,
    SensorSuite,
)
from sitl.sensors.samples import (
    HIL_SENSOR_FIELDS_UPDATED,
    HIL_SENSOR_UPDATED_ABS_PRESSURE,
    HIL_SENSOR_UPDATED_DIFF_PRESSURE,
    HIL_SENSOR_UPDATED_RESET,
    HIL_SENSOR_UPDATED_TEMPERATURE,
    HIL_SENSOR_UPDATED_XACC,
)

PERIOD_US = 4000  # 250 Hz


def truth(pos=(0.0, 0.0, 0.0), vel=(0.0, 0.0, 0.0), q=(1.0, 0.0, 0.0, 0.0), omega=(0.0, 0.0, 0.0),
          force=(0.0, 0.0, -GRAVITY_M_S2), on_ground=True):
    """A steady state: the means over the IMU period equal the instantaneous force and rate."""
    return Truth(
        pos_ned_m=np.array(pos, dtype=float),
        vel_ned_m_s=np.array(vel, dtype=float),
        q_ned_frd=np.array(q, dtype=float),
        omega_frd_rad_s=np.array(omega, dtype=float),
        specific_force_frd_m_s2=np.array(force, dtype=float),
        rotor_w_rad_s=np.zeros(4),
        servo_angle_rad=np.zeros(0),
        on_ground=on_ground,
        mean_specific_force_frd_m_s2=np.array(force, dtype=float),
        mean_omega_frd_rad_s=np.array(omega, dtype=float),
    )


REST = truth()
HOME_FIELD = np.asarray(magnetic_field_ned_gauss(DEFAULT_HOME.lat_deg, DEFAULT_HOME.lon_deg, DEFAULT_HOME.alt_m), float)


def yaw_quaternion(yaw_rad):
    return (math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2))


def run_hil(suite, n, state=REST, start_us=0):
    """n samples at 250 Hz; also returns the biases used in each sample."""
    out, accel_bias, gyro_bias, mag_bias, baro_drift = [], [], [], [], []
    for k in range(n):
        out.append(suite.sample_hil_sensor(start_us + k * PERIOD_US, state))
        accel_bias.append(suite.imu.accel_bias_m_s2)
        gyro_bias.append(suite.imu.gyro_bias_rad_s)
        mag_bias.append(suite.magnetometer.bias_gauss)
        baro_drift.append(suite.barometer.drift_pa)
    return np.array(out, dtype=float), np.array(accel_bias), np.array(gyro_bias), np.array(mag_bias), np.array(baro_drift)


# ---------------------------------------------------------------- exact readings (noise=False)
def test_exact_readings_at_rest():
    suite = SensorSuite(DEFAULT_HOME, seed=1, noise=False)
    s = suite.sample_hil_sensor(0, REST)
    assert isinstance(s, HilSensorSample)
    assert (s.xacc, s.yacc, s.zacc) == (0.0, 0.0, -GRAVITY_M_S2), s
    assert (s.xgyro, s.ygyro, s.zgyro) == (0.0, 0.0, 0.0), s
    assert np.array_equal(s.mag_frd_gauss, HOME_FIELD), (s.mag_frd_gauss, HOME_FIELD)
    pressure_pa, temperature_k, _ = isa(DEFAULT_HOME.alt_m)
    assert s.abs_pressure == pytest.approx(pressure_pa / 100.0, rel=1e-15), (s.abs_pressure, pressure_pa)
    assert s.diff_pressure == 0.0
    assert s.pressure_alt == DEFAULT_HOME.alt_m, s.pressure_alt
    assert s.temperature == pytest.approx(temperature_k - 273.15, abs=1e-12), s.temperature
    # about 955 hPa and 11.8 degC at 488 m in the ISA
    assert 950.0 < s.abs_pressure < 960.0 and 11.0 < s.temperature < 12.5, s


def test_barometer_follows_altitude():
    suite = SensorSuite(DEFAULT_HOME, seed=1, noise=False)
    s = suite.sample_hil_sensor(0, truth(pos=(0.0, 0.0, -100.0)))  # 100 m up
    assert s.pressure_alt == pytest.approx(588.0, abs=1e-9), s.pressure_alt
    assert s.abs_pressure == pytest.approx(isa(588.0)[0] / 100.0, rel=1e-15), s.abs_pressure
    # about 1.1 hPa per 10 m near sea level
    assert 10.5 < (isa(488.0)[0] - isa(588.0)[0]) / 100.0 < 11.7


def test_exact_gps_at_home():
    suite = SensorSuite(DEFAULT_HOME, seed=1, noise=False)
    fix = suite.sample_gps(0, REST)
    assert fix is not None
    assert (fix.lat_deg, fix.lon_deg, fix.alt_m) == (DEFAULT_HOME.lat_deg, DEFAULT_HOME.lon_deg, DEFAULT_HOME.alt_m), fix
    assert np.array_equal(fix.vel_ned_m_s, np.zeros(3)) and fix.ground_speed_m_s == 0.0, fix
    assert (fix.fix_type, fix.satellites_visible, fix.eph_m, fix.epv_m) == (3, 10, 0.9, 1.78), fix


# ---------------------------------------------------------------- rotation
@pytest.mark.parametrize("yaw_deg", [90.0, -90.0, 180.0, 30.0])
def test_magnetometer_rotates_with_yaw(yaw_deg):
    suite = SensorSuite(DEFAULT_HOME, seed=1, noise=False)
    yaw = math.radians(yaw_deg)
    s = suite.sample_hil_sensor(0, truth(q=yaw_quaternion(yaw)))
    n, e, d = HOME_FIELD
    # body x points along bearing yaw; body y 90 deg to its right
    expected = (n * math.cos(yaw) + e * math.sin(yaw), -n * math.sin(yaw) + e * math.cos(yaw), d)
    assert np.allclose(s.mag_frd_gauss, expected, atol=1e-12), (s.mag_frd_gauss, expected)
    if yaw_deg == 90.0:
        assert np.allclose(s.mag_frd_gauss, (e, -n, d), atol=1e-12), s.mag_frd_gauss


def test_magnetometer_rotates_with_roll():
    suite = SensorSuite(DEFAULT_HOME, seed=1, noise=False)
    roll = math.radians(90.0)  # right wing down: body y points down, body z points west
    s = suite.sample_hil_sensor(0, truth(q=(math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0)))
    n, e, d = HOME_FIELD
    assert np.allclose(s.mag_frd_gauss, (n, d, -e), atol=1e-12), (s.mag_frd_gauss, HOME_FIELD)


def test_non_unit_quaternion_is_normalised():
    suite = SensorSuite(DEFAULT_HOME, seed=1, noise=False)
    s = suite.sample_hil_sensor(0, truth(q=np.array(yaw_quaternion(0.7)) * 1.01))
    ref = SensorSuite(DEFAULT_HOME, seed=1, noise=False).sample_hil_sensor(0, truth(q=yaw_quaternion(0.7)))
    assert np.allclose(s.mag_frd_gauss, ref.mag_frd_gauss, atol=1e-12), (s, ref)


def test_imu_reports_truth_in_body_frame_unchanged():
    suite = SensorSuite(DEFAULT_HOME, seed=1, noise=False)
    s = suite.sample_hil_sensor(0, truth(q=yaw_quaternion(1.0), omega=(0.1, -0.2, 0.3), force=(1.0, 2.0, -9.0)))
    assert s.accel_frd_m_s2 == (1.0, 2.0, -9.0) and s.gyro_frd_rad_s == (0.1, -0.2, 0.3), s


# ---------------------------------------------------------------- noisy readings at rest
def test_noisy_imu_at_rest_statistics():
    n = 25000  # 100 s at 250 Hz
    p = SensorParams().imu
    suite = SensorSuite(DEFAULT_HOME, seed=11, noise=True)
    data, accel_bias, gyro_bias, _, _ = run_hil(suite, n)
    accel, gyro = data[:, 1:4], data[:, 4:7]
    accel_white = p.accel_noise_density / math.sqrt(PERIOD_US * 1e-6)  # 0.063 m/s^2
    gyro_white = p.gyro_noise_density / math.sqrt(PERIOD_US * 1e-6)  # 5.4e-3 rad/s
    # residual after removing the bias in force at each sample is the white noise exactly
    accel_res = accel - np.array([0.0, 0.0, -GRAVITY_M_S2]) - accel_bias
    gyro_res = gyro - gyro_bias
    for name, res, sigma in (("accel", accel_res, accel_white), ("gyro", gyro_res, gyro_white)):
        mean, std = res.mean(axis=0), res.std(axis=0)
        assert np.all(np.abs(mean) < 4 * sigma / math.sqrt(n)), (name, mean, sigma)
        assert np.all(np.abs(std / sigma - 1) < 0.03), (name, std, sigma)
    # the raw mean sits within the bias envelope: turn-on sigma plus Gauss-Markov steady-state sigma
    accel_env = math.hypot(p.accel_turn_on_bias_sigma, p.accel_bias_random_walk * math.sqrt(p.accel_bias_correlation_time_s / 2))
    gyro_env = math.hypot(p.gyro_turn_on_bias_sigma, p.gyro_bias_random_walk * math.sqrt(p.gyro_bias_correlation_time_s / 2))
    accel_mean = accel.mean(axis=0)
    assert np.all(np.abs(accel_mean - (0.0, 0.0, -GRAVITY_M_S2)) < 4.5 * accel_env), (accel_mean, accel_env)
    assert np.all(np.abs(gyro.mean(axis=0)) < 4.5 * gyro_env), (gyro.mean(axis=0), gyro_env)
    # the bias is not constant: the Gauss-Markov part moves
    assert np.all(np.ptp(accel_bias, axis=0) > 0.0) and np.all(np.ptp(gyro_bias, axis=0) > 0.0)


def test_noisy_magnetometer_and_barometer_at_rest():
    n = 25000
    suite = SensorSuite(DEFAULT_HOME, seed=12, noise=True)
    data, _, _, mag_bias, baro_drift = run_hil(suite, n)
    mp, bp = SensorParams().magnetometer, SensorParams().barometer
    mag_white = mp.noise_density / math.sqrt(PERIOD_US * 1e-6)  # 6.3e-3 gauss
    mag_res = data[:, 7:10] - HOME_FIELD - mag_bias
    assert np.all(np.abs(mag_res.mean(axis=0)) < 4 * mag_white / math.sqrt(n)), mag_res.mean(axis=0)
    assert np.all(np.abs(mag_res.std(axis=0) / mag_white - 1) < 0.03), mag_res.std(axis=0)
    mag_env = mp.bias_random_walk * math.sqrt(mp.bias_correlation_time_s / 2)
    mag_mean = data[:, 7:10].mean(axis=0)
    assert np.all(np.abs(mag_mean - HOME_FIELD) < 4.5 * mag_env + 4 * mag_white / math.sqrt(n)), (mag_mean, HOME_FIELD)

    pressure_pa, _, density = isa(DEFAULT_HOME.alt_m)
    error_pa = data[:, 10] * 100.0 - pressure_pa
    white = error_pa - baro_drift
    assert abs(white.mean()) < 4 * bp.white_noise_pa / math.sqrt(n), white.mean()
    assert abs(white.std() / bp.white_noise_pa - 1) < 0.03, white.std()
    assert np.all(np.abs(baro_drift) < 5 * bp.drift_sigma_pa), np.abs(baro_drift).max()
    assert abs(error_pa.mean()) < 4.5 * bp.drift_sigma_pa, error_pa.mean()
    # pressure altitude carries the same error, in metres
    alt_err = data[:, 12] - DEFAULT_HOME.alt_m
    assert np.allclose(alt_err, -error_pa / (density * GRAVITY_M_S2), atol=1e-9), alt_err[:5]
    assert np.all(data[:, 11] == 0.0)


@pytest.mark.parametrize("gp", [
    # the standalone receiver with a short correlation time, so that one run holds many
    # independent Gauss-Markov samples of its wander, and its white velocity noise
    dataclasses.replace(STANDALONE_GPS, position_correlation_time_s=1.0),
    GpsParams(),   # PX4's receiver: Gauss-Markov position (0.46 s) and velocity (0.2 s) errors
], ids=["standalone", "px4"])
def test_gps_noise_statistics_at_home(gp):
    suite = SensorSuite(DEFAULT_HOME, seed=13, noise=True, params=SensorParams(gps=gp))
    n_fix = 20000
    ned, vel = [], []
    for k in range(n_fix):  # one call per 100 ms fix boundary
        fix = suite.sample_gps(k * gp.period_us, REST)
        assert fix is not None and fix.time_usec == k * gp.period_us
        ned.append(geodetic_to_ned(DEFAULT_HOME, fix.lat_deg, fix.lon_deg, fix.alt_m))
        vel.append(fix.vel_ned_m_s)
    ned, vel = np.array(ned)[50:], np.array(vel)[50:]  # skip the first 5 s (0.5 correlation times from zero)
    sigma_pos = np.array([math.hypot(gp.horizontal_drift_sigma_m, gp.horizontal_white_sigma_m)] * 2
                         + [math.hypot(gp.vertical_drift_sigma_m, gp.vertical_white_sigma_m)])
    # effective sample count of a correlated part: T / (2 tau) (1000 for a 1 s correlation time)
    n_pos = min(len(ned), len(ned) * 0.1 / (2 * gp.position_correlation_time_s))
    assert np.all(np.abs(ned.mean(axis=0)) < 4 * sigma_pos / math.sqrt(n_pos)), (ned.mean(axis=0), sigma_pos)
    assert np.all(np.abs(ned.std(axis=0) / sigma_pos - 1) < 0.1), (ned.std(axis=0), sigma_pos)
    sigma_vel = np.array(gp.velocity_sigma_ned_m_s)
    n_vel = min(len(vel), len(vel) * 0.1 / (2 * gp.velocity_correlation_time_s or 0.1))
    assert np.all(np.abs(vel.mean(axis=0)) < 4 * sigma_vel / math.sqrt(n_vel)), vel.mean(axis=0)
    assert np.all(np.abs(vel.std(axis=0) / sigma_vel - 1) < 0.05), (vel.std(axis=0), sigma_vel)
    # the correlation of successive fixes is the model's: exp(-0.1 s / tau), 0 when white
    lag1 = np.mean([np.corrcoef(vel[:-1, k], vel[1:, k])[0, 1] for k in range(3)])
    expected = math.exp(-0.1 / gp.velocity_correlation_time_s) if gp.velocity_correlation_time_s else 0.0
    assert abs(lag1 - expected) < 0.03, (lag1, expected)
    # the reported accuracy is no smaller than the actual 1-sigma error
    assert gp.eph_m >= sigma_pos[0] and gp.epv_m >= sigma_pos[2]


def test_gps_default_noise_stays_near_home():
    suite = SensorSuite(DEFAULT_HOME, seed=14, noise=True)
    gp = suite.params.gps
    worst = np.zeros(3)
    for k in range(6000):  # 10 minutes of fixes
        fix = suite.sample_gps(k * gp.period_us, REST)
        worst = np.maximum(worst, np.abs(geodetic_to_ned(DEFAULT_HOME, fix.lat_deg, fix.lon_deg, fix.alt_m)))
    bound_h = 5 * math.hypot(gp.horizontal_drift_sigma_m, gp.horizontal_white_sigma_m)
    bound_v = 5 * math.hypot(gp.vertical_drift_sigma_m, gp.vertical_white_sigma_m)
    assert worst[0] < bound_h and worst[1] < bound_h and worst[2] < bound_v, (worst, bound_h, bound_v)
    assert worst[0] > 0.0 and worst[2] > 0.0  # noise is on


# ---------------------------------------------------------------- GPS timing, latency, velocity
def test_gps_fixes_on_100ms_boundaries():
    suite = SensorSuite(DEFAULT_HOME, seed=1, noise=False)
    times = [t for t in range(0, 2_000_001, PERIOD_US) if suite.sample_gps(t, REST) is not None]
    assert times == list(range(0, 2_000_001, 100_000)), times[:5]
    # irregular steps: the fix comes at the first step at or after each boundary
    suite = SensorSuite(DEFAULT_HOME, seed=1, noise=False)
    times = [t for t in range(1500, 1_000_000, 3000) if suite.sample_gps(t, REST) is not None]
    expected = [next(t for t in range(1500, 1_000_000, 3000) if t >= b) for b in range(100_000, 1_000_000, 100_000)]
    assert times == expected, (times, expected)


@pytest.mark.parametrize("latency_us", [120_000, 110_000, 0])
def test_gps_lags_moving_truth_by_the_latency(latency_us):
    speed_m_s = 5.0
    params = SensorParams(gps=GpsParams(latency_us=latency_us))
    suite = SensorSuite(DEFAULT_HOME, seed=1, noise=False, params=params)
    fixes = []
    for t in range(0, 3_000_001, PERIOD_US):
        pos = (speed_m_s * t * 1e-6, 0.0, -2.0)
        fix = suite.sample_gps(t, truth(pos=pos, vel=(speed_m_s, 0.0, 0.0)))
        if fix is not None:
            fixes.append(fix)
    assert len(fixes) == 31
    for fix in fixes:
        north = geodetic_to_ned(DEFAULT_HOME, fix.lat_deg, fix.lon_deg, fix.alt_m)[0]
        described_us = max(0, fix.time_usec - latency_us)
        assert fix.measurement_time_usec == described_us, fix
        assert abs(north - speed_m_s * described_us * 1e-6) < 1e-6, (fix.time_usec, north)
        assert abs(fix.alt_m - (DEFAULT_HOME.alt_m + 2.0)) < 1e-9, fix.alt_m
    late = fixes[-1]
    lag_m = speed_m_s * late.time_usec * 1e-6 - geodetic_to_ned(DEFAULT_HOME, late.lat_deg, late.lon_deg, late.alt_m)[0]
    assert abs(lag_m - speed_m_s * latency_us * 1e-6) < 1e-6, lag_m


@pytest.mark.parametrize("vel, cog_deg", [((0.0, 5.0, 0.0), 90.0), ((-3.0, 0.0, 1.0), 180.0),
                                          ((0.0, -4.0, 0.0), 270.0), ((3.0, 3.0, 0.0), 45.0)])
def test_gps_velocity_course_and_ground_speed(vel, cog_deg):
    suite = SensorSuite(DEFAULT_HOME, seed=1, noise=False)
    fix = suite.sample_gps(0, truth(vel=vel))
    assert np.array_equal(fix.vel_ned_m_s, vel), fix.vel_ned_m_s
    assert fix.ground_speed_m_s == pytest.approx(math.hypot(vel[0], vel[1])), fix
    assert math.degrees(fix.cog_rad) == pytest.approx(cog_deg, abs=1e-9), fix.cog_rad
    assert 0.0 <= fix.cog_rad < 2 * math.pi


# ---------------------------------------------------------------- determinism and independence
def moving(k):
    t = k * PERIOD_US * 1e-6
    return truth(pos=(t, 0.5 * t, -t), vel=(1.0, 0.5, -1.0), q=yaw_quaternion(0.3 * t), omega=(0.0, 0.0, 0.3))


def record(suite, n=600, with_gps=True):
    hil, gps = [], []
    for k in range(n):
        state = moving(k)
        hil.append(suite.sample_hil_sensor(k * PERIOD_US, state))
        if with_gps:
            fix = suite.sample_gps(k * PERIOD_US, state)
            if fix is not None:
                gps.append((fix.time_usec, fix.lat_deg, fix.lon_deg, fix.alt_m, *fix.vel_ned_m_s))
    return hil, gps


def test_same_seed_same_samples_different_seed_different():
    hil_a, gps_a = record(SensorSuite(DEFAULT_HOME, seed=5))
    hil_b, gps_b = record(SensorSuite(DEFAULT_HOME, seed=5))
    hil_c, gps_c = record(SensorSuite(DEFAULT_HOME, seed=6))
    assert hil_a == hil_b and gps_a == gps_b
    assert len(gps_a) == 24
    diff = np.abs(np.array(hil_a, float) - np.array(hil_c, float))
    assert np.all(diff[:, 1:11].max(axis=0) > 0), diff.max(axis=0)  # every noisy channel differs
    assert gps_a != gps_c


def test_sensor_streams_are_independent():
    hil_ref, _ = record(SensorSuite(DEFAULT_HOME, seed=5), with_gps=True)
    hil_no_gps, _ = record(SensorSuite(DEFAULT_HOME, seed=5), with_gps=False)
    assert hil_ref == hil_no_gps  # sampling the GPS does not move the other sensors' noise
    # changing one sensor's parameters leaves the others bit-identical
    other = SensorParams(barometer=BarometerParams(drift_sigma_pa=50.0))
    hil_other, _ = record(SensorSuite(DEFAULT_HOME, seed=5, params=other))
    a, b = np.array(hil_ref, float), np.array(hil_other, float)
    assert np.array_equal(a[:, :10], b[:, :10]) and not np.array_equal(a[:, 10], b[:, 10])


# ---------------------------------------------------------------- flags and reset
def test_fields_updated_and_reset_bit():
    assert HIL_SENSOR_FIELDS_UPDATED == 7167
    assert HIL_SENSOR_FIELDS_UPDATED & HIL_SENSOR_UPDATED_DIFF_PRESSURE == 0
    assert HIL_SENSOR_FIELDS_UPDATED & (HIL_SENSOR_UPDATED_XACC | HIL_SENSOR_UPDATED_ABS_PRESSURE | HIL_SENSOR_UPDATED_TEMPERATURE)
    suite = SensorSuite(DEFAULT_HOME, seed=1)
    flags = [suite.sample_hil_sensor(k * PERIOD_US, REST).fields_updated for k in range(3)]
    assert flags == [7167] * 3, flags
    suite.reset()
    # sim time restarts after a reset
    flags = [suite.sample_hil_sensor(k * PERIOD_US, REST).fields_updated for k in range(3)]
    assert flags == [7167 | HIL_SENSOR_UPDATED_RESET, 7167, 7167], flags
    assert flags[0] == 7167 + 2**31
    assert suite.sample_gps(0, REST) is not None  # the GPS schedule restarted too


# ---------------------------------------------------------------- bad input
def test_bad_time_stamps_raise_and_leave_state_intact():
    suite = SensorSuite(DEFAULT_HOME, seed=1)
    suite.sample_hil_sensor(4000, REST)
    for bad in (4000, 3000, 4000.5, "8000", None, True):
        with pytest.raises(ValueError, match="t_us|increase"):
            suite.sample_hil_sensor(bad, REST)
    assert suite.sample_hil_sensor(np.int64(8000), REST).time_usec == 8000
    suite.sample_gps(0, REST)
    with pytest.raises(ValueError, match="increase"):
        suite.sample_gps(0, REST)


def test_bad_truth_raises_and_leaves_state_intact():
    a, b = SensorSuite(DEFAULT_HOME, seed=3), SensorSuite(DEFAULT_HOME, seed=3)
    a.sample_hil_sensor(0, REST)
    b.sample_hil_sensor(0, REST)
    with pytest.raises(ValueError, match="non-finite"):
        a.sample_hil_sensor(4000, truth(omega=(0.0, float("nan"), 0.0)))
    with pytest.raises(ValueError, match="non-finite"):
        a.sample_hil_sensor(4000, truth(pos=(0.0, 0.0, float("inf"))))
    with pytest.raises(ValueError, match="q_ned_frd"):
        a.sample_hil_sensor(4000, truth(q=(0.0, 0.0, 0.0, 0.0)))
    with pytest.raises(ValueError, match="3 values"):
        a.sample_hil_sensor(4000, truth(force=(0.0, -9.8)))
    with pytest.raises(ValueError, match="non-finite"):
        a.sample_gps(4000, truth(vel=(float("nan"), 0.0, 0.0)))
    assert a.sample_hil_sensor(4000, REST) == b.sample_hil_sensor(4000, REST)  # no corrupted state


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(home=(47.0, 8.0, 400.0)), "GeoPoint"),
    (dict(seed=-1), "seed"),
    (dict(seed=1.5), "seed"),
    (dict(noise="yes"), "noise"),
    (dict(params={"gps": None}), "SensorParams"),
])
def test_bad_construction_arguments(kwargs, fragment):
    args = dict(home=DEFAULT_HOME, seed=0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=fragment):
        SensorSuite(**args)


@pytest.mark.parametrize("make", [
    lambda: GpsParams(period_us=0),
    lambda: GpsParams(latency_us=-1),
    lambda: GpsParams(latency_us=0.1),
    lambda: GpsParams(velocity_sigma_ned_m_s=(0.1, 0.1)),
    lambda: GpsParams(velocity_correlation_time_s=-0.1),
    lambda: GpsParams(horizontal_white_sigma_m=float("nan")),
    lambda: BarometerParams(drift_correlation_time_s=0.0),
    lambda: BarometerParams(white_noise_pa=-1.0),
    lambda: SensorParams(nominal_sensor_period_us=0),
    lambda: SensorParams(imu=None),
])
def test_bad_parameters_raise_value_error(make):
    with pytest.raises(ValueError):
        make()


def test_malformed_truth_arrays_raise_value_error():
    suite = SensorSuite(DEFAULT_HOME, seed=3)
    with pytest.raises(ValueError, match="non-numeric"):
        suite.sample_hil_sensor(0, truth(omega=np.zeros((3, 1))))
    with pytest.raises(ValueError, match="pos_ned_m must have 3"):
        suite.sample_hil_sensor(0, truth(pos=(0.0, 0.0)))
    with pytest.raises(ValueError, match="vel_ned_m_s must have 3"):
        suite.sample_gps(0, truth(vel=(0.0,)))
    assert suite.sample_hil_sensor(0, REST).fields_updated == HIL_SENSOR_FIELDS_UPDATED


def test_sensors_on_a_vehicle_resting_on_the_ground():
    vehicle = Vehicle(load_airframe("quad_x"))
    stopped = np.zeros(len(vehicle.truth().rotor_w_rad_s))
    suite = SensorSuite(DEFAULT_HOME, seed=0, noise=False)
    for k in range(250):  # 1 s at 250 Hz, 4 physics steps of 1 ms each
        vehicle.step_n(4, 0.001, stopped)
        s = suite.sample_hil_sensor(k * PERIOD_US, vehicle.truth())
    state = vehicle.truth()
    assert np.allclose(s.accel_frd_m_s2, (0.0, 0.0, -GRAVITY_M_S2), atol=1e-3), s
    assert np.allclose(s.gyro_frd_rad_s, 0.0, atol=1e-6), s
    assert np.allclose(s.mag_frd_gauss, HOME_FIELD, atol=1e-6), (s, HOME_FIELD)
    assert s.pressure_alt == pytest.approx(DEFAULT_HOME.alt_m - state.pos_ned_m[2], abs=1e-9), (s, state)
    fix = suite.sample_gps(250 * PERIOD_US, state)
    assert abs(fix.lat_deg - DEFAULT_HOME.lat_deg) < 1e-9 and abs(fix.lon_deg - DEFAULT_HOME.lon_deg) < 1e-9, fix
