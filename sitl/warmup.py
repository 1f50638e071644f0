"""The simulator's kernel warm-up: numba compiles (or loads from its cache) every physics kernel
on scratch objects before the HIL link opens, so the first lockstep steps do not stall on the
compiler. Under the dynamics package's compile lock (contract/kernel_cache.py): simulators
starting together on a cold cache compile once."""
from __future__ import annotations

import numpy as np

from contract.kernel_cache import compile_lock
from sitl.actuators import ActuatorMap
from sitl.dynamics.cache_guard import PACKAGE_DIR
from sitl.dynamics.vehicle import Vehicle
from sitl.environment import Wind
from sitl.physics_rate import DEFAULT_PHYSICS_HZ


def warm_up_dynamics(airframe, physics_hz: int = DEFAULT_PHYSICS_HZ) -> None:
    """Step a scratch vehicle, actuator map and turbulent wind once at physics_hz (Hz)."""
    with compile_lock(PACKAGE_DIR):
        scratch = Vehicle(airframe)
        w_cmd_rad_s, servo_cmd_rad = np.zeros(scratch.n_rotors), np.zeros(scratch.n_servos)
        ActuatorMap(airframe).apply(np.zeros(16), False, w_cmd_rad_s, servo_cmd_rad)
        scratch.step_n(1, 1.0 / physics_hz, w_cmd_rad_s, servo_cmd_rad, np.zeros(3))
        scratch.truth_view()
        Wind((0.0, 0.0, 0.0), 1.0).advance(1.0 / physics_hz)   # turbulent: its kernel runs
