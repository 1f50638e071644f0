"""The starting stack's line while kernels compile (fleet/kernel_progress.py): a held compile lock
is seen by the probe and named, the cached kernels counted; nothing is said when no lock is held."""
from __future__ import annotations

from contract.kernel_cache import LOCK_NAME, compile_lock, lock_held
from fleet.kernel_progress import compile_note, package_dir


def _fake_kernel_package(tmp_path, name: str, n_cached: int):
    root = tmp_path / name
    (root / "half" / "__pycache__").mkdir(parents=True)
    (root / "__init__.py").write_text("")
    (root / "half" / "__init__.py").write_text("")
    for k in range(n_cached):
        (root / "half" / "__pycache__" / f"kernels.f{k}-1.py311.nbi").write_bytes(b"")
    return root


def test_the_probe_sees_a_held_lock_and_leaves_a_free_one_free(tmp_path):
    assert not lock_held(tmp_path), "no lock file: nothing can be compiling"
    with compile_lock(tmp_path) as locked:
        assert locked
        assert lock_held(tmp_path), "the lock is held by this block"
    assert (tmp_path / "__pycache__" / LOCK_NAME).is_file()
    assert not lock_held(tmp_path), "released at the end of the block"
    with compile_lock(tmp_path) as locked:       # the probe did not keep it
        assert locked


def test_the_note_names_the_half_being_compiled_and_counts_the_cached_kernels(tmp_path, monkeypatch):
    _fake_kernel_package(tmp_path, "fake_kernels_pkg", n_cached=3)
    monkeypatch.syspath_prepend(str(tmp_path))
    halves = (("fake_kernels_pkg", "half", "physics"),)
    assert compile_note(halves) == ""
    with compile_lock(tmp_path / "fake_kernels_pkg" / "half"):
        note = compile_note(halves)
    assert "compiling the physics kernels" in note and "3 cached so far" in note, note
    assert compile_note(halves) == ""


def test_a_package_that_is_not_installed_says_nothing():
    assert compile_note((("no_such_package_here", "half", "physics"),)) == ""


def test_the_package_a_child_would_import_from_the_working_directory_comes_first(tmp_path, monkeypatch):
    """A stack launched from a clone that was `pip install .`-ed: its children (`python -m sitl` in
    that directory) import the clone, so the clone's compile locks are the ones to probe."""
    installed = tmp_path / "site"
    _fake_kernel_package(installed, "fake_kernels_pkg", n_cached=1)
    clone = tmp_path / "clone"
    _fake_kernel_package(clone, "fake_kernels_pkg", n_cached=2)
    monkeypatch.syspath_prepend(str(installed))
    monkeypatch.delenv("PYTHONPATH", raising=False)
    assert package_dir("fake_kernels_pkg") == installed / "fake_kernels_pkg"
    monkeypatch.chdir(clone)
    assert package_dir("fake_kernels_pkg") == clone / "fake_kernels_pkg"
    halves = (("fake_kernels_pkg", "half", "physics"),)
    with compile_lock(clone / "fake_kernels_pkg" / "half"):
        note = compile_note(halves)
    assert "2 cached so far" in note, note
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("PYTHONPATH", str(clone))
    assert package_dir("fake_kernels_pkg") == clone / "fake_kernels_pkg"
