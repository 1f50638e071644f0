"""sitl.sensors.noise: seeded streams, block draws, Gauss-Markov discretisation."""

import math

import numpy as np
import pytest

from sitl.sensors.noise import (
    NormalStream,
    Vector3Noise,
    gauss_markov_coefficients,
    sensor_generator,
    stationary_sigma_from_random_walk,
    validate_seed,
)


def test_stream_is_deterministic_across_block_boundaries():
    a = NormalStream(sensor_generator(42, 1))
    b = NormalStream(sensor_generator(42, 1))
    # draw in different chunk sizes: the sequence must not depend on how it is consumed
    seq_a = [x for _ in range(3000) for x in a.take(7)]  # 21000 draws, crosses 5 blocks
    seq_b = [x for _ in range(7000) for x in b.take(3)]
    assert seq_a == seq_b
    reference = np.random.Generator(np.random.PCG64(np.random.SeedSequence(42, spawn_key=(1,)))).standard_normal(21000)
    assert np.array_equal(np.array(seq_a), reference)


def test_streams_differ_by_seed_and_stream_number():
    draws = {(seed, stream): NormalStream(sensor_generator(seed, stream)).take(8)
             for seed in (0, 1) for stream in (1, 2, 3, 4)}
    values = list(draws.values())
    for i in range(len(values)):
        for j in range(i + 1, len(values)):
            assert values[i] != values[j], (list(draws)[i], list(draws)[j])


@pytest.mark.parametrize("bad", [-1, 1.5, "3", None, True])
def test_bad_seed_is_rejected(bad):
    with pytest.raises(ValueError, match="seed"):
        validate_seed(bad)


def test_gauss_markov_matches_gazebo_discretisation():
    # Gazebo IMU plugin: sigma_b_d = sqrt(-sigma_b^2 tau / 2 (exp(-2 dt / tau) - 1)), phi = exp(-dt/tau)
    rw, tau, dt = 3.8785e-5, 1000.0, 0.004
    phi, step = gauss_markov_coefficients(dt, tau, stationary_sigma_from_random_walk(rw, tau))
    gazebo_step = math.sqrt(-rw * rw * tau / 2.0 * (math.exp(-2.0 * dt / tau) - 1.0))
    assert phi == pytest.approx(math.exp(-dt / tau), rel=1e-15)
    assert step == pytest.approx(gazebo_step, rel=1e-9), (step, gazebo_step)


def test_gauss_markov_reaches_its_stationary_sigma():
    rng = np.random.default_rng(3)
    sigma, tau, dt = 2.0, 0.5, 0.01
    phi, step = gauss_markov_coefficients(dt, tau, sigma)
    chains = np.zeros(20000)
    for _ in range(500):  # 10 correlation times
        chains = phi * chains + step * rng.standard_normal(chains.size)
    measured = chains.std()
    # 20000 independent chains: the standard error of a std estimate is sigma / sqrt(2 N) = 0.5 %
    assert abs(measured / sigma - 1) < 0.025, f"stationary sigma {measured:.4f}, expected {sigma}"
    # one-step autocorrelation equals phi
    nxt = phi * chains + step * rng.standard_normal(chains.size)
    corr = np.corrcoef(chains, nxt)[0, 1]
    assert abs(corr - phi) < 0.01, (corr, phi)


def test_gauss_markov_with_no_correlation_time_is_its_white_limit():
    sigma, dt = 0.158, 0.1
    assert gauss_markov_coefficients(dt, 0.0, sigma) == (0.0, sigma)
    phi, step = gauss_markov_coefficients(dt, 1e-6, sigma)       # tau -> 0+: the same numbers
    assert phi < 1e-300 and abs(step - sigma) < 1e-15 * sigma, (phi, step)


@pytest.mark.parametrize("tau_s", [-0.1, math.nan, math.inf])
def test_gauss_markov_refuses_a_bad_correlation_time(tau_s):
    with pytest.raises(ValueError, match="correlation time must be a finite number >= 0 s"):
        gauss_markov_coefficients(0.1, tau_s, 1.0)


def test_vector_noise_white_part_scales_with_one_over_sqrt_dt():
    density = 0.004
    for dt_us in (1000, 4000, 20000):
        noise = Vector3Noise(density, 0.0, 300.0, 0.0, NormalStream(sensor_generator(5, 1)))
        samples = np.array([noise.corrupt(dt_us, 0.0, 0.0, 0.0) for _ in range(20000)])
        expected = density / math.sqrt(dt_us * 1e-6)
        measured = samples.std(axis=0)
        assert np.all(np.abs(measured / expected - 1) < 0.03), (dt_us, measured, expected)
        assert noise.white_sigma == pytest.approx(expected)


def test_vector_noise_without_stream_is_exact():
    noise = Vector3Noise(0.004, 0.006, 300.0, 0.196, None)
    assert noise.corrupt(4000, 1.0, -2.0, 3.5) == (1.0, -2.0, 3.5)
    assert np.all(noise.bias == 0.0)
