"""Keep numba's on-disk cache of the autopilot's kernels consistent with their sources.

numba (cache=True) re-validates a cached function against its own file only; a kernel that calls
kernels (or reads constants) in other files keeps their old machine code after those files
change: imu_step.py compiles attitude_filter.py's and position_filter.py's code into its own,
cascade.py the control modules' and attitude_filter.py's. Imported first by the package
(autopilot/__init__.py), this compares a hash of all kernel sources with the one stored in the
package's __pycache__ and, when it differs, deletes the cache entries of every kernel file, so
that numba recompiles them. Best effort: a read-only install is left alone (numba then still
re-validates each file's own source).
"""
from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Sequence

# every module with @njit functions, and the modules whose constants they read
KERNEL_FILES: tuple[str, ...] = (
    "allocation.py", "control/attitude_control.py", "control/cascade.py", "control/position_control.py",
    "control/rate_control.py", "estimator/attitude_filter.py", "estimator/imu_step.py",
    "estimator/position_filter.py", "estimator/snapshot.py", "estimator/local_frame.py",
)
PACKAGE_DIR = Path(__file__).resolve().parent
STAMP_NAME = "kernels.sha256"


def sources_digest(root: Path = PACKAGE_DIR, files: Sequence[str] = KERNEL_FILES) -> str:
    digest = hashlib.sha256()
    for name in files:
        digest.update(name.encode())
        digest.update((root / name).read_bytes())
    return digest.hexdigest()


def ensure_fresh_cache(root: Path = PACKAGE_DIR, files: Sequence[str] = KERNEL_FILES) -> bool:
    """Delete the kernels' cache entries if any kernel source changed since the stamp was
    written; returns True when it deleted (or found nothing to keep)."""
    stamp = root / "__pycache__" / STAMP_NAME
    try:
        digest = sources_digest(root, files)
        if stamp.is_file() and stamp.read_text() == digest:
            return False
        for name in files:
            path = root / name
            cache_dir = path.parent / "__pycache__"
            if cache_dir.is_dir():
                for entry in cache_dir.glob(f"{path.stem}.*.nb[ic]"):
                    entry.unlink()
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        return False
    return True
