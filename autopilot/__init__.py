"""The flight stack: HIL link, estimator, control, allocation, commander, MAVLink interface."""
from autopilot.kernel_cache import guard_kernels as _guard_kernels

_guard_kernels()
