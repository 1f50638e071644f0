"""Keep numba's on-disk cache of a package's kernels consistent with their sources.

numba (cache=True) re-validates a cached function against its own file only; a kernel that calls
kernels (or reads constants) in other files keeps their old machine code after those files change.
Called before a package imports its kernels, `ensure_fresh_cache` compares a hash of all kernel
sources with the one stored in the package's __pycache__ and, when it differs, deletes the cache
entries of every kernel file, so that numba recompiles them. Best effort: a read-only install is
left alone (numba then still re-validates each file's own source).
"""
from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Sequence

STAMP_NAME = "kernels.sha256"


def sources_digest(root: Path, files: Sequence[str]) -> str:
    """SHA-256 over the names and contents of `files` (paths relative to `root`)."""
    digest = hashlib.sha256()
    for name in files:
        digest.update(name.encode())
        digest.update((root / name).read_bytes())
    return digest.hexdigest()


def ensure_fresh_cache(root: Path, files: Sequence[str]) -> bool:
    """Delete the kernels' cache entries if any kernel source changed since the stamp in
    root/__pycache__ was written; returns True when it deleted (or found nothing to keep)."""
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
