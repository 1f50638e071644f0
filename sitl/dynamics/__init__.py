"""Multirotor rigid-body dynamics: numba kernels behind the `Vehicle` wrapper."""

from .cache_guard import guard_kernels

guard_kernels()

from .integrator import MAX_DT_S  # noqa: E402  (after the cache check, on purpose)
from .vehicle import PHYSICS_DT_S, PhysicsParams, Truth, Vehicle, VehicleError  # noqa: E402

__all__ = ["MAX_DT_S", "PHYSICS_DT_S", "PhysicsParams", "Truth", "Vehicle", "VehicleError"]
