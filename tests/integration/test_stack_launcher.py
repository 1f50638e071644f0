"""fleet.launcher with plain child processes: groups, SIGTERM then SIGKILL, death with the parent."""

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from fleet.launcher import Supervisor

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux-only")


def alive(pid: int) -> bool:
    """True while pid exists and is not a zombie."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return False
    return state != "Z"


def wait_gone(pids, timeout_s: float) -> list[int]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        left = [p for p in pids if alive(p)]
        if not left:
            return []
        time.sleep(0.05)
    return [p for p in pids if alive(p)]


def read_pid(path: Path, timeout_s: float = 10.0) -> int:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        text = path.read_text() if path.exists() else ""
        if text.strip():
            return int(text)
        time.sleep(0.05)
    raise AssertionError(f"{path} never got a pid")


def test_stop_reaches_grandchildren_and_kills_sigterm_ignorers(tmp_path):
    grandchild_pid_file = tmp_path / "grandchild.pid"
    spawner = textwrap.dedent(f"""
        import subprocess, sys, time
        p = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
        open({str(grandchild_pid_file)!r}, "w").write(str(p.pid))
        print("spawned", p.pid, flush=True)
        time.sleep(60)
    """)
    stubborn = "import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); print('up', flush=True); time.sleep(60)"
    sup = Supervisor(tmp_path / "logs", stop_timeout_s=1.0)
    a = sup.start("spawner", [sys.executable, "-c", spawner])
    b = sup.start("stubborn", [sys.executable, "-c", stubborn])
    grandchild = read_pid(grandchild_pid_file)
    assert os.getpgid(a.pid) == a.pid and os.getpgid(b.pid) == b.pid, "each child leads its own group"
    deadline = time.monotonic() + 10
    while "up" not in b.log_path.read_text() and time.monotonic() < deadline:
        time.sleep(0.05)
    t0 = time.monotonic()
    notes = sup.stop_all()
    took_s = time.monotonic() - t0
    left = wait_gone([a.pid, b.pid, grandchild], 3.0)
    assert not left, f"still alive after stop_all: {left}"
    assert any("stubborn" in n and "killed" in n for n in notes), notes
    assert took_s < 4.0, f"stop_all took {took_s:.2f} s with a 1 s SIGTERM timeout"
    assert "spawned" in a.log_tail()[-1]


def test_children_die_when_the_launcher_is_killed(tmp_path):
    child_pid_file = tmp_path / "child.pid"
    launcher = textwrap.dedent(f"""
        import sys, time
        from pathlib import Path
        from fleet.launcher import Supervisor
        sup = Supervisor(Path({str(tmp_path / 'logs')!r}))
        c = sup.start("sleeper", [sys.executable, "-c", "import time; time.sleep(60)"])
        open({str(child_pid_file)!r}, "w").write(str(c.pid))
        time.sleep(60)
    """)
    proc = subprocess.Popen([sys.executable, "-c", launcher], cwd=Path(__file__).resolve().parents[2])
    try:
        child = read_pid(child_pid_file)
        assert alive(child)
        proc.kill()  # SIGKILL: no cleanup code in the launcher runs
        proc.wait(timeout=5)
        left = wait_gone([child], 3.0)
        assert not left, f"child {child} outlived its SIGKILLed launcher"
    finally:
        proc.kill()
        proc.wait(timeout=5)


def test_dead_child_is_reported_with_its_log(tmp_path):
    with Supervisor(tmp_path / "logs") as sup:
        c = sup.start("crasher", [sys.executable, "-c", "print('about to fail'); raise SystemExit(3)"])
        deadline = time.monotonic() + 10
        while not sup.dead_children() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert sup.dead_children() == [c]
        assert c.exit_code() == 3
        assert c.log_tail() == ["about to fail"]
