"""MAVProxy driven through its console, for the client tests."""
from __future__ import annotations

import shutil
import subprocess
import sys
import threading


class MavproxyConsole:
    """MAVProxy as a user runs it: its command prompt fed through stdin, its output collected."""

    def __init__(self, master: str, modules: str = "mode,cmdlong,arm,param", cwd=None):
        mavproxy = shutil.which("mavproxy.py") or shutil.which("mavproxy.py", path=str(sys.prefix) + "/bin")
        assert mavproxy is not None, "mavproxy.py not found: install the test extra (pip install '.[test]')"
        argv = [sys.executable, mavproxy, "--master", master, "--no-state",
                "--default-modules", modules,
                "--heartbeat-rate", "20"]  # MAVProxy's 1 Hz wall would be >10 s of sim time at --speed 0
        self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True, bufsize=1, cwd=cwd)
        self.lines: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def saw(self, text: str) -> bool:
        return any(text in line for line in self.lines)

    def type(self, command: str) -> None:
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def close(self) -> str:
        if self.proc.poll() is None:
            self.proc.terminate()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=5)
        return "\n".join(self.lines)
