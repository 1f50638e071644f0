"""The gcs_scripts as a user runs them (subprocesses) against one --speed 0 stack."""

import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from stack_support import fast_stack_config
from fleet.stack import Stack

REPO = Path(__file__).resolve().parents[2]
SCRIPT_WALL_S = 60.0  # wall bound on one script run at --speed 0


@pytest.fixture(scope="module")
def stack(tmp_path_factory, slot_pool):
    with slot_pool.lease() as slot, Stack(fast_stack_config(slot, tmp_path_factory.mktemp("gcs_scripts")),
                                          progress=print) as running:
        yield running


def gcs_url(stack: Stack) -> str:
    return f"udpin:127.0.0.1:{stack.config.ports.gcs}"


def run_script(module: str, *args: str, timeout_s: float = SCRIPT_WALL_S) -> subprocess.CompletedProcess:
    t0 = time.monotonic()
    done = subprocess.run([sys.executable, "-m", f"gcs_scripts.{module}", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout_s)
    print(f"--- gcs_scripts.{module} {' '.join(args)}: exit {done.returncode} in {time.monotonic() - t0:.1f} s")
    print(done.stdout)
    print(done.stderr, file=sys.stderr)
    return done


def test_arm_then_disarm(stack):
    done = run_script("arm", "--url", gcs_url(stack), "--hold", "2")
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert out.index("] armed") < out.index("staying armed 2 s") < out.index("] disarmed"), out


def printed_value(done: subprocess.CompletedProcess, name: str) -> float:
    """The value of the script's last line, `NAME = VALUE`."""
    last = done.stdout.strip().splitlines()[-1]
    assert last.startswith(f"{name} = "), done.stdout
    return float(last.split("=", 1)[1])


def test_param_get_and_set_round_trip(stack):
    url, name = gcs_url(stack), "MPC_XY_VEL_MAX"
    got = run_script("param", "--url", url, "get", name)
    assert got.returncode == 0, got.stderr
    original = printed_value(got, name)
    new_value = original - 1.0 if original > 2.0 else original + 1.0
    put = run_script("param", "--url", url, "set", name, f"{new_value:g}")
    assert put.returncode == 0, put.stderr
    assert abs(printed_value(put, name) - new_value) < 1e-5, put.stdout
    again = run_script("param", "--url", url, "get", name)
    assert abs(printed_value(again, name) - new_value) < 1e-5, (new_value, again.stdout)
    restore = run_script("param", "--url", url, "set", name, f"{original:g}")
    assert restore.returncode == 0, restore.stderr


def test_param_errors_are_clear(stack):
    url = gcs_url(stack)
    unknown = run_script("param", "--url", url, "get", "NO_SUCH_PARAM")
    assert unknown.returncode == 1 and "PARAM_VALUE for NO_SUCH_PARAM" in unknown.stderr, unknown.stderr
    not_a_number = run_script("param", "--url", url, "set", "MPC_XY_VEL_MAX", "fast")
    assert not_a_number.returncode == 1 and \
        "MPC_XY_VEL_MAX is a float parameter; expected a number, got 'fast'" in not_a_number.stderr, \
        not_a_number.stderr
    too_long = run_script("param", "--url", url, "get", "A_NAME_LONGER_THAN_16")
    assert too_long.returncode == 1 and "1..16 ASCII characters" in too_long.stderr, too_long.stderr
    for result in (unknown, not_a_number, too_long):
        assert "Traceback" not in result.stderr


def test_inject_failure_denied_until_enabled_then_accepted_and_cleared(stack):
    url = gcs_url(stack)
    denied = run_script("inject_failure", "--url", url, "baro", "stuck")
    assert denied.returncode == 1 and "DENIED" in denied.stderr, (denied.stdout, denied.stderr)
    assert "SYS_FAILURE_EN" in denied.stdout + denied.stderr, "the vehicle's reason is not shown"
    stuck = run_script("inject_failure", "--url", url, "--enable", "baro", "stuck")
    assert stuck.returncode == 0 and "baro stuck: ACCEPTED" in stuck.stdout, (stuck.stdout, stuck.stderr)
    unsupported = run_script("inject_failure", "--url", url, "baro", "garbage")
    assert unsupported.returncode == 1 and "UNSUPPORTED" in unsupported.stderr, unsupported.stderr
    cleared = run_script("inject_failure", "--url", url, "baro", "ok")
    assert cleared.returncode == 0, cleared.stderr
    off = run_script("param", "--url", url, "set", "SYS_FAILURE_EN", "0")
    assert off.returncode == 0, off.stderr
    for result in (denied, stuck, unsupported, cleared):
        assert "Traceback" not in result.stderr


def test_set_mode_posctl_then_hold(stack):
    url = gcs_url(stack)
    for mode in ("POSCTL", "HOLD"):
        done = run_script("set_mode", "--url", url, "--mode", mode)
        assert done.returncode == 0, done.stderr
        assert f"] mode is {mode}" in done.stdout, done.stdout


def test_set_mode_rejects_an_unknown_mode(stack):
    done = run_script("set_mode", "--url", gcs_url(stack), "--mode", "WARP")
    assert done.returncode == 2 and "invalid choice" in done.stderr, done.stderr


def test_takeoff_hover_land(stack):
    done = run_script("takeoff_hover_land", "--url", gcs_url(stack), "--alt", "10", "--hover", "10",
                      timeout_s=120.0)
    assert done.returncode == 0, done.stderr
    out = done.stdout
    steps = ["] armed", "taking off to 10 m", "reached altitude", "hovering 10 s", "] landing",
             "on the ground", "] disarmed", "done: flight of"]
    positions = [out.find(step) for step in steps]
    assert all(p >= 0 for p in positions) and positions == sorted(positions), (steps, positions, out)


def test_manual_fly_arms_in_posctl_flies_the_sticks_and_lands(stack):
    """pymavlink's raw MANUAL_CONTROL on wall time at --speed 0 (10-30x): the signal is never lost
    (both clocks), POSCTL flies the pitch stick, centred sticks stop it."""
    done = run_script("manual_fly", "--url", gcs_url(stack), "--alt", "5", "--forward", "3", timeout_s=120.0)
    assert done.returncode == 0, done.stderr
    out = done.stdout
    steps = ["Mode POSCTL", "] armed", "throttle up to 5 m", "holding", "pitch stick forward", "sticks centred\n",
             "] landing", "on the ground", "] disarmed", "done:"]
    positions = [out.find(step) for step in steps]
    assert all(p >= 0 for p in positions) and positions == sorted(positions), (steps, positions, out)
    assert "Manual control lost" not in out, out
    forward = next(line for line in out.splitlines() if "forward at" in line)
    speed = float(forward.split("forward at", 1)[1].split("m/s", 1)[0])
    assert speed >= 5.0, f"3 s of full pitch stick in POSCTL (MPC_VEL_MANUAL 10 m/s): {forward}"


def test_no_vehicle_on_the_port_is_a_clear_timeout():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    t0 = time.monotonic()
    done = run_script("arm", "--url", f"udpin:127.0.0.1:{port}", "--connect-timeout", "2")
    took_s = time.monotonic() - t0
    assert done.returncode == 1 and "no autopilot heartbeat" in done.stderr, done.stderr
    assert took_s < 15.0, f"a 2 s connect timeout took {took_s:.1f} s"


def test_bad_flight_arguments_fail_before_connecting():
    t0 = time.monotonic()
    for args, message in ((["--alt", "500"], "--alt 500 m is outside 1..100 m"),
                          (["--hover", "-1"], "--hover -1 s is outside 0..600 s")):
        done = run_script("takeoff_hover_land", "--url", "udpin:127.0.0.1:0", *args)
        assert done.returncode == 1 and message in done.stderr and "Traceback" not in done.stderr, done.stderr
    assert time.monotonic() - t0 < 20.0, "argument errors must not wait for a vehicle"


def test_sysid_picks_one_vehicle_on_the_shared_gcs_port(tmp_path, port_slot):
    """Two autopilots send to one GCS port; --sysid 2 must command vehicle 2 and only it."""
    import json
    import threading

    modes: dict[str, str] = {}
    lock = threading.Lock()

    def on_status(sample):
        with lock:
            modes[str(sample.key_expr)] = json.loads(sample.payload.to_bytes())["mode"]

    with Stack(fast_stack_config(port_slot, tmp_path, vehicles=2), progress=print) as two:
        sub = two.session.declare_subscriber("autopilot/*/status", on_status)
        try:
            done = run_script("set_mode", "--url", gcs_url(two), "--sysid", "2", "--mode", "POSCTL")
            assert done.returncode == 0, done.stderr
            assert "connected to system 2" in done.stdout, done.stdout
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline:
                with lock:
                    seen = dict(modes)
                if seen.get("autopilot/1/status") == "POSCTL" and "autopilot/0/status" in seen:
                    break
                time.sleep(0.05)
            assert seen.get("autopilot/1/status") == "POSCTL", seen
            assert seen.get("autopilot/0/status") != "POSCTL", f"vehicle 1 changed mode too: {seen}"
        finally:
            sub.undeclare()


def write_plan(path: Path) -> None:
    """A QGroundControl plan around the simulator's home: takeoff to 8 m, two waypoints; an
    inclusion fence around them; a rally point."""
    import json

    from contract.map_projection import reproject
    from sitl.geo import DEFAULT_HOME

    def ll(north_m, east_m):
        return list(reproject(DEFAULT_HOME.lat_deg, DEFAULT_HOME.lon_deg, north_m, east_m))

    def item(command, north_m, east_m, params=(0, 2.0, 0, None)):
        return {"type": "SimpleItem", "autoContinue": True, "command": command, "frame": 3,
                "params": [*params, *ll(north_m, east_m), 8.0]}
    path.write_text(json.dumps({
        "fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
        "mission": {"version": 2, "items": [item(22, 0, 0, (0, 0, 0, None)), item(16, 12, 0), item(16, 12, 12)]},
        "geoFence": {"version": 2, "circles": [],
                     "polygons": [{"inclusion": True, "polygon": [ll(-40, -40), ll(60, -40), ll(60, 60), ll(-40, 60)]}]},
        "rallyPoints": {"version": 2, "points": [[*ll(-5, 0), 10.0]]}}))


def test_mission_script_uploads_a_qgc_plan_flies_it_and_lands(stack, tmp_path):
    from gcs_scripts.common import MAV, connect
    from gcs_scripts.mission_transfer import download, upload

    plan = tmp_path / "flight.plan"
    write_plan(plan)
    done = run_script("mission", "--url", gcs_url(stack), "--plan", str(plan), timeout_s=120.0)
    try:
        assert done.returncode == 0, done.stderr
        out = done.stdout
        for words in ("uploading 4 fence items", "uploading 1 rally points items", "uploading 3 mission items",
                      "reached item 1 of 3", "reached item 2 of 3", "reached item 3 of 3", "mission complete",
                      "landing", "disarmed", "3 of 3 items reached"):
            assert words in out, f"{words!r} not in the output:\n{out}"
        assert out.index("reached item 1 of 3") < out.index("reached item 3 of 3") < out.index("mission complete")
        vehicle = connect(gcs_url(stack), echo_statustext=False)
        fence = download(vehicle, MAV.MAV_MISSION_TYPE_FENCE)
        assert len(fence) == 4 and all(i.command == MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION for i in fence), fence
    finally:   # the module's stack flies on: no fence or rally point left behind
        vehicle = connect(gcs_url(stack), echo_statustext=False)
        for mission_type in (MAV.MAV_MISSION_TYPE_FENCE, MAV.MAV_MISSION_TYPE_RALLY, MAV.MAV_MISSION_TYPE_MISSION):
            upload(vehicle, [], mission_type)
        vehicle.conn.close()


def test_mission_script_refuses_a_broken_plan_file_in_one_line(stack, tmp_path):
    plan = tmp_path / "broken.plan"
    plan.write_text('{"fileType": "Plan", "mission": {"items": [{"command": 16}]}}')
    done = run_script("mission", "--url", gcs_url(stack), "--plan", str(plan))
    assert done.returncode == 1 and "params" in done.stderr and "Traceback" not in done.stderr, done.stderr
