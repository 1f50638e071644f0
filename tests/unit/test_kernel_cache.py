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
