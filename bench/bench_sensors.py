"""Cost per call of the sensor suite's hot path (not a test): python bench/bench_sensors.py"""

from __future__ import annotations

import math
import time

import numpy as np

from sitl.dynamics import Truth
from sitl.geo import DEFAULT_HOME
from sitl.sensors import SensorSuite

PERIOD_US = 4000  # 250 Hz


def moving_truths(n: int):
    """n distinct Truth-like states (cycled), so that nothing is cached by accident."""
    out = []
    for k in range(n):
        yaw = 0.01 * k
        out.append(Truth(
            pos_ned_m=np.array([0.1 * k, 0.0, -1.0 - 0.01 * k]),
            vel_ned_m_s=np.array([1.0, 0.2, -0.1]),
            q_ned_frd=np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]),
            omega_frd_rad_s=np.array([0.01, -0.02, 0.3]),
            specific_force_frd_m_s2=np.array([0.1, -0.1, -9.8]),
            rotor_w_rad_s=np.zeros(4),
            servo_angle_rad=np.zeros(0),
            on_ground=False,
            mean_specific_force_frd_m_s2=np.array([0.1, -0.1, -9.8]),
            mean_omega_frd_rad_s=np.array([0.01, -0.02, 0.3]),
        ))
    return out


def cost_us(call, truths, calls: int) -> float:
    t0 = time.perf_counter()
    for k in range(calls):
        call(k * PERIOD_US, truths[k % len(truths)])
    return (time.perf_counter() - t0) / calls * 1e6


def main() -> None:
    truths = moving_truths(256)
    calls = 250 * 200  # 200 s of sim time
    for noise in (True, False):
        suite = SensorSuite(DEFAULT_HOME, seed=1, noise=noise)
        cost_us(suite.sample_hil_sensor, truths, 2000)  # warm up
        suite = SensorSuite(DEFAULT_HOME, seed=1, noise=noise)
        hil = cost_us(suite.sample_hil_sensor, truths, calls)
        gps = cost_us(suite.sample_gps, truths, calls)
        print(f"noise={noise!s:5}  sample_hil_sensor {hil:6.2f} us/call   sample_gps {gps:6.2f} us/call "
              f"(10 Hz fixes included)   per sim second {250 * (hil + gps) / 1000:.2f} ms")


if __name__ == "__main__":
    main()
