"""An in-memory HIL transport: the simulation loop without sockets, for benchmarks and tests.

    transport = MemoryTransport(reply)     # reply(time_usec) -> HIL_ACTUATOR_CONTROLS frame
    link = HilLink(transport, LinkCounters(), packer)

It behaves as a PX4-style autopilot would from the loop's point of view: a HEARTBEAT on the first
receive, then, after each HIL_SENSOR sent, the frame `reply(time_usec)` of that HIL_SENSOR on the
next receive. Everything the simulator sends is kept (`sent`, one bytes object per message)
unless `keep_sent=False`. Same interface as UdpTransport (sitl/hil_link.py).
"""

from __future__ import annotations

import struct
from typing import Callable

from pymavlink.dialects.v20 import common as mavlink

from contract.mavlink_framing import CHECKSUM_LEN, HEADER_LEN, V2_MARKER

PEER_ADDRESS = ("memory", 1)      # the source address the frames appear to come from
_SENSOR_MSG_ID = mavlink.MAVLINK_MSG_ID_HIL_SENSOR
_TIME_USEC = struct.Struct("<Q")  # HIL_SENSOR.time_usec, first in wire order


def actuator_frame(controls16, armed: bool, lockstep: bool = True, time_usec: int = 0) -> bytes:
    """One MAVLink 2 HIL_ACTUATOR_CONTROLS frame from system 1, component 1."""
    mav = mavlink.MAVLink(None, 1, mavlink.MAV_COMP_ID_AUTOPILOT1)
    mode = mavlink.MAV_MODE_FLAG_HIL_ENABLED | (mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
    flags = mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP if lockstep else 0
    return mavlink.MAVLink_hil_actuator_controls_message(
        time_usec, [float(u) for u in controls16], mode, flags).pack(mav)


def heartbeat_frame() -> bytes:
    """A PX4 quadrotor's HEARTBEAT, system 1, component 1."""
    mav = mavlink.MAVLink(None, 1, mavlink.MAV_COMP_ID_AUTOPILOT1)
    return mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, 0, 0,
        mavlink.MAV_STATE_STANDBY, 3).pack(mav)


def sensor_time_us(frame: bytes) -> int | None:
    """time_usec of a MAVLink 2 HIL_SENSOR frame, None for any other frame."""
    if len(frame) < HEADER_LEN + CHECKSUM_LEN + _TIME_USEC.size or frame[0] != V2_MARKER:
        return None
    if frame[7] | (frame[8] << 8) | (frame[9] << 16) != _SENSOR_MSG_ID:
        return None
    return _TIME_USEC.unpack_from(frame, HEADER_LEN)[0]


class MemoryTransport:
    """A HIL transport whose autopilot answers every HIL_SENSOR at once (see the module doc)."""

    kind = "memory"
    is_stream = False
    local_address = ("memory", 0)

    def __init__(self, reply: Callable[[int], bytes], keep_sent: bool = True):
        self._reply = reply
        self._heartbeat = heartbeat_frame()
        self._greeted = False
        self._pending_us: int | None = None
        self._keep_sent = keep_sent
        self.sent: list[bytes] = []
        self.sent_count = 0
        self.peer = None
        self.on_closed = None

    def describe(self, source) -> str:
        return "memory" if source else "none"

    def receive(self, on_chunk: Callable[[bytes, object], None], timeout_s: float) -> int:
        if not self._greeted:
            self._greeted = True
            on_chunk(self._heartbeat, PEER_ADDRESS)
            return 1
        if self._pending_us is not None:
            t_us, self._pending_us = self._pending_us, None
            on_chunk(self._reply(t_us), PEER_ADDRESS)
            return 1
        return 0

    def send(self, data: bytes) -> bool:
        self.sent_count += 1
        if self._keep_sent:
            self.sent.append(bytes(data))
        t_us = sensor_time_us(data)
        if t_us is not None:
            self._pending_us = t_us
        return True

    def set_peer(self, source) -> None:
        self.peer = source

    def close(self) -> None:
        pass
