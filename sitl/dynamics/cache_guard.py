"""The dynamics kernels, guarded by contract/kernel_cache.py: integrator.py compiles the other
kernel files' code into its own, so a change in any of them must recompile all. Run by the
package before the kernels are imported (sitl/dynamics/__init__.py)."""

from __future__ import annotations

from pathlib import Path

from contract.kernel_cache import ensure_fresh_cache

KERNEL_FILES = ("jit.py", "layout.py", "rigid_body.py", "rotor_drag.py", "rotors.py", "contact.py",
                "integrator.py", "readout.py", "air_density.py",
                # constants the kernels read from other packages
                "../environment/atmosphere.py", "../../contract/physical_constants.py")
PACKAGE_DIR = Path(__file__).resolve().parent


def guard_kernels() -> bool:
    """Drop the dynamics kernels' numba cache if any of their sources changed."""
    return ensure_fresh_cache(PACKAGE_DIR, KERNEL_FILES)
