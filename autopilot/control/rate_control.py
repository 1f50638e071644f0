"""Body-rate PID -> angular acceleration setpoint -> torque (as PX4 RateControl, in SI units).

    alpha_sp = P e + I_int - D d(omega_f)/dt + FF rate_sp,   e = rate_sp - omega_f
    torque   = J alpha_sp + omega x (J omega)

omega_f is the gyro through a 2nd-order Butterworth low-pass (IMU_GYRO_CUTOFF); the D term
differentiates it and low-passes the result (IMU_DGYRO_CUTOFF, first order), so D acts on the
measurement only. The integrator is clamped to MC_*_INT_LIM, its rate is reduced for large
errors (PX4's i_factor, full at 0 and none at 400 deg/s of error), and it stops on an axis
while the allocation could not produce that axis' torque in the error's direction.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

I_FACTOR_RATE_RAD_S = math.radians(400.0)  # PX4 RateControl: integrator fades out at 400 deg/s error

# gains vector: per axis [P, I, D, FF, INT_LIM] for roll, pitch, yaw
R_P, R_I, R_D, R_FF, R_INT_LIM = 0, 1, 2, 3, 4
R_STRIDE = 5
R_SIZE = 15

# filter state vector: biquad states (2 per axis), last filtered rate, filtered derivative
F_BQ = 0          # 6 entries
F_LAST = 6        # 3
F_DERIV = 9       # 3
F_PRIMED = 12     # 1.0 once the filters have seen a sample
F_SIZE = 13

# filter coefficient vector: biquad b0 b1 b2 a1 a2, derivative low-pass alpha, enabled flags
C_B0, C_B1, C_B2, C_A1, C_A2, C_D_ALPHA, C_LPF_ON = 0, 1, 2, 3, 4, 5, 6
C_SIZE = 7


def butterworth2_coefficients(cutoff_hz: float, sample_hz: float, out: np.ndarray) -> None:
    """2nd-order Butterworth low-pass (bilinear transform, prewarped), into out[C_B0..C_A2];
    cutoff 0 (or above 0.45 x sample rate) disables it."""
    if cutoff_hz <= 0.0 or cutoff_hz >= 0.45 * sample_hz:
        out[C_LPF_ON] = 0.0
        return
    k = math.tan(math.pi * cutoff_hz / sample_hz)
    norm = 1.0 / (1.0 + math.sqrt(2.0) * k + k * k)
    out[C_B0] = k * k * norm
    out[C_B1] = 2.0 * out[C_B0]
    out[C_B2] = out[C_B0]
    out[C_A1] = 2.0 * (k * k - 1.0) * norm
    out[C_A2] = (1.0 - math.sqrt(2.0) * k + k * k) * norm
    out[C_LPF_ON] = 1.0


def first_order_alpha(cutoff_hz: float, sample_hz: float) -> float:
    """Smoothing factor of a first-order low-pass; 1 (no filtering) for cutoff 0."""
    if cutoff_hz <= 0.0:
        return 1.0
    dt = 1.0 / sample_hz
    rc = 1.0 / (2.0 * math.pi * cutoff_hz)
    return dt / (rc + dt)


@njit(cache=True)
def filter_rates(omega, c, f, dt, omega_f, deriv):
    """Low-pass the gyro and differentiate it; updates the filter state f."""
    for i in range(3):
        x = omega[i]
        if c[C_LPF_ON] > 0.5:
            if f[F_PRIMED] < 0.5:  # start at steady state on the first sample
                f[F_BQ + 2 * i] = x * (1.0 - c[C_B0])
                f[F_BQ + 2 * i + 1] = x * (c[C_B2] - c[C_A2])
            y = c[C_B0] * x + f[F_BQ + 2 * i]
            f[F_BQ + 2 * i] = c[C_B1] * x - c[C_A1] * y + f[F_BQ + 2 * i + 1]
            f[F_BQ + 2 * i + 1] = c[C_B2] * x - c[C_A2] * y
        else:
            y = x
        omega_f[i] = y
        if f[F_PRIMED] < 0.5:
            f[F_LAST + i] = y
            f[F_DERIV + i] = 0.0
        raw = (y - f[F_LAST + i]) / dt
        f[F_LAST + i] = y
        f[F_DERIV + i] += c[C_D_ALPHA] * (raw - f[F_DERIV + i])
        deriv[i] = f[F_DERIV + i]
    f[F_PRIMED] = 1.0


@njit(cache=True)
def rate_control(rate_sp, omega_f, deriv, g, rate_int, unallocated, dt, run_integrator, alpha_sp):
    """alpha_sp <- PID; rate_int updated (unless run_integrator is False)."""
    for i in range(3):
        o = R_STRIDE * i
        err = rate_sp[i] - omega_f[i]
        alpha_sp[i] = g[o + R_P] * err + rate_int[i] - g[o + R_D] * deriv[i] + g[o + R_FF] * rate_sp[i]
        if not run_integrator:
            continue
        if unallocated[i] * err > 0.0:  # the allocation is already short in this direction
            continue
        i_factor = err / I_FACTOR_RATE_RAD_S
        i_factor = max(0.0, 1.0 - i_factor * i_factor)
        v = rate_int[i] + i_factor * g[o + R_I] * err * dt
        lim = g[o + R_INT_LIM]
        rate_int[i] = min(lim, max(-lim, v))


@njit(cache=True)
def torque_from_alpha(alpha_sp, omega, J, torque):
    """torque = J alpha + omega x (J omega)  (Euler's equation, body frame)."""
    Jw = J @ omega
    Ja = J @ alpha_sp
    torque[0] = Ja[0] + omega[1] * Jw[2] - omega[2] * Jw[1]
    torque[1] = Ja[1] + omega[2] * Jw[0] - omega[0] * Jw[2]
    torque[2] = Ja[2] + omega[0] * Jw[1] - omega[1] * Jw[0]
