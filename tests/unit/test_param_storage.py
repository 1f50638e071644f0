"""Atomic parameter persistence: a crash at any point never leaves a broken file."""
import json
import signal
import subprocess
import sys
import time

import pytest

from autopilot.params import storage as param_storage
from autopilot.params.storage import ParamFileError, load_param_file, save_param_file


def test_round_trip(tmp_path):
    path = tmp_path / "a" / "b.json"
    save_param_file(path, {"X": 1.5, "N": 3})
    loaded = load_param_file(path)
    assert loaded.problem is None and loaded.values == {"X": 1.5, "N": 3.0}, loaded


def test_absent_file_is_no_problem(tmp_path):
    loaded = load_param_file(tmp_path / "none.json")
    assert loaded.problem is None and loaded.values == {}


def test_failed_replace_keeps_old_file_and_leaves_no_temp(tmp_path, monkeypatch):
    path = tmp_path / "p.json"
    save_param_file(path, {"X": 1.0})
    old = path.read_bytes()

    def broken_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(param_storage.os, "replace", broken_replace)
    with pytest.raises(ParamFileError, match="No space left"):
        save_param_file(path, {"X": 2.0})
    assert path.read_bytes() == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.json"], list(tmp_path.iterdir())


def test_failed_write_keeps_old_file(tmp_path, monkeypatch):
    path = tmp_path / "p.json"
    save_param_file(path, {"X": 1.0})

    def broken_fsync(fd):
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(param_storage.os, "fsync", broken_fsync)
    with pytest.raises(ParamFileError):
        save_param_file(path, {"X": 2.0})
    assert load_param_file(path).values == {"X": 1.0}
    assert [p.name for p in tmp_path.iterdir()] == ["p.json"]


def test_non_finite_values_are_refused_before_touching_the_file(tmp_path):
    path = tmp_path / "p.json"
    save_param_file(path, {"X": 1.0})
    with pytest.raises(ValueError, match="finite"):
        save_param_file(path, {"X": float("nan")})
    assert load_param_file(path).values == {"X": 1.0}


WRITER = r"""
import sys
from autopilot.params.storage import save_param_file
path = sys.argv[1]
i = 0
print("ready", flush=True)
while True:
    i += 1
    # a large table, so a kill often lands mid-write
    save_param_file(path, {f"P{k:04d}": float(i) for k in range(2000)})
"""


def test_killed_writer_never_leaves_a_broken_file(tmp_path):
    path = tmp_path / "params.json"
    seen_values = set()
    kills = 12
    for attempt in range(kills):
        proc = subprocess.Popen([sys.executable, "-c", WRITER, str(path)], stdout=subprocess.PIPE)
        try:
            assert proc.stdout.readline().strip() == b"ready"
            time.sleep(0.05 + 0.013 * attempt)     # kill at varying points of the write cycle
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=10)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
        if not path.exists():
            continue   # killed before the first replace
        loaded = load_param_file(path)
        assert loaded.problem is None, f"kill {attempt}: {loaded.problem}"
        values = set(loaded.values.values())
        assert len(loaded.values) == 2000 and len(values) == 1, (attempt, len(loaded.values), sorted(values)[:3])
        seen_values |= values
        json.loads(path.read_text())    # plain JSON, readable by anyone
    assert seen_values, "the writer never completed a save; the test proved nothing"
    leftovers = [p.name for p in tmp_path.iterdir() if p.name != "params.json"]
    # temp files of killed writers may remain (never the target); they must not be mistaken for it
    assert all(name.startswith(".params.json.") and name.endswith(".tmp") for name in leftovers), leftovers


PAUSING_WRITER = r"""
import os, sys, time
from autopilot import state_file
from autopilot.params import storage as param_storage
path, pause_in = sys.argv[1], sys.argv[2]
param_storage.save_param_file(path, {"X": 1.0})           # the old, complete file
def announce_and_hang(*args):
    print("paused", flush=True)
    time.sleep(60)
if pause_in == "fsync":        # temp file written, not yet renamed over the target
    param_storage.os.fsync = announce_and_hang
else:                          # renamed, directory not yet synced
    state_file._fsync_directory = announce_and_hang
print("ready", flush=True)
param_storage.save_param_file(path, {"X": 2.0})
"""


@pytest.mark.parametrize("pause_in, expected", [("fsync", 1.0), ("dirsync", 2.0)])
def test_kill_at_a_known_point_of_the_write(tmp_path, pause_in, expected):
    path = tmp_path / "params.json"
    proc = subprocess.Popen([sys.executable, "-c", PAUSING_WRITER, str(path), pause_in], stdout=subprocess.PIPE)
    try:
        assert proc.stdout.readline().strip() == b"ready"
        assert proc.stdout.readline().strip() == b"paused"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    loaded = load_param_file(path)
    assert loaded.problem is None and loaded.values == {"X": expected}, (pause_in, loaded)


def test_param_store_removes_temp_files_of_a_crashed_writer(tmp_path):
    from autopilot.params.store import ParamStore
    from autopilot.params.definitions import ParamDef
    path = tmp_path / "params.json"
    save_param_file(path, {"A": 2.0})
    stale = tmp_path / ".params.json.abc123.tmp"
    stale.write_bytes(b'{"format": "mavsitl-params", "vers')
    other = tmp_path / "unrelated.tmp"
    other.write_bytes(b"keep me")
    store = ParamStore([ParamDef("A", 1.0, "", 0.0, 5.0, "a")], path)
    assert store.get("A") == 2.0 and not stale.exists() and other.exists()
