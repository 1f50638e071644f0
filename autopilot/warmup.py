"""The kernel warm-up before the HIL link opens: numba compiles or loads every flight-core kernel
on a scratch FlightCore, so the first lockstep steps do not stall on the compiler (the simulator
would pause)."""
from __future__ import annotations

import time
from typing import Callable

import numpy as np

from autopilot.flight_core import FlightCore
from autopilot.kernel_cache import PACKAGE_DIR
from autopilot.setpoint import Setpoint
from contract.hil_timing import SENSOR_PERIOD_US
from contract.kernel_cache import compile_lock
from contract.physical_constants import STANDARD_GRAVITY_M_S2

WARM_UP_STEPS = 3500              # scratch iterations before the link opens: 14 s of sim time, past
                                  # EKF2_REQ_GPS_H (10 s) so the GPS fusion kernels run too


class StartupCancelled(Exception):
    """A stop was requested (SIGINT / SIGTERM) while the app was still starting."""


def warm_up_flight_core(airframe, params: dict, should_stop: Callable[[], bool] = lambda: False) -> float:
    """Run a scratch FlightCore through its paths at rest (IMU, mag, baro, GPS fusion, control
    idle / hold / disarmed) so numba compiles or loads every kernel before the HIL link opens:
    otherwise the first lockstep steps stall on the compiler and the simulator pauses.
    Returns the wall seconds it took; StartupCancelled once should_stop() is true (checked
    between iterations, so a stop during a cold compile waits for that kernel only). Runs under
    the package's compile lock: autopilots starting together compile once."""
    start = time.perf_counter()
    with compile_lock(PACKAGE_DIR, should_stop):
        _run_scratch_core(airframe, params, should_stop, start)
    return time.perf_counter() - start


def _run_scratch_core(airframe, params: dict, should_stop: Callable[[], bool], start: float) -> None:
    core = FlightCore(airframe, params)
    accel = np.array([0.0, 0.0, -STANDARD_GRAVITY_M_S2])  # at rest, level (FRD, m/s^2)
    gyro = np.zeros(3)
    mag = np.array([0.21, 0.0, 0.42])            # a mid-latitude field, FRD gauss
    out = np.zeros(16)
    hold = Setpoint.hold((0.0, 0.0, -1.0), 0.0)
    idle = Setpoint.on_ground_idle()
    for k in range(1, WARM_UP_STEPS + 1):
        if should_stop():
            raise StartupCancelled(f"stop requested during the warm-up ({time.perf_counter() - start:.1f} s in)")
        t_us = k * SENSOR_PERIOD_US
        core.on_sensor(t_us, accel, gyro, mag, 955.0, 20.0, 0x1FFF)
        if k % 25 == 0:
            core.on_gps(t_us, 47.397742, 8.545594, 488.0, (0.0, 0.0, 0.0), 0.5, 0.8, 3, 12)
        core.control(t_us, hold if k % 3 == 0 else idle, k % 2 == 0, out)
        if k % 50 == 0:
            core.estimate, core.outputs   # noqa: B018  (snapshot kernels)
