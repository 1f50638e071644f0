"""The kernel warm-up before the HIL link opens: numba compiles or loads every flight-core kernel
on a scratch estimator and a scratch FlightCore, so the first lockstep steps do not stall on the
compiler (the simulator would pause)."""
from __future__ import annotations

import time
from typing import Callable

import numpy as np

from autopilot.estimator.estimator import Estimator
from autopilot.flight_core import FlightCore, resolve_params
from autopilot.kernel_cache import PACKAGE_DIR
from autopilot.setpoint import Setpoint
from contract.hil_timing import SENSOR_PERIOD_US
from contract.kernel_cache import compile_lock
from contract.physical_constants import STANDARD_GRAVITY_M_S2

WARM_UP_STEPS = 3500              # scratch estimator samples before the link opens: 14 s of sim time,
                                  # past EKF2_REQ_GPS_H (10 s) so the GPS fusion kernels run too
CONTROL_WARM_UP_STEPS = 300       # scratch control iterations: every setpoint kind, armed and not


class StartupCancelled(Exception):
    """A stop was requested (SIGINT / SIGTERM) while the app was still starting."""


def warm_up_flight_core(airframe, params: dict, should_stop: Callable[[], bool] = lambda: False,
                        estimator_first: bool = True) -> float:
    """Run scratch copies of the estimator and of the control cascade through their paths at rest
    (IMU, mag, baro, GPS fusion, snapshots; control idle / hold / disarmed) so numba compiles or
    loads every kernel before the HIL link opens: otherwise the first lockstep steps stall on the
    compiler and the simulator pauses. Returns the wall seconds it took; StartupCancelled once
    should_stop() is true (checked between iterations, so a stop during a cold compile waits for
    that kernel only). Each half runs under its own compile lock (autopilot/estimator,
    autopilot/control): autopilots starting together compile each kernel once, and two processes
    warming in opposite orders (estimator_first) compile the two halves side by side."""
    start = time.perf_counter()
    halves = [(PACKAGE_DIR / "estimator", _warm_estimator), (PACKAGE_DIR / "control", _warm_control)]
    for lock_dir, warm in (halves if estimator_first else halves[::-1]):
        with compile_lock(lock_dir, should_stop):
            warm(airframe, params, should_stop, start)
    return time.perf_counter() - start


def _check_stop(should_stop: Callable[[], bool], start: float) -> None:
    if should_stop():
        raise StartupCancelled(f"stop requested during the warm-up ({time.perf_counter() - start:.1f} s in)")


def _warm_estimator(airframe, params: dict, should_stop: Callable[[], bool], start: float) -> None:
    """The estimator's kernels: WARM_UP_STEPS samples at rest, a GPS fix every 100 ms, snapshots."""
    estimator = Estimator(resolve_params(airframe, params))
    accel = np.array([0.0, 0.0, -STANDARD_GRAVITY_M_S2])  # at rest, level (FRD, m/s^2)
    gyro = np.zeros(3)
    mag = np.array([0.21, 0.0, 0.42])            # a mid-latitude field, FRD gauss
    for k in range(1, WARM_UP_STEPS + 1):
        _check_stop(should_stop, start)
        t_us = k * SENSOR_PERIOD_US
        estimator.on_sensor(t_us, accel, gyro, mag, 955.0, 20.0)    # mag and baro present
        if k % 25 == 0:
            estimator.on_gps(t_us, 47.397742, 8.545594, 488.0, (0.0, 0.0, 0.0), 0.5, 0.8, 3, 12)
        if k % 50 == 0:
            estimator.snapshot()


def _warm_control(airframe, params: dict, should_stop: Callable[[], bool], start: float) -> None:
    """The allocation's and the cascade's kernels: a scratch FlightCore (its allocator) commanded
    idle, and, armed and disarmed, every path of the cascade: hold (position), acceleration
    control with a yaw rate, an attitude and body rates with collective thrust (offboard); its
    outputs read."""
    core = FlightCore(airframe, params)
    out = np.zeros(16)
    idle = Setpoint.on_ground_idle()
    flown = (Setpoint.hold((0.0, 0.0, -1.0), 0.0),
             Setpoint(acc_ned_m_s2=np.array([0.5, 0.0, -0.2]), yawspeed_rad_s=0.1),
             Setpoint(q_ned_frd=np.array([1.0, 0.0, 0.0, 0.0]), thrust=0.5, yawspeed_rad_s=0.1),
             Setpoint(rate_frd_rad_s=np.array([0.0, 0.1, 0.0]), thrust=0.5))
    for k in range(1, CONTROL_WARM_UP_STEPS + 1):
        _check_stop(should_stop, start)
        setpoint = idle if k % 5 == 0 else flown[(k // 2) % len(flown)]   # each flown armed (k even) and not
        core.control(k * SENSOR_PERIOD_US, setpoint, k % 2 == 0, out)
        if k % 50 == 0:
            core.outputs   # noqa: B018  (snapshot kernels)
