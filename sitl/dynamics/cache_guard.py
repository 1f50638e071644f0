"""Keep numba's on-disk cache of the dynamics kernels consistent with their sources.

numba (cache=True) re-validates a cached function against its own file only; a kernel that
calls kernels in other files keeps their old machine code after those files change. Before
the kernels are imported, this compares a hash of all kernel sources with the one stored
beside the cache and, when it differs, deletes this package's cache entries so that numba
recompiles them.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

KERNEL_MODULES = ("jit.py", "layout.py", "rigid_body.py", "rotor_drag.py", "rotors.py", "contact.py",
                  "integrator.py", "readout.py")
_HERE = Path(__file__).resolve().parent
_CACHE_DIR = _HERE / "__pycache__"
_STAMP = _CACHE_DIR / "kernels.sha256"


def _sources_digest() -> str:
    digest = hashlib.sha256()
    for name in KERNEL_MODULES:
        digest.update((_HERE / name).read_bytes())
    return digest.hexdigest()


def ensure_fresh_cache() -> None:
    """Drop stale numba cache files of the kernels (best effort: a read-only install is left
    alone, and numba then still revalidates each file's own source)."""
    try:
        digest = _sources_digest()
        if _STAMP.is_file() and _STAMP.read_text() == digest:
            return
        if _CACHE_DIR.is_dir():
            for stem in (name[:-3] for name in KERNEL_MODULES):
                for path in _CACHE_DIR.glob(f"{stem}.*.nb[ic]"):
                    path.unlink()
        _CACHE_DIR.mkdir(exist_ok=True)
        _STAMP.write_text(digest)
    except OSError:
        pass
