"""`sitl demo`, the README's main command, end to end as a user runs it."""

import re
import socket
import subprocess
import sys
import time
from pathlib import Path

from fleet.flight_metrics import CALM_AIR_BOUNDS
from stack_support import port_offset

REPO = Path(__file__).resolve().parents[2]
DEMO_WALL_S = 120.0  # startup (numba cache) + a 37 s flight at --speed 0


def run_demo(*args: str, timeout_s: float = DEMO_WALL_S) -> subprocess.CompletedProcess:
    t0 = time.monotonic()
    done = subprocess.run([sys.executable, "-m", "fleet", "demo", *args], cwd=REPO, capture_output=True,
                          text=True, timeout=timeout_s)
    print(f"sitl demo {' '.join(args)}: exit {done.returncode} in {time.monotonic() - t0:.1f} s")
    print(done.stdout)
    print(done.stderr, file=sys.stderr)
    return done


def figure(out: str, label: str) -> float:
    match = re.search(re.escape(label) + r": ([0-9.]+)", out)
    assert match, f"no {label!r} in the summary:\n{out}"
    return float(match.group(1))


def test_demo_flies_and_prints_the_measured_figures(port_slot):
    done = run_demo("--port-offset", str(port_offset(port_slot)))
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert "measured from ground truth" in out and out.rstrip().endswith("sitl demo: OK"), out
    takeoff_s = figure(out, "takeoff to within 0.3 m of 10 m")
    rms_h_m = figure(out, "hover RMS error, horizontal")
    rms_v_m = figure(out, "hover RMS error, vertical")
    landing_m = figure(out, "landing distance from the takeoff point")
    rtf = figure(out, "real-time factor")
    b = CALM_AIR_BOUNDS
    assert (takeoff_s <= b.takeoff_time_s and rms_h_m <= b.hover_rms_horizontal_m
            and rms_v_m <= b.hover_rms_vertical_m and landing_m <= b.landing_distance_m), out
    assert "disarmed after landing: yes" in out, out
    assert rtf > 1.0, f"--speed 0 ran at {rtf}x real time"


def test_demo_refuses_bad_arguments_and_a_taken_gcs_port(port_slot):
    bad = run_demo("--alt", "500", timeout_s=30)
    assert bad.returncode == 2 and "--alt 500 m is outside 1..100 m" in bad.stderr, bad.stderr
    offset = port_offset(port_slot)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 14550 + offset))
        busy = run_demo("--port-offset", str(offset), timeout_s=30)
    assert busy.returncode == 2 and f"127.0.0.1:{14550 + offset}" in busy.stderr and "is taken" in busy.stderr, busy.stderr
    assert "Traceback" not in bad.stderr + busy.stderr
