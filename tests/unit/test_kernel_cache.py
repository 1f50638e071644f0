"""The numba cache guards of the autopilot and the dynamics: every kernel module is listed, and a
change in any listed source deletes the cache entries of all of them (numba alone re-validates a
file's own source)."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from autopilot import kernel_cache as autopilot_kernels
from contract import kernel_cache as kc
from sitl.dynamics import cache_guard as dynamics_kernels


@pytest.mark.parametrize("guard", [autopilot_kernels, dynamics_kernels], ids=["autopilot", "dynamics"])
def test_every_module_with_kernels_is_guarded(guard):
    root = guard.PACKAGE_DIR
    with_kernels = {str(p.relative_to(root)) for p in root.rglob("*.py")
                    if re.search(r"^@njit", p.read_text(), re.MULTILINE)}
    missing = with_kernels - set(guard.KERNEL_FILES)
    assert not missing, f"modules with @njit kernels missing from KERNEL_FILES: {sorted(missing)}"
    assert all((root / name).is_file() for name in guard.KERNEL_FILES), guard.KERNEL_FILES


def test_a_changed_callee_source_clears_the_callers_cache(tmp_path):
    (tmp_path / "sub").mkdir()
    files = ("caller.py", "sub/callee.py")
    (tmp_path / "caller.py").write_text("# calls callee\n")
    (tmp_path / "sub" / "callee.py").write_text("X = 1\n")
    cache_entries = [tmp_path / "__pycache__" / "caller.f-3.py311.nbi", tmp_path / "__pycache__" / "caller.f-3.py311.1.nbc",
                     tmp_path / "sub" / "__pycache__" / "callee.g-1.py311.nbi"]
    assert kc.ensure_fresh_cache(tmp_path, files), "no stamp yet: a fresh cache"
    for entry in cache_entries:
        entry.parent.mkdir(exist_ok=True)
        entry.write_bytes(b"machine code")
    other = tmp_path / "__pycache__" / "unrelated.cpython-311.pyc"
    other.write_bytes(b"bytecode")
    assert not kc.ensure_fresh_cache(tmp_path, files), "sources unchanged: the cache stays"
    assert all(e.exists() for e in cache_entries)
    (tmp_path / "sub" / "callee.py").write_text("X = 2\n")
    assert kc.ensure_fresh_cache(tmp_path, files)
    assert not any(e.exists() for e in cache_entries), [e for e in cache_entries if e.exists()]
    assert other.exists(), "only kernel cache entries are deleted"


def _hold_lock_in_child(root: Path, held: "multiprocessing.synchronize.Event", release) -> None:
    with kc.compile_lock(root):
        held.set()
        release.wait(10.0)


def test_compile_lock_makes_a_second_process_wait_then_gives_it_the_lock(tmp_path):
    import multiprocessing
    import time

    ctx = multiprocessing.get_context("fork")
    held, release = ctx.Event(), ctx.Event()
    child = ctx.Process(target=_hold_lock_in_child, args=(tmp_path, held, release))
    child.start()
    try:
        assert held.wait(10.0), "the child never took the lock"
        stops = []

        def stop_after_a_few_polls() -> bool:
            stops.append(time.monotonic())
            return len(stops) >= 4

        with kc.compile_lock(tmp_path, stop_after_a_few_polls) as locked:
            assert not locked, "took a lock another process holds"
        assert len(stops) == 4, f"polled {len(stops)} times"
        release.set()
        child.join(10.0)
        t0 = time.monotonic()
        with kc.compile_lock(tmp_path) as locked:
            assert locked, "lock not taken after the holder released it"
        assert time.monotonic() - t0 < 2.0
    finally:
        release.set()
        child.join(10.0)
        if child.is_alive():
            child.kill()


def test_compile_lock_on_an_unwritable_root_runs_the_body_unlocked(tmp_path):
    missing = tmp_path / "file-not-dir"
    missing.write_text("x")
    with kc.compile_lock(missing) as locked:
        assert locked is False
