"""What a starting stack says while numba compiles the kernels (the first start after an
install or after a kernel source changed: about a minute on two cores; later starts load them from
the cache in about a second).

Found without importing the packages (the fleet's command line stays free of numba): the kernel
packages' directories are the ones the stack's children import (`python -m sitl` in this working
directory: the working directory first, then PYTHONPATH, then this process's own import path, so
a clone that was `pip install .`-ed and is launched from is the clone), a compile in progress from their compile locks
(contract/kernel_cache.py), the progress from the count of numba cache index files (one .nbi per
compiled kernel) written so far.
"""
from __future__ import annotations

import importlib.util
import os
from pathlib import Path

from contract.kernel_cache import lock_held

# (package, subpackage holding a compile lock, what it is called in the progress line)
KERNEL_HALVES = (("sitl", "dynamics", "physics"), ("autopilot", "estimator", "estimator"),
                 ("autopilot", "control", "flight control"))


def package_dir(name: str) -> Path | None:
    """The directory of the top-level package `name` as a child started with `python -m` in this
    working directory finds it, its __init__ not run; None if not found."""
    bases = [Path.cwd(), *(Path(p) for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p)]
    for base in bases:
        if (base / name / "__init__.py").is_file():
            return base / name
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(list(spec.submodule_search_locations)[0])


def cached_kernel_count(roots) -> int:
    """numba cache index files (one per compiled kernel) under the package directories `roots`."""
    return sum(1 for root in roots for _ in root.rglob("__pycache__/*.nbi"))


def compile_note(halves=KERNEL_HALVES) -> str:
    """'' when no kernel compile lock is held; else a line naming the halves being compiled."""
    roots = {name: package_dir(name) for name in {h[0] for h in halves}}
    busy = [label for name, sub, label in halves if roots[name] is not None and lock_held(roots[name] / sub)]
    if not busy:
        return ""
    count = cached_kernel_count(root for root in roots.values() if root is not None)
    names = " and ".join(busy) if len(busy) <= 2 else ", ".join(busy[:-1]) + " and " + busy[-1]
    return f"compiling the {names} kernels ({count} cached so far; once after an install or a change)"
