"""`sitl` command line: help, airframes, user errors (exit 2, one line, no traceback), signals."""

import signal
import socket

import pytest

from conftest import run_sitl_command
from scripted_autopilot import ScriptedAutopilot

RUN_FLAGS = ("--airframe", "--instance", "--speed", "--seed", "--tcp", "--no-lockstep", "--wind",
             "--turbulence", "--home", "--physics-hz", "--no-noise", "--gps-profile", "--hil-port",
             "--zenoh-connect", "--no-zenoh", "--busy-poll-us", "--log-level")


def test_help_lists_commands_and_every_run_flag():
    top = run_sitl_command("--help")
    assert top.returncode == 0 and "run" in top.stdout and "airframes" in top.stdout, top.stdout
    run_help = run_sitl_command("run", "--help")
    missing = [flag for flag in RUN_FLAGS if flag not in run_help.stdout]
    assert run_help.returncode == 0 and not missing, f"missing from `sitl run --help`: {missing}"


def test_airframes_lists_names_and_descriptions():
    result = run_sitl_command("airframes")
    rows = dict(line.split(None, 1) for line in result.stdout.splitlines() if line.strip())
    assert result.returncode == 0 and "quad_x" in rows, result.stdout + result.stderr
    assert len(rows["quad_x"]) > 10, f"quad_x description: {rows['quad_x']!r}"


def assert_user_error(result, *needles: str) -> None:
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.returncode == 2, f"exit {result.returncode}, stderr:\n{result.stderr}"
    assert "Traceback" not in result.stderr, result.stderr
    errors = [line for line in lines if ": error" in line]   # not the usage lines (--log-level ...error})
    assert len(errors) == 1, f"expected one error line, got:\n{result.stderr}"
    for needle in needles:
        assert needle in errors[0], f"{needle!r} not in {errors[0]!r}"


@pytest.mark.parametrize("home", ["abc", "91,8,400", "47,8", "47,8,nan", "47,,400"])
def test_bad_home_is_a_clear_error(home):
    assert_user_error(run_sitl_command("run", "--no-zenoh", "--home", home), "--home")


def test_bad_airframe_is_a_clear_error():
    assert_user_error(run_sitl_command("run", "--no-zenoh", "--airframe", "no_such_frame"),
                      "--airframe", "no_such_frame")


def test_bad_physics_rate_is_a_clear_error():
    assert_user_error(run_sitl_command("run", "--no-zenoh", "--physics-hz", "300"), "300")


def test_unknown_gps_profile_is_a_clear_error_naming_the_profiles():
    assert_user_error(run_sitl_command("run", "--no-zenoh", "--gps-profile", "rtk9000"),
                      "--gps-profile", "rtk9000", "px4", "standalone")


@pytest.mark.parametrize("flag, env", [(("--busy-poll-us", "-1"), None), (("--busy-poll-us", "nan"), None),
                                       ((), {"MAVSITL_BUSY_POLL_US": "fast"})])
def test_bad_busy_poll_window_is_a_clear_error(flag, env, monkeypatch):
    if env:
        monkeypatch.setenv(*next(iter(env.items())))
    result = run_sitl_command("run", "--no-zenoh", *flag)
    assert_user_error(result, "--busy-poll-us" if flag else "MAVSITL_BUSY_POLL_US", "0..10000")


def test_no_busy_polling_still_steps_in_lockstep(sitl_process, free_udp_port):
    """--busy-poll-us 0: the simulator blocks for every reply; each reply still advances one step."""
    port = free_udp_port()
    sim = sitl_process("--hil-port", str(port), "--speed", "0", "--no-zenoh", "--busy-poll-us", "0")
    ready = sim.find_line("sitl ready:")
    assert "(busy poll 0 us)" in ready, ready
    ap = ScriptedAutopilot(port)
    try:
        assert ap.run_until(1_000_000, wall_timeout_s=30.0) >= 1_000_000
    finally:
        ap.close()
    assert sim.stop(signal.SIGTERM) == 0, sim.text()[-2000:]
    assert "sim t=1.0" in sim.find_line("sitl stopped:"), sim.text()[-2000:]


def test_port_in_use_is_a_clear_error(free_udp_port):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        assert_user_error(run_sitl_command("run", "--no-zenoh", "--hil-port", str(port)),
                          f"127.0.0.1:{port}")


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_signal_stops_cleanly_with_one_summary_line(sitl_process, free_udp_port, signum):
    port = free_udp_port()
    sim = sitl_process("--hil-port", str(port), "--speed", "0", "--no-zenoh")
    ready = sim.find_line("sitl ready:")
    assert f"127.0.0.1:{port}" in ready and "(busy poll 150 us)" in ready, ready
    ap = ScriptedAutopilot(port)
    try:
        ap.run_until(1_000_000, wall_timeout_s=30.0)
        rc = sim.stop(signum)
    finally:
        ap.close()
    summaries = [line for line in sim.lines if "sitl stopped:" in line]
    assert rc == 0, f"exit {rc} on {signum!r}:\n{sim.text()[-2000:]}"
    assert len(summaries) == 1 and "Traceback" not in sim.text(), sim.text()[-2000:]
    assert "sim t=1.000000 s" in summaries[0] and signal.Signals(signum).name in summaries[0], summaries[0]
    assert set(sim.summary_counters().values()) == {0}, summaries[0]


def test_signal_before_any_autopilot_stops_cleanly(sitl_process, free_udp_port):
    sim = sitl_process("--hil-port", str(free_udp_port()), "--speed", "1", "--no-zenoh")
    assert sim.stop(signal.SIGTERM) == 0, sim.text()
    assert sim.find_line("sitl stopped: sim t=0.004000 s steps=0") is not None, sim.text()
