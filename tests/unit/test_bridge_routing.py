"""fleet.bridge with a stand-in Zenoh session and a real loopback ground-station socket:
routing by target system, broadcasts, learning, and every kind of bad input counted."""
from __future__ import annotations

import socket
from dataclasses import dataclass

import pytest
from pymavlink.dialects.v20 import common as mavlink

from fleet.bridge import MavlinkBridge, frame_system_id, parse_address


@dataclass
class Sample:
    key_expr: str
    data: bytes

    @property
    def payload(self):
        return self

    def to_bytes(self) -> bytes:
        return self.data


class Publisher:
    def __init__(self, key: str, fail: bool = False) -> None:
        self.key, self.fail, self.puts = key, fail, []

    def put(self, data: bytes) -> None:
        if self.fail:
            raise RuntimeError("session closed")
        self.puts.append(bytes(data))

    def undeclare(self) -> None:
        pass


class Session:
    def __init__(self, failing_puts: bool = False) -> None:
        self.callbacks, self.publishers, self.failing_puts = {}, {}, failing_puts

    def declare_subscriber(self, key, callback):
        self.callbacks[key] = callback
        return Publisher(key)

    def declare_publisher(self, key):
        pub = self.publishers[key] = Publisher(key, self.failing_puts)
        return pub


def _frame(msg, sysid: int) -> bytes:
    return msg.pack(mavlink.MAVLink(None, sysid, 1))


def _heartbeat(sysid: int) -> bytes:
    enc = mavlink.MAVLink(None, sysid, 1)
    return _frame(enc.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, 0, 0, 0), sysid)


@pytest.fixture
def gcs_socket():
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(2.0)
    yield sock
    sock.close()


def _bridge(session, gcs_socket) -> MavlinkBridge:
    return MavlinkBridge(session, gcs_socket.getsockname(), ("127.0.0.1", 0))


def _gcs_frame(gcs_msg) -> bytes:
    return gcs_msg.pack(mavlink.MAVLink(None, 255, 190))


def test_frame_system_id_of_both_versions_and_of_garbage():
    assert frame_system_id(_heartbeat(7)) == 7
    from pymavlink.dialects.v10 import common as mavlink1

    v1 = mavlink1.MAVLink(None, 9, 1)
    frame_v1 = v1.heartbeat_encode(mavlink1.MAV_TYPE_QUADROTOR, mavlink1.MAV_AUTOPILOT_PX4, 0, 0, 0).pack(v1)
    assert frame_v1[0] == 0xFE and frame_system_id(frame_v1) == 9, frame_v1[:6]
    assert frame_system_id(b"\x00" * 20) is None and frame_system_id(b"\xfd\x01") is None
    assert parse_address("127.0.0.1:14550") == ("127.0.0.1", 14550)
    for bad in ("14550", "host:port", "127.0.0.1:70000"):
        with pytest.raises(ValueError):
            parse_address(bad)


def test_vehicle_frames_reach_the_gcs_and_gcs_frames_are_routed_by_target(gcs_socket):
    session = Session()
    bridge = _bridge(session, gcs_socket)
    try:
        on_frame = session.callbacks["mavlink/*/out"]
        on_frame(Sample("mavlink/3/out", _heartbeat(4)))
        on_frame(Sample("mavlink/5/out", _heartbeat(6)))
        got = {frame_system_id(gcs_socket.recvfrom(2048)[0]) for _ in range(2)}
        assert got == {4, 6}, f"system ids received by the GCS: {got}"
        assert bridge.counters.vehicles == {4: 3, 6: 5}, bridge.counters
        gcs = mavlink.MAVLink(None, 255, 190)
        to_4 = _gcs_frame(gcs.command_long_encode(4, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
        to_9 = _gcs_frame(gcs.command_long_encode(9, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
        broadcast = _gcs_frame(gcs.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0))
        bad_crc = bytearray(to_4)
        bad_crc[-1] ^= 0xFF
        for datagram in (to_4, to_9, broadcast, b"not mavlink at all", bytes(bad_crc)):
            gcs_socket.sendto(datagram, bridge.local_address)
            bridge.serve_once()
        to_3, to_5 = session.publishers["mavlink/3/in"].puts, session.publishers["mavlink/5/in"].puts
        assert to_3 == [to_4, broadcast] and to_5 == [broadcast], (len(to_3), len(to_5))
        c = bridge.counters
        assert (c.unknown_target, c.bad_datagrams, c.to_vehicle_frames) == (1, 2, 3), c
    finally:
        bridge.close()


def test_garbage_from_the_network_side_is_counted_and_not_forwarded(gcs_socket):
    session = Session()
    bridge = _bridge(session, gcs_socket)
    try:
        on_frame = session.callbacks["mavlink/*/out"]
        for key, data in (("mavlink/3/out", b"\x01\x02"), ("mavlink/x/out", _heartbeat(4)),
                          ("autopilot/3/status", _heartbeat(4)), ("mavlink/3/out", b"")):
            on_frame(Sample(key, data))
        gcs_socket.settimeout(0.2)
        with pytest.raises(socket.timeout):
            gcs_socket.recvfrom(2048)
        assert bridge.counters.bad_vehicle_frames == 4 and bridge.counters.vehicles == {}, bridge.counters
    finally:
        bridge.close()


def test_a_zenoh_put_that_fails_is_counted_never_raised(gcs_socket):
    session = Session(failing_puts=True)
    bridge = _bridge(session, gcs_socket)
    try:
        session.callbacks["mavlink/*/out"](Sample("mavlink/0/out", _heartbeat(1)))
        gcs = mavlink.MAVLink(None, 255, 190)
        gcs_socket.sendto(_gcs_frame(gcs.heartbeat_encode(mavlink.MAV_TYPE_GCS, 0, 0, 0, 0)), bridge.local_address)
        bridge.serve_once()
        assert (bridge.counters.put_errors, bridge.counters.to_vehicle_frames) == (1, 0), bridge.counters
    finally:
        bridge.close()
