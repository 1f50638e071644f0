"""The autopilot's MAVLink interface end to end: real `sitl run` + `autopilot run` processes on
loopback, ground stations (pymavlink's mavutil, MAVSDK) unchanged.

Every port is chosen free for the test; instance 3 gives system id 4. All waits are bounded and
report what was seen when they fail.
"""
from __future__ import annotations

import math
import os
import re
import signal
import struct
import subprocess
import sys
import threading
import time

import pytest
from pymavlink import mavutil

from conftest import REPO_ROOT, free_udp_port_number

M = mavutil.mavlink
INSTANCE = 3
SYSTEM_ID = INSTANCE + 1
READY_TIMEOUT_S = 60.0         # wall: the first start may compile numba kernels
PREARM_TIMEOUT_S = 90.0        # wall: estimator convergence and home take ~25 s of sim time
STOP_TIMEOUT_S = 10.0


class AutopilotProcess:
    """`python -m autopilot run ...` with stderr collected by a reader thread."""

    def __init__(self, args: list[str]):
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "autopilot", "run", *args], cwd=REPO_ROOT, stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.proc.stderr:
            self.lines.append(line.rstrip("\n"))

    def wait_for_line(self, pattern: str, timeout_s: float) -> str:
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for line in list(self.lines):
                if regex.search(line):
                    return line
            if self.proc.poll() is not None and not self._reader.is_alive():
                break
            time.sleep(0.05)
        raise AssertionError(f"autopilot: no line matching {pattern!r} in {timeout_s} s; "
                             f"exit={self.proc.poll()}; last lines:\n" + "\n".join(self.lines[-30:]))

    def stop(self) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(timeout=STOP_TIMEOUT_S)
        self._reader.join(STOP_TIMEOUT_S)
        return self.proc.returncode


class Stack:
    """sitl + autopilot with free ports; `gcs` is a mavutil connection listening on the GCS remote port."""

    def __init__(self, sitl_process, state_dir, speed: str):
        self.state_dir = state_dir
        self.hil_port = free_udp_port_number()
        self.gcs_bind = free_udp_port_number()
        self.api_bind = free_udp_port_number()
        self.api_remote = free_udp_port_number()
        self.gcs = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255, source_component=190)
        self.gcs_remote = self.gcs.port.getsockname()[1]
        self.sim = sitl_process("--instance", str(INSTANCE), "--hil-port", str(self.hil_port), "--speed", speed,
                                "--no-zenoh")
        self.autopilot = None
        self.start_autopilot()

    def start_autopilot(self) -> None:
        self.autopilot = AutopilotProcess([
            "--instance", str(INSTANCE), "--hil", f"udp:127.0.0.1:{self.hil_port}",
            "--gcs-bind-port", str(self.gcs_bind), "--gcs-remote-port", str(self.gcs_remote),
            "--api-bind-port", str(self.api_bind), "--api-remote-port", str(self.api_remote),
            "--state-dir", str(self.state_dir), "--no-zenoh"])
        self.autopilot.wait_for_line(r"autopilot ready", READY_TIMEOUT_S)

    def close(self) -> None:
        if self.autopilot is not None:
            self.autopilot.stop()
        self.gcs.close()


@pytest.fixture(scope="module")
def stack(module_sitl_process, tmp_path_factory):
    """One sitl + autopilot for the module's tests (each leaves the vehicle landed and disarmed)."""
    s = Stack(module_sitl_process, tmp_path_factory.mktemp("gcs_mavlink") / "state", speed="5")
    yield s
    s.close()


def recv(gcs, types, timeout_s: float, cond=lambda m: True):
    """The first message of `types` satisfying cond within timeout_s (AssertionError otherwise)."""
    deadline = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < deadline:
        m = gcs.recv_match(type=types, blocking=True, timeout=0.5)
        if m is None:
            continue
        last = m
        if cond(m):
            return m
    raise AssertionError(f"no {types} satisfying the condition within {timeout_s} s; last: {last}")


def command(gcs, cmd, *params, timeout_s: float = 10.0):
    p = list(params) + [math.nan] * (7 - len(params))
    gcs.mav.command_long_send(SYSTEM_ID, 1, cmd, 0, *p)
    return recv(gcs, "COMMAND_ACK", timeout_s, lambda m: m.command == cmd)


def wait_prearm(gcs):
    bit = M.MAV_SYS_STATUS_PREARM_CHECK
    return recv(gcs, "SYS_STATUS", PREARM_TIMEOUT_S, lambda m: m.onboard_control_sensors_health & bit)


def set_param(gcs, name: str, value: float, ptype=M.MAV_PARAM_TYPE_REAL32):
    gcs.mav.param_set_send(SYSTEM_ID, 1, name.encode(), value, ptype)
    return recv(gcs, "PARAM_VALUE", 10.0, lambda m: m.param_id == name)


def test_identity_and_stream_rates_in_sim_time(stack):
    gcs = stack.gcs
    hb = gcs.wait_heartbeat(timeout=20)
    assert hb is not None and hb.get_srcSystem() == SYSTEM_ID and hb.get_srcComponent() == 1, hb
    assert hb.autopilot == M.MAV_AUTOPILOT_PX4 and hb.type == M.MAV_TYPE_QUADROTOR, hb
    assert gcs.flightmode == "LOITER", gcs.flightmode

    def rates(wall_s: float) -> tuple[dict, float]:
        """Messages counted between the first and the last SYSTEM_TIME of the window, over the
        vehicle time between those two (messages outside them would count without their time)."""
        counts: dict[str, int] = {}
        at_last: dict[str, int] = {}      # the counts when the latest SYSTEM_TIME came
        first = last = None
        deadline = time.monotonic() + wall_s
        while time.monotonic() < deadline:
            m = gcs.recv_match(blocking=True, timeout=0.2)
            if m is None:
                continue
            if m.get_type() == "SYSTEM_TIME":
                if first is None:
                    first, counts = m.time_boot_ms, {}
                last, at_last = m.time_boot_ms, dict(counts)
            counts[m.get_type()] = counts.get(m.get_type(), 0) + 1
        assert first is not None and last > first, counts
        return at_last, (last - first) / 1000.0

    counts, sim_s = rates(4.0)
    expected_hz = {"ATTITUDE": 15, "ATTITUDE_QUATERNION": 10, "EXTENDED_SYS_STATE": 1, "VFR_HUD": 4,
                   "HEARTBEAT": 1, "SYS_STATUS": 1}
    for name, hz in expected_hz.items():
        measured = counts.get(name, 0) / sim_s
        assert abs(measured - hz) <= 0.2 * hz + 1.0 / sim_s, (name, measured, hz, sim_s, counts)
    ack = command(gcs, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, 20_000)
    assert ack.result == M.MAV_RESULT_ACCEPTED, ack
    counts, sim_s = rates(4.0)
    measured = counts.get("ATTITUDE", 0) / sim_s
    assert abs(measured - 50.0) <= 5.0, (measured, sim_s)


def test_arm_takeoff_hold_land_with_pymavlink(stack):
    gcs = stack.gcs
    gcs.wait_heartbeat(timeout=20)
    echo = set_param(gcs, "MIS_TAKEOFF_ALT", 4.0)
    assert echo.param_value == 4.0, echo
    wait_prearm(gcs)
    ack = command(gcs, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == M.MAV_RESULT_ACCEPTED, ack
    recv(gcs, "HEARTBEAT", 10, lambda m: m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
    ack = command(gcs, M.MAV_CMD_NAV_TAKEOFF)                     # NaN altitude: MIS_TAKEOFF_ALT
    assert ack.result == M.MAV_RESULT_ACCEPTED, ack
    pos = recv(gcs, "GLOBAL_POSITION_INT", 60, lambda m: m.relative_alt > 3500)
    recv(gcs, "EXTENDED_SYS_STATE", 10, lambda m: m.landed_state == M.MAV_LANDED_STATE_IN_AIR)
    hb = recv(gcs, "HEARTBEAT", 60, lambda m: mavutil.interpret_px4_mode(m.base_mode, m.custom_mode) == "LOITER")
    alt = recv(gcs, "GLOBAL_POSITION_INT", 10).relative_alt / 1000.0
    assert abs(alt - 4.0) < 1.0, (alt, pos)
    gcs.set_mode("LAND")
    ack = recv(gcs, "COMMAND_ACK", 10, lambda m: m.command == M.MAV_CMD_DO_SET_MODE)
    assert ack.result == M.MAV_RESULT_ACCEPTED, ack
    recv(gcs, "EXTENDED_SYS_STATE", 90, lambda m: m.landed_state == M.MAV_LANDED_STATE_ON_GROUND)
    hb = recv(gcs, "HEARTBEAT", 60, lambda m: not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
    assert hb.system_status == M.MAV_STATE_STANDBY, hb


def test_refusals_reach_the_ground_station_with_reasons(stack):
    gcs = stack.gcs
    gcs.wait_heartbeat(timeout=20)
    ack = command(gcs, M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 42, 0)
    text = recv(gcs, "STATUSTEXT", 10, lambda m: "no mode" in m.text)
    assert ack.result == M.MAV_RESULT_DENIED, (ack, text)
    ack = command(gcs, M.MAV_CMD_COMPONENT_ARM_DISARM, math.nan)
    assert ack.result == M.MAV_RESULT_DENIED, ack
    before = set_param(gcs, "MIS_TAKEOFF_ALT", 3.0).param_value
    echo = set_param(gcs, "MIS_TAKEOFF_ALT", 1e6)
    assert echo.param_value == before == 3.0, echo                # unchanged
    recv(gcs, "STATUSTEXT", 10, lambda m: "MIS_TAKEOFF_ALT" in m.text)
    ack = command(gcs, M.MAV_CMD_DO_REPOSITION)                  # param2 NaN: no CHANGE_MODE flag (PX4: UNSUPPORTED)
    text = recv(gcs, "STATUSTEXT", 10, lambda m: "reposition" in m.text)
    assert ack.result == M.MAV_RESULT_UNSUPPORTED and "param2" in text.text, (ack, text)
    ack = command(gcs, M.MAV_CMD_DO_REPOSITION, -1, 1, 0, math.nan, 95.0, 8.5)   # no such latitude
    text = recv(gcs, "STATUSTEXT", 10, lambda m: "reposition" in m.text)
    assert ack.result == M.MAV_RESULT_DENIED and "not valid" in text.text, (ack, text)
    ack = command(gcs, M.MAV_CMD_DO_SET_SERVO, 1, 1500)
    assert ack.result == M.MAV_RESULT_UNSUPPORTED, ack


def test_parameters_list_and_persist_across_a_restart(stack):
    gcs = stack.gcs
    gcs.wait_heartbeat(timeout=20)
    gcs.mav.param_request_list_send(SYSTEM_ID, 1)
    first = recv(gcs, "PARAM_VALUE", 10)
    count = first.param_count
    seen = {first.param_index: first}
    deadline = time.monotonic() + 20
    while len(seen) < count and time.monotonic() < deadline:
        m = gcs.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if m is not None:
            seen[m.param_index] = m
    assert len(seen) == count > 50, (len(seen), count)
    names = {m.param_id for m in seen.values()}
    for px4_name in ("MIS_TAKEOFF_ALT", "COM_DISARM_LAND", "NAV_DLL_ACT", "RTL_RETURN_ALT", "BAT1_CAPACITY"):
        assert px4_name in names, px4_name
    cells = next(m for m in seen.values() if m.param_id == "BAT1_N_CELLS")
    assert cells.param_type == M.MAV_PARAM_TYPE_INT32
    assert struct.unpack("<i", struct.pack("<f", cells.param_value))[0] == 3

    assert set_param(gcs, "RTL_RETURN_ALT", 42.0).param_value == 42.0
    stack.autopilot.stop()
    files = list(stack.state_dir.rglob("*.json"))
    assert files, list(stack.state_dir.rglob("*"))
    stack.start_autopilot()
    gcs.wait_heartbeat(timeout=20)
    gcs.mav.param_request_read_send(SYSTEM_ID, 1, b"RTL_RETURN_ALT", -1)
    m = recv(gcs, "PARAM_VALUE", 10, lambda m: m.param_id == "RTL_RETURN_ALT")
    assert m.param_value == 42.0, (m, files)


def test_garbage_on_both_ports_is_counted_and_the_links_keep_working(stack):
    gcs = stack.gcs
    gcs.wait_heartbeat(timeout=20)
    import random
    import socket
    rng = random.Random(7)
    enc = M.MAVLink(None, 255, 190)
    valid = enc.command_long_encode(SYSTEM_ID, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0).pack(enc)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as raw:
        for port in (stack.gcs_bind, stack.api_bind):
            for i in range(300):
                if i % 3 == 0:
                    data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 400)))
                elif i % 3 == 1:
                    data = valid[: rng.randrange(1, len(valid))]
                else:
                    broken = bytearray(valid)
                    broken[rng.randrange(len(broken))] ^= 1 + rng.randrange(255)
                    data = bytes(broken)
                raw.sendto(data, ("127.0.0.1", port))
    status = recv(gcs, "SYS_STATUS", 20, lambda m: m.errors_comm > 100)
    ack = command(gcs, M.MAV_CMD_REQUEST_MESSAGE, 148)
    assert ack.result == M.MAV_RESULT_ACCEPTED, (ack, status)
    av = recv(gcs, "AUTOPILOT_VERSION", 10)
    assert av.capabilities & M.MAV_PROTOCOL_CAPABILITY_MAVLINK2, av
    assert stack.autopilot.proc.poll() is None, "\n".join(stack.autopilot.lines[-20:])


def test_mavsdk_on_the_api_link(stack):
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.action.action import Action
    from mavsdk.plugins.info.info import Info
    from mavsdk.plugins.telemetry.telemetry import Telemetry

    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        sdk.add_any_connection(f"udpin://127.0.0.1:{stack.api_remote}")
        system = sdk.first_autopilot(20.0)
        assert system is not None, "MAVSDK found no autopilot on the API link within 20 s"
        info, telem, action = Info(system), Telemetry(system), Action(system)
        assert info.get_version().flight_sw_minor == 14
        deadline = time.monotonic() + PREARM_TIMEOUT_S
        health = telem.health()
        while not (health.is_armable and health.is_home_position_ok) and time.monotonic() < deadline:
            time.sleep(0.2)
            health = telem.health()
        assert health.is_armable and health.is_home_position_ok and health.is_global_position_ok, health
        home = telem.home()
        assert abs(home.latitude_deg - 47.397742) < 1e-3, home     # sitl's default home (PX4 SITL's)
        action.arm()
        deadline = time.monotonic() + 10
        while not telem.armed() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert telem.armed()
        action.disarm()
        deadline = time.monotonic() + 10
        while telem.armed() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not telem.armed()
    finally:
        sdk.destroy()
