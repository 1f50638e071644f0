"""The flight stack: HIL link, estimator, control, allocation, commander, MAVLink interface."""
from autopilot.kernel_cache import ensure_fresh_cache as _ensure_fresh_cache

_ensure_fresh_cache()
