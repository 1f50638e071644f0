"""pymavlink's mavutil, unchanged, against the interface (fake app, real sockets, a poll thread)."""
import threading
import time

import pytest
from pymavlink import mavutil

from autopilot.mavlink.endpoints import EndpointConfig
from autopilot.mavlink.interface import MavlinkInterface
from mavlink_fake_app import DT_US, FakeApp

TIMEOUT_S = 10.0


class Running:
    """The interface polled at 250 Hz of wall time (sim time = wall time here) in a thread."""

    def __init__(self, tmp_path):
        self.app = FakeApp(tmp_path / "params.json")
        self.gcs = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255, source_component=190)
        gcs_port = self.gcs.port.getsockname()[1]
        cfg = EndpointConfig("gcs", "127.0.0.1", 0, "127.0.0.1", gcs_port)
        self.iface = MavlinkInterface(self.app, (cfg,), system_id=3)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.stop.is_set():
            self.app.t_us += DT_US
            self.iface.poll(self.app.t_us)
            time.sleep(DT_US / 1e6)

    def close(self):
        self.stop.set()
        self.thread.join(timeout=5)
        self.iface.close()
        self.gcs.close()


@pytest.fixture
def running(tmp_path):
    r = Running(tmp_path)
    yield r
    r.close()


def wait_ack(conn, command):
    deadline = time.monotonic() + TIMEOUT_S
    while time.monotonic() < deadline:
        m = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
        if m is not None and m.command == command:
            return m
    raise AssertionError(f"no COMMAND_ACK for {command} within {TIMEOUT_S} s")


def test_mavutil_sees_a_px4_vehicle_and_drives_it(running):
    gcs = running.gcs
    hb = gcs.wait_heartbeat(timeout=TIMEOUT_S)
    assert hb is not None and gcs.target_system == 3 and hb.get_srcComponent() == 1, hb
    assert gcs.flightmode == "LOITER", gcs.flightmode
    assert gcs.mode_mapping() is mavutil.px4_map
    gcs.set_mode("RTL")                                  # pymavlink's PX4 path: DO_SET_MODE
    ack = wait_ack(gcs, mavutil.mavlink.MAV_CMD_DO_SET_MODE)
    assert ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED, ack
    gcs.arducopter_arm()
    ack = wait_ack(gcs, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM)
    assert ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED, ack
    deadline = time.monotonic() + TIMEOUT_S
    while not gcs.motors_armed() and time.monotonic() < deadline:
        gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
    assert gcs.motors_armed() and gcs.flightmode == "RTL", gcs.flightmode


def test_mavutil_param_fetch_all_and_set(running):
    gcs = running.gcs
    gcs.wait_heartbeat(timeout=TIMEOUT_S)
    gcs.param_fetch_all()
    count = running.app.params.count
    deadline = time.monotonic() + TIMEOUT_S
    seen = set()
    while len(seen) < count and time.monotonic() < deadline:
        m = gcs.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if m is not None:
            seen.add(m.param_index)
    assert len(seen) == count, (len(seen), count)
    assert set(gcs.params) == set(running.app.params.names())
    gcs.param_set_send("MIS_TAKEOFF_ALT", 7.5)          # mavutil's default type is REAL32
    deadline = time.monotonic() + TIMEOUT_S
    while time.monotonic() < deadline:
        m = gcs.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if m is not None and m.param_id == "MIS_TAKEOFF_ALT":
            break
    assert m is not None and m.param_value == 7.5, m
    assert running.app.params.get("MIS_TAKEOFF_ALT") == 7.5
