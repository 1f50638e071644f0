"""The simulator's side of the HIL link, scripted one message at a time, for tests of
`autopilot run` on loopback UDP without a physics daemon."""
from __future__ import annotations

import socket
import struct
import time

from pymavlink.dialects.v20 import common as mavlink

REPLY_TIMEOUT_S = 5.0     # wall; the first replies may wait for numba compilation in the child
IMU_FIELDS_UPDATED = 0x3F  # HIL_SENSOR fields_updated: xacc..zgyro (MAVLink HIL_SENSOR_UPDATED_FLAGS bits 0-5)


class ScriptedSim:
    """The simulator's side of the HIL link, one message at a time."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.peer = None
        self.mav = mavlink.MAVLink(None, 1, 51)
        self.parser = mavlink.MAVLink(None)
        self.parser.robust_parsing = True

    def recv(self, timeout_s: float):
        """Messages of one datagram (or [] on timeout)."""
        self.sock.settimeout(timeout_s)
        try:
            data, addr = self.sock.recvfrom(65536)
        except socket.timeout:
            return []
        self.peer = addr
        return self.parser.parse_buffer(data) or []

    def wait_for(self, msg_type: str, timeout_s: float):
        deadline = time.monotonic() + timeout_s
        seen = []
        while time.monotonic() < deadline:
            for msg in self.recv(max(0.01, deadline - time.monotonic())):
                seen.append(msg.get_type())
                if msg.get_type() == msg_type:
                    return msg
        raise AssertionError(f"no {msg_type} within {timeout_s} s; saw {seen}")

    def send(self, data: bytes) -> None:
        self.sock.sendto(data, self.peer)

    def step(self, t_us: int, *messages: bytes):
        """Send one step's messages (the HIL_SENSOR of t_us first) and return the autopilot's
        HIL_ACTUATOR_CONTROLS for it; AssertionError if none comes within REPLY_TIMEOUT_S."""
        for data in messages:
            self.send(data)
        deadline = time.monotonic() + REPLY_TIMEOUT_S
        while time.monotonic() < deadline:
            for msg in self.recv(deadline - time.monotonic()):
                if msg.get_type() == "HIL_ACTUATOR_CONTROLS" and msg.time_usec == t_us:
                    return msg
        raise AssertionError(f"no HIL_ACTUATOR_CONTROLS for the HIL_SENSOR of t={t_us} within {REPLY_TIMEOUT_S} s")

    def sensor(self, t_us: int) -> bytes:
        # at rest, level, heading north: accel -g on z (FRD), Zurich-like field, sea-level-ish pressure
        return self.mav.hil_sensor_encode(t_us, 0.0, 0.0, -9.80665, 0.0, 0.0, 0.0, 0.21, 0.0, 0.42,
                                          955.0, 0.0, 488.0, 20.0, 0x1FFF, 0).pack(self.mav)

    def gps(self, t_us: int) -> bytes:
        return self.mav.hil_gps_encode(t_us, 3, 473977420, 85455940, 488000, 50, 80, 0, 0, 0, 0,
                                       65535, 12).pack(self.mav)

    def close(self) -> None:
        self.sock.close()

    def sensor_imu_only(self, t_us: int) -> bytes:
        """HIL_SENSOR with accelerometer and gyro only (fields_updated bits 0-5), at rest, level:
        what the PX4 bridges of several Python simulators send."""
        return self.mav.hil_sensor_encode(t_us, 0.0, 0.0, -9.80665, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                                          0.0, 0.0, 0.0, 0.0, IMU_FIELDS_UPDATED, 0).pack(self.mav)

    def ground_truth(self, t_us: int, up_m: float = 0.0) -> bytes:
        """HIL_STATE_QUATERNION at rest, level, heading north, up_m above home (PX4's SITL home)."""
        return self.mav.hil_state_quaternion_encode(
            t_us, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, 473977420, 85455940, int((488.0 + up_m) * 1000),
            0, 0, 0, 0, 0, 0, 0, -1000).pack(self.mav)


class ScriptedGcs:
    """A ground station on the autopilot's GCS remote port (pymavlink): service() takes what arrived,
    command() sends a COMMAND_LONG, heartbeat() a GCS HEARTBEAT; the latest of each message type
    is in latest."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.mav = mavlink.MAVLink(None, 255, 190)
        self.parser = mavlink.MAVLink(None)
        self.parser.robust_parsing = True
        self.peer = None
        self.heartbeat = None
        self.acks: dict[int, int] = {}
        self.texts: list[str] = []
        self.latest: dict[str, object] = {}

    def service(self) -> None:
        while True:
            try:
                data, self.peer = self.sock.recvfrom(65536)
            except BlockingIOError:
                return
            for msg in self.parser.parse_buffer(data) or []:
                kind = msg.get_type()
                self.latest[kind] = msg
                if kind == "HEARTBEAT":
                    self.heartbeat = msg
                elif kind == "COMMAND_ACK":
                    self.acks[msg.command] = msg.result
                elif kind == "STATUSTEXT":
                    self.texts.append(msg.text)

    def command(self, command: int, *params: float) -> None:
        self.acks.pop(command, None)
        p = list(params) + [0.0] * (7 - len(params))
        self.sock.sendto(self.mav.command_long_encode(1, 1, command, 0, *p).pack(self.mav), self.peer)

    def send_heartbeat(self) -> None:
        self.sock.sendto(self.mav.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                                   0, 0, 0).pack(self.mav), self.peer)

    def set_int_param(self, name: str, value: int) -> None:
        """PARAM_SET of an INT32 parameter, its bits carried in the float field (PX4's encoding)."""
        bits = struct.unpack("<f", struct.pack("<i", int(value)))[0]
        self.sock.sendto(self.mav.param_set_encode(1, 1, name.encode(), bits,
                                                   mavlink.MAV_PARAM_TYPE_INT32).pack(self.mav), self.peer)

    def close(self) -> None:
        self.sock.close()
