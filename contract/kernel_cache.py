"""Keep numba's on-disk cache of a package's kernels consistent with their sources.

numba (cache=True) re-validates a cached function against its own file only; a kernel that calls
kernels (or reads constants) in other files keeps their old machine code after those files change.
Called before a package imports its kernels, `ensure_fresh_cache` compares a hash of all kernel
sources with the one stored in the package's __pycache__ and, when it differs, deletes the cache
entries of every kernel file, so that numba recompiles them. Best effort: a read-only install is
left alone (numba then still re-validates each file's own source).

`compile_lock` serialises the first compile of a package's kernels between processes: when
several simulators or autopilots start at once on a fresh install (`sitl up --vehicles 4`, a
parallel test run), the first compiles and writes the cache while the others wait, then load it,
instead of every process compiling the same machine code side by side.
"""
from __future__ import annotations

import hashlib
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator, Sequence

try:
    import fcntl
except ImportError:          # not POSIX: no lock, each process compiles for itself
    fcntl = None

STAMP_NAME = "kernels.sha256"
LOCK_NAME = "kernels.lock"
LOCK_POLL_S = 0.05           # wall time between attempts to take the compile lock, s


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


@contextmanager
def compile_lock(root: Path, should_stop: Callable[[], bool] = lambda: False) -> Iterator[bool]:
    """Hold an exclusive lock on root/__pycache__/kernels.lock while the body compiles or loads
    the package's kernels; yields True when it holds the lock, False when it could not take one
    (read-only install, no fcntl: the body runs unlocked). While another process holds it, wait,
    checking should_stop() every LOCK_POLL_S; when that turns true, run the body unlocked (the
    caller's own stop check then ends it)."""
    handle = None
    if fcntl is not None:
        try:
            (root / "__pycache__").mkdir(exist_ok=True)
            handle = open(root / "__pycache__" / LOCK_NAME, "a+b")
        except OSError:
            handle = None
    try:
        locked = handle is not None and _take(handle, should_stop)
        yield locked
    finally:
        if handle is not None:
            handle.close()       # closing the file releases the lock


def lock_held(root: Path) -> bool:
    """Whether some process holds root's compile lock now (it compiles, or loads, the package's
    kernels). A probe: takes and drops the lock at once if it is free."""
    lock = root / "__pycache__" / LOCK_NAME
    if fcntl is None or not lock.is_file():
        return False
    try:
        with open(lock, "a+b") as handle:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return False
    return False      # closing the file released it


def _take(handle, should_stop: Callable[[], bool]) -> bool:
    while True:
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            if should_stop():
                return False
            time.sleep(LOCK_POLL_S)
        except OSError:
            return False
