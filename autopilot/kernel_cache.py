"""The autopilot's numba kernels, guarded by contract/kernel_cache.py: imu_step.py compiles
attitude_filter.py's and position_filter.py's code into its own, cascade.py the control modules'
and attitude_filter.py's, and they all compile in estimator/layout.py's constants, so a change in
any of these files must recompile all of them. Run first by the package (autopilot/__init__.py)."""
from __future__ import annotations

from pathlib import Path

from contract import hil_timing, physical_constants
from contract.kernel_cache import ensure_fresh_cache

# every module with @njit functions, and the modules whose constants they read
KERNEL_FILES: tuple[str, ...] = (
    "control/allocation.py", "control/attitude_control.py", "control/cascade.py", "control/position_control.py",
    "control/rate_control.py", "estimator/attitude_filter.py", "estimator/imu_step.py",
    "estimator/position_filter.py", "estimator/snapshot.py", "estimator/local_frame.py", "estimator/layout.py",
    physical_constants.__file__, hil_timing.__file__,   # absolute paths: contract constants the kernels compile in
)
PACKAGE_DIR = Path(__file__).resolve().parent


def guard_kernels() -> bool:
    """Drop the autopilot kernels' numba cache if any of their sources changed."""
    return ensure_fresh_cache(PACKAGE_DIR, KERNEL_FILES)
