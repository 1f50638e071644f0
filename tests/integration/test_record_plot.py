"""`sitl record` on a running `sitl up` stack (ground idle, --speed 1), then `sitl plot` of it.

Slot 55 (tests/integration/stack_support.py). Checks: 5 s of truth at 50 Hz recorded with no
seq gap, a second recorder stopped by SIGTERM exits 0 with its summary, the plot is a PNG; and
the exit status 2 lines of both commands for bad input.
"""

import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fleet.recording.reader import read_recording
from fleet.zenoh_router import free_tcp_endpoint
from stack_support import port_offset, read_until_line
from test_stack_up import finish, read_until_ready

REPO = Path(__file__).resolve().parents[2]
READY_WALL_S = 90.0       # first start compiles the physics with numba (cached afterwards)
RECORD_S = 5.0            # wall seconds recorded
TRUTH_HZ = 50.0           # sitl/{i}/truth rate in sim time (docs/hil.md); --speed 1: wall too
MIN_TRUTH_SHARE = 0.9     # of RECORD_S * TRUTH_HZ: recorder start-up and a loaded machine
SIGTERM_AFTER_S = 3.0


def sitl(*argv: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "fleet", *argv], cwd=REPO, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kwargs)


def run_sitl(*argv: str, timeout_s: float = 30.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "fleet", *argv], cwd=REPO, text=True,
                          capture_output=True, timeout=timeout_s)


def truth_line_counts(summary: str) -> tuple[int, int]:
    """(samples, dropped) of sitl/0/truth in a `sitl record` summary."""
    match = re.search(r"sitl/0/truth\s+(\d+) samples.*dropped (\d+)", summary)
    assert match, f"no sitl/0/truth line in the summary:\n{summary}"
    return int(match.group(1)), int(match.group(2))


@pytest.fixture
def idle_stack(tmp_path, port_slot):
    zenoh = free_tcp_endpoint()
    up = sitl("up", "--vehicles", "1", "--speed", "1", "--port-offset", str(port_offset(port_slot)),
              "--zenoh-listen", zenoh, "--log-dir", str(tmp_path / "logs"))
    try:
        ready, lines = read_until_ready(up, READY_WALL_S)
        if ready is None:
            up.kill()
            out, err = finish(up)
            pytest.fail(f"no ready line within {READY_WALL_S} s; stdout {lines + out.splitlines()}; "
                        f"stderr {err}")
        yield zenoh
    finally:
        if up.poll() is None:
            up.send_signal(signal.SIGTERM)
        finish(up)


@pytest.mark.timeout(150)
def test_record_idle_vehicle_without_drops_then_plot(idle_stack, tmp_path):
    timed = tmp_path / "timed.jsonl"
    stopped = tmp_path / "stopped.jsonl"
    recorder = sitl("record", "--out", str(timed), "--zenoh-connect", idle_stack,
                    "--duration", str(RECORD_S))
    interrupted = sitl("record", "--out", str(stopped), "--zenoh-connect", idle_stack,
                       "--keys", "sitl/0/truth")
    # SIGTERM once it records (on a loaded machine its start-up alone may take seconds)
    started, early = read_until_line(interrupted, "sitl record: recording", READY_WALL_S)
    assert started, f"the recorder did not start: {early}"
    time.sleep(SIGTERM_AFTER_S)
    interrupted.send_signal(signal.SIGTERM)
    out_i, err_i = interrupted.communicate(timeout=15)
    out_i = "\n".join(early) + "\n" + out_i
    out, err = recorder.communicate(timeout=RECORD_S + 15)

    assert recorder.returncode == 0, f"exit {recorder.returncode}; stdout {out}; stderr {err}"
    samples, dropped = truth_line_counts(out)
    expected = RECORD_S * TRUTH_HZ
    assert dropped == 0, f"{dropped} truth samples dropped:\n{out}"
    assert samples >= MIN_TRUTH_SHARE * expected, f"{samples} truth samples, expected ~{expected:.0f}:\n{out}"
    recording = read_recording(timed)
    gaps = recording.sequences().keys
    assert not recording.truncated_last_line
    assert gaps["sitl/0/truth"].samples == samples and gaps["sitl/0/truth"].dropped == 0, gaps
    for key in ("autopilot/0/estimate", "autopilot/0/status", "sitl/0/status"):
        assert key in gaps and gaps[key].dropped == 0, f"{key}: {gaps.get(key)}"

    assert interrupted.returncode == 0, f"exit {interrupted.returncode}; stdout {out_i}; stderr {err_i}"
    assert "SIGTERM received" in out_i, out_i
    samples_i, dropped_i = truth_line_counts(out_i)
    on_file = len(read_recording(stopped).payloads("sitl/0/truth"))
    # judged on the seconds the recorder says it recorded: on a loaded machine it may subscribe
    # well after it was started, but once subscribed it must keep up with the truth rate
    recorded = re.search(r"SIGTERM received; \d+ samples in ([0-9.]+) s", out_i)
    assert recorded, out_i
    recorded_s = float(recorded.group(1))
    assert dropped_i == 0 and samples_i == on_file > 0.5 * recorded_s * TRUTH_HZ and on_file > 0, (
        f"summary {samples_i} samples / {dropped_i} dropped in {recorded_s} s, file {on_file}:\n{out_i}")

    png = tmp_path / "flight.png"
    plotted = run_sitl("plot", str(timed), "--out", str(png))
    assert plotted.returncode == 0, f"exit {plotted.returncode}; {plotted.stdout}{plotted.stderr}"
    import matplotlib.image
    height_px, width_px = matplotlib.image.imread(png).shape[:2]
    assert height_px > 0 and width_px > 0 and png.stat().st_size > 20_000, (
        f"{width_px}x{height_px} px, {png.stat().st_size} bytes")

    tlogs = sorted((tmp_path / "logs" / "tlog").glob("autopilot0-gcs-*.tlog"))
    assert len(tlogs) == 1, f"GCS-link tlogs of the run: {tlogs}"
    tlog_png = tmp_path / "tlog.png"
    from_tlog = run_sitl("plot", str(tlogs[0]), "--out", str(tlog_png))
    assert from_tlog.returncode == 0, f"exit {from_tlog.returncode}; {from_tlog.stdout}{from_tlog.stderr}"
    assert "skipped" not in from_tlog.stdout, f"the autopilot's own tlog is not clean: {from_tlog.stdout}"
    assert tlog_png.stat().st_size > 20_000, f"{tlog_png.stat().st_size} bytes from {tlogs[0].stat().st_size} of tlog"


@pytest.mark.parametrize("content, message", [
    (None, "no such file"), ("", "is empty"), ("just text\n", "not a recording"),
])
def test_plot_of_a_missing_empty_or_foreign_file_exits_2_with_one_line(tmp_path, content, message):
    path = tmp_path / "input.jsonl"
    if content is not None:
        path.write_text(content)
    result = run_sitl("plot", str(path), "--out", str(tmp_path / "f.png"))
    assert result.returncode == 2, f"exit {result.returncode}; {result.stdout}{result.stderr}"
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and lines[0].startswith("sitl plot: error:"), lines
    assert not (tmp_path / "f.png").exists()


def test_record_without_a_router_exits_2_with_one_line(tmp_path):
    result = run_sitl("record", "--out", str(tmp_path / "r.jsonl"),
                      "--zenoh-connect", free_tcp_endpoint(), "--duration", "1")
    assert result.returncode == 2, f"exit {result.returncode}; {result.stdout}{result.stderr}"
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot reach the Zenoh router" in lines[0], lines
