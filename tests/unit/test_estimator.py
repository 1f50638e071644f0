"""Estimator on synthetic sensor data: convergence, GPS latency, baro/GPS offset, health flags,
and the local-frame and baro-altitude helpers."""
from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.estimator.attitude_filter import euler_to_quat, quat_to_dcm
from autopilot.estimator.baro import pressure_altitude_m
from autopilot.estimator.estimator import Estimator
from autopilot.estimator.layout import ACCEL_BIAS_FRD_M_S2
from autopilot.estimator.local_frame import LocalOrigin
from contract.physical_constants import EARTH_RADIUS_M
from autopilot.estimator.params import ESTIMATOR_PARAMS

G = 9.80665
ORIGIN = LocalOrigin(47.397742, 8.545594, 488.0)
DECL_RAD = math.radians(3.547)  # EKF2_MAG_DECL default
FIELD_NED_GAUSS = 0.484 * np.array([math.cos(math.radians(63.5)) * math.cos(DECL_RAD),
                                    math.cos(math.radians(63.5)) * math.sin(DECL_RAD),
                                    math.sin(math.radians(63.5))])
P_SEA_HPA = 1013.25
DT_US = 4000


def defaults(**overrides) -> dict:
    params = {d.name: d.default for d in ESTIMATOR_PARAMS}
    params.update(overrides)
    return params


def hpa_at(alt_m: float) -> float:
    """ISA troposphere pressure (hPa) at an altitude (m) (inverse of pressure_altitude_m)."""
    return P_SEA_HPA * (1.0 - 0.0065 * alt_m / 288.15) ** (1.0 / 0.190263)


class Synthetic:
    """Exact (optionally noisy) sensors of a vehicle whose motion the test prescribes."""

    def __init__(self, est: Estimator, seed: int = 0, noise: bool = True, gyro_bias=(0.0, 0.0, 0.0),
                 gps_delay_us: int = 110_000, accel_bias=(0.0, 0.0, 0.0)) -> None:
        self.est = est
        self.rng = np.random.default_rng(seed)
        self.noise = noise
        self.gyro_bias = np.array(gyro_bias)
        self.accel_bias = np.array(accel_bias)      # FRD, m/s^2, fixed in the body
        self.gps_delay_us = gps_delay_us
        self.history = []           # (t_us, pos, vel) for the delayed GPS
        self.t_us = 0
        self.baro_offset_m = 0.0

    def n(self, sigma, size=3):
        return self.rng.normal(0.0, sigma, size) if self.noise else np.zeros(size)

    def step(self, q, omega_frd, acc_ned, pos_ned, vel_ned):
        self.t_us += DT_US
        R = np.empty((3, 3))
        quat_to_dcm(q, R)
        accel = R.T @ (np.asarray(acc_ned) - np.array([0.0, 0.0, G])) + self.accel_bias + self.n(0.06)
        gyro = np.asarray(omega_frd) + self.gyro_bias + self.n(0.005)
        mag = R.T @ FIELD_NED_GAUSS + self.n(0.006)
        baro = hpa_at(ORIGIN.alt_m - pos_ned[2] + self.baro_offset_m + float(self.n(0.08, 1)[0]))
        self.est.on_sensor(self.t_us, accel, gyro, mag, baro, 15.0)
        self.history.append((self.t_us, np.array(pos_ned, float), np.array(vel_ned, float)))
        if self.t_us % 100_000 == 0:   # 10 Hz fix of the state gps_delay_us ago
            t_meas = self.t_us - self.gps_delay_us
            while len(self.history) > 1 and self.history[1][0] <= t_meas:
                self.history.pop(0)
            _, p, v = self.history[0]
            lat, lon, alt = ORIGIN.to_geodetic(p + self.n(0.1))
            self.est.on_gps(self.t_us, lat, lon, alt, v + self.n(0.05), 0.9, 1.78, 3, 10)


def attitude(roll, pitch, yaw):
    q = np.empty(4)
    euler_to_quat(roll, pitch, yaw, q)
    return q


def run_static(est, syn, seconds, q):
    for _ in range(int(seconds * 250)):
        syn.step(q, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))


def test_static_attitude_and_gyro_bias_converge():
    est = Estimator(defaults())
    bias = np.array([0.01, -0.008, 0.005])
    syn = Synthetic(est, seed=1, gyro_bias=bias)
    true_rpy = (0.1, -0.05, 2.0)
    run_static(est, syn, 40.0, attitude(*true_rpy))
    e = est.snapshot()
    errors = (e.roll_rad - true_rpy[0], e.pitch_rad - true_rpy[1], math.remainder(e.yaw_rad - true_rpy[2], 2 * math.pi))
    assert max(abs(x) for x in errors[:2]) < 0.005 and abs(errors[2]) < 0.02, f"attitude errors {errors} rad"
    assert np.max(np.abs(e.gyro_bias_frd_rad_s - bias)) < 0.002, f"bias {e.gyro_bias_frd_rad_s} vs {bias}"
    assert e.flags.converged and e.flags.attitude_ok and e.flags.gps_ok, f"{e.flags}"
    assert np.max(np.abs(e.pos_ned_m)) < 0.5 and np.max(np.abs(e.vel_ned_m_s)) < 0.1, f"{e.pos_ned_m} {e.vel_ned_m_s}"
    assert e.origin is not None and abs(e.origin.lat_deg - ORIGIN.lat_deg) < 1e-5


def test_attitude_tracks_a_steady_yaw_rotation():
    est = Estimator(defaults())
    syn = Synthetic(est, seed=2, gyro_bias=(0.0, 0.0, 0.004))
    rate = 0.5  # rad/s about body z, level
    for k in range(250 * 30):
        t = (k + 1) * DT_US * 1e-6
        syn.step(attitude(0.0, 0.0, rate * t), np.array([0.0, 0.0, rate]), np.zeros(3), np.zeros(3), np.zeros(3))
    yaw_true = rate * syn.t_us * 1e-6
    err = math.remainder(est.yaw_rad - yaw_true, 2 * math.pi)
    assert abs(err) < 0.03, f"yaw error {err} rad after 30 s of 0.5 rad/s rotation"


def _sinusoid_run(delay_param_ms: float) -> tuple[float, float]:
    """RMS position and velocity error while moving north as 2 sin(t) m, GPS 110 ms late."""
    # Level flight with horizontal acceleration is not a multirotor's motion, so the attitude
    # filter is held as exact as it can be (perfect gyro, weakest gravity observation): this test
    # is about the position filter. The initial tilt uncertainty stays (EKF2_ANGERR_INIT): the
    # alignment averages the first 40 ms of the motion and leaves a 0.26 deg pitch error, which the
    # GPS velocity corrects once it aids (as in PX4, the gravity fusion then stops); a zero
    # variance there would claim the alignment exact and keep the GPS from correcting it.
    est = Estimator(defaults(EKF2_GPS_DELAY=delay_param_ms, EKF2_GRAV_NOISE=10.0,
                             EKF2_GYR_NOISE=0.0001, EKF2_GBIAS_INIT=0.0, EKF2_REQ_GPS_H=0.5))
    syn = Synthetic(est, seed=3, noise=False, gps_delay_us=110_000)
    q = attitude(0.0, 0.0, 0.0)
    errors_p, errors_v = [], []
    amp, w = 2.0, 1.0
    for k in range(250 * 40):
        t = (k + 1) * DT_US * 1e-6
        pos = np.array([amp * math.sin(w * t), 0.0, 0.0])
        vel = np.array([amp * w * math.cos(w * t), 0.0, 0.0])
        acc = np.array([-amp * w * w * math.sin(w * t), 0.0, 0.0])
        syn.step(q, np.zeros(3), acc, pos, vel)
        if t > 20.0:
            e = est.snapshot()
            errors_p.append(e.pos_ned_m[0] - (pos[0] - offset))
            errors_v.append(e.vel_ned_m_s[0] - vel[0])
        elif est.origin is not None and t < 20.0:
            offset = ORIGIN.to_local(est.origin.lat_deg, est.origin.lon_deg, 0.0)[0]
    return float(np.sqrt(np.mean(np.square(errors_p)))), float(np.sqrt(np.mean(np.square(errors_v))))


def test_gps_delay_is_compensated():
    pos_ok, vel_ok = _sinusoid_run(110.0)
    pos_bad, vel_bad = _sinusoid_run(0.0)
    print(f"\nGPS 110 ms late: RMS error with EKF2_GPS_DELAY=110 ms: pos {pos_ok:.4f} m vel {vel_ok:.4f} m/s; "
          f"with 0 ms: pos {pos_bad:.4f} m vel {vel_bad:.4f} m/s")
    assert pos_ok < 0.02 and vel_ok < 0.02, f"delay-compensated errors pos {pos_ok} m vel {vel_ok} m/s"
    assert vel_ok < 0.25 * vel_bad, f"compensation should beat ignoring the delay: {vel_ok} vs {vel_bad} m/s"


@pytest.mark.parametrize("hgt_ref", [0, 1])
def test_baro_drift_goes_to_the_offset_of_the_non_reference_sensor(hgt_ref):
    est = Estimator(defaults(EKF2_HGT_REF=hgt_ref))
    syn = Synthetic(est, seed=4)
    q = attitude(0.0, 0.0, 0.0)
    run_static(est, syn, 15.0, q)
    before = est.snapshot().baro_offset_m
    for k in range(250 * 60):            # baro drifts +1 m over 30 s, then stays
        syn.baro_offset_m = min(1.0, k / (250 * 30.0))
        syn.step(q, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
    e = est.snapshot()
    change = e.baro_offset_m - before
    if hgt_ref == 1:   # GPS reference: the height stays, the baro offset learns +1 m
        assert abs(e.pos_ned_m[2]) < 0.3 and abs(change - 1.0) < 0.3, f"z {e.pos_ned_m[2]} offset change {change}"
    else:              # baro reference: the height follows the baro, the GPS offset learns it
        assert abs(e.pos_ned_m[2] + 1.0) < 0.3 and abs(change - 1.0) < 0.3, f"z {e.pos_ned_m[2]} offset change {change}"
    assert e.flags.position_z_ok and e.flags.baro_ok


def test_bad_imu_samples_and_time_are_rejected_without_corrupting_state():
    est = Estimator(defaults())
    syn = Synthetic(est, seed=5)
    run_static(est, syn, 2.0, attitude(0.0, 0.0, 0.0))
    q_before = est.q_ned_frd.copy()
    est.on_sensor(syn.t_us + DT_US, [math.nan, 0.0, -G], [0.0, 0.0, 0.0], None, None, 15.0)
    est.on_sensor(syn.t_us + 2 * DT_US, [0.0, 0.0, -G], [1e6, 0.0, 0.0], None, None, 15.0)
    assert est.bad_imu_samples == 2 and np.array_equal(est.q_ned_frd, q_before)
    assert not est.snapshot().flags.gyro_ok
    est.on_sensor(syn.t_us, [0.0, 0.0, -G], [0.0, 0.0, 0.0], None, None, 15.0)   # time went back
    assert est.bad_time_samples == 1
    syn.t_us += 3 * DT_US
    run_static(est, syn, 0.1, attitude(0.0, 0.0, 0.0))
    assert est.snapshot().flags.gyro_ok


def test_gps_quality_checks_gate_the_position():
    est = Estimator(defaults())
    syn = Synthetic(est, seed=6)
    q = attitude(0.0, 0.0, 0.0)
    for k in range(250 * 15):
        syn.t_us += DT_US
        accel, gyro = np.array([0.0, 0.0, -G]), np.zeros(3)
        est.on_sensor(syn.t_us, accel, gyro, FIELD_NED_GAUSS, hpa_at(488.0), 15.0)
        if syn.t_us % 100_000 == 0:
            est.on_gps(syn.t_us, ORIGIN.lat_deg, ORIGIN.lon_deg, 488.0, [0, 0, 0], 8.0, 1.78, 3, 10)  # eph 8 m
    e = est.snapshot()
    assert not e.flags.gps_ok and not e.flags.position_xy_ok and e.origin is None, f"{e.flags}"
    assert e.flags.position_z_ok, "the baro alone keeps the height"
    run_static(est, syn, 12.0, q)          # good fixes for longer than EKF2_REQ_GPS_H
    e = est.snapshot()
    assert e.flags.gps_ok and e.flags.position_ok and e.flags.converged, f"{e.flags}"
    for k in range(250 * 6):               # fixes stop: dead reckoning until EKF2_NOAID_TOUT
        syn.t_us += DT_US
        est.on_sensor(syn.t_us, [0.0, 0.0, -G], np.zeros(3), FIELD_NED_GAUSS, hpa_at(488.0), 15.0)
    e = est.snapshot()
    assert not e.flags.gps_ok and not e.flags.position_xy_ok and not e.flags.converged, f"{e.flags}"


def test_missing_magnetometer_leaves_the_attitude_unaligned():
    est = Estimator(defaults())
    t = 0
    for _ in range(250 * 5):
        t += DT_US
        est.on_sensor(t, [0.0, 0.0, -G], [0.0, 0.0, 0.0], None, hpa_at(488.0), 15.0)
    f = est.snapshot().flags
    assert not f.mag_ok and not f.attitude_ok and f.gyro_ok


def test_local_frame_round_trip_and_scale():
    north_1km = ORIGIN.to_geodetic([1000.0, 0.0, 0.0])
    assert north_1km[0] - ORIGIN.lat_deg == pytest.approx(math.degrees(1000.0 / EARTH_RADIUS_M), rel=1e-9)
    for p in ([0.0, 0.0, 0.0], [123.4, -567.8, -30.0], [-2500.0, 4000.0, 5.0]):
        back = ORIGIN.to_local(*ORIGIN.to_geodetic(p))
        np.testing.assert_allclose(back, p, atol=1e-6)
    with pytest.raises(ValueError):
        ORIGIN.to_local(math.nan, 8.5, 400.0)
    with pytest.raises(ValueError):
        LocalOrigin(95.0, 0.0, 0.0)


def test_pressure_altitude_matches_the_isa_table():
    assert pressure_altitude_m(1013.25) == pytest.approx(0.0, abs=1e-6)
    assert pressure_altitude_m(954.61) == pytest.approx(500.0, abs=0.5)    # ICAO ISA table
    assert pressure_altitude_m(898.76) == pytest.approx(1000.0, abs=0.5)
    assert math.isnan(pressure_altitude_m(0.0)) and math.isnan(pressure_altitude_m(-3.0))


def test_body_frame_accel_bias_survives_a_half_turn():
    """A horizontal accelerometer bias is fixed in the body: hovering, it looks like a tilt; after a
    180 deg turn it flips in NED. The filter keeps it in the body frame and the gravity fusion uses
    the corrected accelerometer, so the turn neither leaves a velocity error nor a tilt error."""
    bias = np.array([0.05, 0.25, 0.0])          # ~26 mg on y: within the simulator's 20 mg sigma
    est = Estimator(defaults())
    syn = Synthetic(est, seed=3, accel_bias=bias)
    run_static(est, syn, 40.0, attitude(0.0, 0.0, 0.0))
    rate = math.pi / 2.0                        # rad/s: the half turn takes 2 s
    for k in range(500):
        yaw = rate * (k + 1) * DT_US * 1e-6
        syn.step(attitude(0.0, 0.0, yaw), np.array([0.0, 0.0, rate]), np.zeros(3), np.zeros(3), np.zeros(3))
    worst_vel, worst_tilt = 0.0, 0.0
    for _ in range(250 * 20):
        syn.step(attitude(0.0, 0.0, math.pi), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
        e = est.snapshot()
        worst_vel = max(worst_vel, float(np.hypot(e.vel_ned_m_s[0], e.vel_ned_m_s[1])))
    e = est.snapshot()
    worst_tilt = max(abs(e.roll_rad), abs(e.pitch_rad))
    body_bias = est.x_now[ACCEL_BIAS_FRD_M_S2:ACCEL_BIAS_FRD_M_S2 + 3]
    assert worst_vel < 0.12, f"horizontal velocity error up to {worst_vel:.3f} m/s in the 20 s after the turn"
    assert worst_tilt < math.radians(0.5), f"tilt error {math.degrees(worst_tilt):.2f} deg after the turn"
    assert np.max(np.abs(body_bias[:2] - bias[:2])) < 0.08, f"body bias {body_bias} vs {bias}"


def _sustained_acceleration_run(accel_m_s2: float) -> tuple[float, float, float]:
    """Perfect sensors, GPS aiding, then a multirotor's sustained horizontal manoeuvre: the body tilts
    so that the specific force stays along its thrust axis while the vehicle accelerates north at
    accel_m_s2 for 3 s (1 s ramps in and out), coasts, and brakes back to rest the same way.
    Returns (RMS, max) of the horizontal velocity error (m/s) and the max tilt error (rad) from the
    start of the manoeuvre until 5 s after it."""
    est = Estimator(defaults())
    syn = Synthetic(est, seed=4, noise=False)
    run_static(est, syn, 20.0, attitude(0.0, 0.0, 0.0))
    ramp_s, hold_s, coast_s = 1.0, 3.0, 2.0
    phase_s = 2.0 * ramp_s + hold_s

    def accel_north(t):
        """Smooth (cosine-ramped) acceleration profile, m/s^2; t from the manoeuvre's start."""
        def pulse(u):
            if u <= 0.0 or u >= phase_s:
                return 0.0
            if u < ramp_s:
                return 0.5 * (1.0 - math.cos(math.pi * u / ramp_s))
            if u > ramp_s + hold_s:
                return 0.5 * (1.0 - math.cos(math.pi * (phase_s - u) / ramp_s))
            return 1.0
        return accel_m_s2 * (pulse(t) - pulse(t - phase_s - coast_s))

    def pitch(a):   # nose down to accelerate north: body z along -(f_ned) / |f_ned|
        return -math.atan2(a, G)

    dt = DT_US * 1e-6
    pos, vel = np.zeros(3), np.zeros(3)
    errors, worst_tilt = [], 0.0
    pitch_prev = 0.0
    for k in range(int((2.0 * phase_s + coast_s + 5.0) / dt)):
        t = (k + 1) * dt
        a = np.array([accel_north(t), 0.0, 0.0])
        th = pitch(a[0])
        omega = np.array([0.0, (th - pitch_prev) / dt, 0.0])
        pitch_prev = th
        pos = pos + vel * dt + 0.5 * a * dt * dt
        vel = vel + a * dt
        syn.step(attitude(0.0, th, 0.0), omega, a, pos, vel)
        e = est.snapshot()
        errors.append(float(np.hypot(e.vel_ned_m_s[0] - vel[0], e.vel_ned_m_s[1] - vel[1])))
        worst_tilt = max(worst_tilt, abs(e.pitch_rad - th), abs(e.roll_rad))
    return float(np.sqrt(np.mean(np.square(errors)))), max(errors), worst_tilt


def test_velocity_stays_right_through_a_sustained_manoeuvre():
    """The accelerometer's direction is not gravity's while a multirotor accelerates: with GPS velocity
    aiding, the tilt is the GPS velocity's to correct (PX4 EKF2 fuses gravity only without horizontal
    aiding). Fusing gravity as well pulled the tilt toward the thrust axis (0.3 rad away at 3 m/s^2):
    before that was stopped this manoeuvre left 1.46 deg of tilt error and 0.28 m/s of velocity
    error (0.16 m/s RMS) with perfect sensors; now 0.02 deg and 0.015 m/s (0.009 m/s RMS)."""
    rms, worst, tilt = _sustained_acceleration_run(3.0)
    print(f"\nsustained 3 m/s^2, perfect sensors: velocity error RMS {rms:.3f} m/s, max {worst:.3f} m/s; "
          f"tilt error max {math.degrees(tilt):.2f} deg")
    assert rms < 0.03 and worst < 0.06, f"velocity error RMS {rms:.3f} m/s, max {worst:.3f} m/s"
    assert tilt < math.radians(0.3), f"tilt error up to {math.degrees(tilt):.2f} deg"
