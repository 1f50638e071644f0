"""The autopilot's end of PX4's HIL link toward the simulator: UDP or TCP client, MAVLink framing.

Roles, as with PX4 and its simulators: the simulator listens (UDP or TCP, 127.0.0.1:4560+i) and
the autopilot speaks first. Over UDP the socket is connected to the simulator's address, so only
its datagrams are read. Over TCP the autopilot connects as a client (as PX4 does toward jMAVSim
and Gazebo), retrying every RECONNECT_PERIOD_S with one clear log line until the simulator
accepts, and again after the simulator closes the connection.

Bad input never raises out of this module: corrupt frames and messages the autopilot does not
use are counted (`counters`) and logged at most once per category every LOG_INTERVAL_S.
"""
from __future__ import annotations

import logging
import os
import select
import socket
import time
from dataclasses import dataclass
from typing import Callable

from pymavlink.dialects.v20 import common as mavlink

from autopilot.hil.frames import (
    SensorFrame, decode_hil_gps, decode_hil_sensor, decode_hil_state_quaternion, frame_message_id,
)

from contract.busy_poll import AUTOPILOT_DEFAULT_US
from contract.rate_limited_log import RateLimitedLog

log = logging.getLogger("autopilot.hil_link")  # the name log lines have always carried

RECONNECT_PERIOD_S = 0.5         # TCP connect retry period, wall time (PX4 retries every 500 us; we are gentler)
MAX_TCP_BACKLOG_BYTES = 1 << 20  # output queued for a simulator that stopped reading; beyond it, drop
_RECV_BYTES = 65536
_MAX_CHUNKS_PER_RECEIVE = 64     # bound one drain so a flood cannot starve the loop
_HEADER_LEN_V1 = 6

ID_HIL_SENSOR = mavlink.MAVLINK_MSG_ID_HIL_SENSOR
ID_HIL_GPS = mavlink.MAVLINK_MSG_ID_HIL_GPS
ID_HIL_STATE_QUATERNION = mavlink.MAVLINK_MSG_ID_HIL_STATE_QUATERNION
_ID_BAD_DATA = mavlink.MAVLINK_MSG_ID_BAD_DATA
_ID_UNKNOWN = mavlink.MAVLINK_MSG_ID_UNKNOWN


class HilAddressError(ValueError):
    """A --hil address that cannot be used; the message says why."""


@dataclass(frozen=True)
class HilAddress:
    kind: str     # "udp" or "tcp"
    host: str
    port: int

    def __str__(self) -> str:
        return f"{self.kind}:{self.host}:{self.port}"


def parse_hil_address(text: str) -> HilAddress:
    """'udp:127.0.0.1:4560' or 'tcp:127.0.0.1:4560' (host and port required)."""
    parts = str(text).split(":")
    if len(parts) != 3 or parts[0] not in ("udp", "tcp") or not parts[1]:
        raise HilAddressError(f"HIL address {text!r} must look like udp:HOST:PORT or tcp:HOST:PORT")
    try:
        port = int(parts[2])
    except ValueError:
        raise HilAddressError(f"HIL address {text!r}: port {parts[2]!r} is not a number") from None
    if not 0 < port < 65536:
        raise HilAddressError(f"HIL address {text!r}: port {port} is outside 1..65535")
    try:
        socket.inet_aton(parts[1])
    except OSError:
        raise HilAddressError(f"HIL address {text!r}: host {parts[1]!r} is not an IPv4 address") from None
    return HilAddress(parts[0], parts[1], port)


class HilCounters:
    __slots__ = ("bad_frame", "unknown_message", "unhandled_message", "send_error", "unreachable",
                 "disconnects", "connect_attempts")

    def __init__(self) -> None:
        for name in self.__slots__:
            setattr(self, name, 0)

    def as_dict(self) -> dict[str, int]:
        return {name: getattr(self, name) for name in self.__slots__}


def _new_parser() -> mavlink.MAVLink:
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True   # bad bytes come back as MAVLink_bad_data instead of raising
    return parser


class HilLink:
    """Client side of the HIL link. receive(timeout, on_message) hands each message of the
    simulator to on_message(msg_id, msg): HIL_SENSOR as the link's one reused SensorFrame,
    HIL_GPS / HIL_STATE_QUATERNION as objects with pymavlink's attribute names, anything else as
    the pymavlink message. A UDP datagram with one well-formed HIL frame is decoded directly
    (autopilot/hil/frames.py); everything else goes through pymavlink."""

    def __init__(self, address: HilAddress, clock: Callable[[], float] = time.monotonic,
                 busy_poll_s: float = AUTOPILOT_DEFAULT_US * 1e-6) -> None:
        self.address = address
        self.busy_poll_s = busy_poll_s   # wall s of non-blocking polling before receive() blocks
        self.counters = HilCounters()
        self._clock = clock
        self._limited = RateLimitedLog(log, clock=clock)
        self._sock: socket.socket | None = None
        self._connected = False
        self._next_connect_s = 0.0
        self._waiting_logged = False
        self._parser = _new_parser()
        self.sensor_frame = SensorFrame()  # HIL_SENSOR as delivered (reused, valid during on_message)
        self.fast_frames = 0             # datagrams decoded directly (without pymavlink)
        self._wait_list: list = []
        self._out = bytearray()          # TCP bytes not yet taken by the socket
        if address.kind == "udp":
            self._open_udp()

    # ------------------------------------------------------------------ state
    @property
    def is_tcp(self) -> bool:
        return self.address.kind == "tcp"

    @property
    def connected(self) -> bool:
        """UDP: always (datagrams may go unanswered); TCP: a connection is established."""
        return self._connected

    # ------------------------------------------------------------------ connection
    def _open_udp(self) -> None:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.bind(("127.0.0.1" if self.address.host.startswith("127.") else "0.0.0.0", 0))
            sock.connect((self.address.host, self.address.port))
        except OSError as exc:
            sock.close()
            raise HilAddressError(f"cannot open the HIL link {self.address}: {exc.strerror or exc}") from None
        sock.setblocking(False)
        self._sock = sock
        self._wait_list = [sock]
        self._connected = True

    def maintain(self) -> bool:
        """TCP: try to (re)connect when due; returns whether the link is usable."""
        if self._connected or not self.is_tcp:
            return self._connected
        now = self._clock()
        if now < self._next_connect_s:
            return False
        self._next_connect_s = now + RECONNECT_PERIOD_S
        self.counters.connect_attempts += 1
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.settimeout(RECONNECT_PERIOD_S)
        try:
            sock.connect((self.address.host, self.address.port))
        except OSError as exc:
            sock.close()
            if not self._waiting_logged:
                self._waiting_logged = True
                log.warning("waiting for the simulator at %s (%s); retrying every %.1f s",
                            self.address, exc.strerror or exc, RECONNECT_PERIOD_S)
            return False
        sock.setblocking(False)
        self._sock = sock
        self._wait_list = [sock]
        self._parser = _new_parser()
        self._out.clear()
        self._connected = True
        self._waiting_logged = False
        log.info("connected to the simulator at %s", self.address)
        return True

    def _drop_tcp(self, why: str) -> None:
        if self._sock is not None:
            self._sock.close()
        self._sock = None
        self._wait_list = []
        self._out.clear()
        self._connected = False
        self.counters.disconnects += 1
        self._next_connect_s = self._clock() + RECONNECT_PERIOD_S
        log.warning("simulator connection %s closed (%s); reconnecting", self.address, why)

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
        self._sock = None
        self._connected = False

    # ------------------------------------------------------------------ I/O
    def send(self, data: bytes) -> bool:
        sock = self._sock
        if sock is None:
            return False
        if self.is_tcp:
            return self._send_tcp(sock, data)
        try:
            sock.send(data)
            return True
        except ConnectionRefusedError:
            self.counters.unreachable += 1     # UDP: nobody listens on the simulator port (yet)
        except OSError:
            self.counters.send_error += 1
        return False

    def _send_tcp(self, sock: socket.socket, data: bytes) -> bool:
        """Stream send; what the socket does not take now waits in a bounded backlog."""
        out = self._out
        if out:
            if len(out) + len(data) > MAX_TCP_BACKLOG_BYTES:
                self.counters.send_error += 1   # the simulator stopped reading: drop, keep framing intact
                return False
            out += data
            data = bytes(out)
            out.clear()
        try:
            sent = sock.send(data)
        except (BlockingIOError, InterruptedError):
            sent = 0
        except OSError as exc:
            self.counters.send_error += 1
            self._drop_tcp(exc.strerror or str(exc))
            return False
        if sent < len(data):
            out += data[sent:]
        return True

    def receive(self, timeout_s: float, on_message) -> int:
        """Hand the messages that arrived to on_message(msg_id, msg); busy-polls busy_poll_s, then
        blocks up to timeout_s for the first. Returns how many were handed over."""
        n = self._drain(on_message)
        if n or timeout_s <= 0.0 or self._sock is None:
            return n
        busy_s = self.busy_poll_s
        busy_end = time.perf_counter() + min(busy_s, timeout_s)
        while time.perf_counter() < busy_end:
            n = self._drain(on_message)
            if n or self._sock is None:
                return n
            os.sched_yield()   # on a shared core, let the simulator run instead of spinning against it
        remaining = timeout_s - busy_s
        if remaining > 0.0 and self._sock is not None:
            try:
                select.select(self._wait_list, [], [], remaining)
            except (OSError, ValueError):
                return 0
            return self._drain(on_message)
        return 0

    def _drain(self, on_message) -> int:
        sock = self._sock
        if sock is None:
            return 0
        if self._out:
            self._send_tcp(sock, b"")
            sock = self._sock
            if sock is None:
                return 0
        out: list = []
        count = 0
        udp = not self.is_tcp
        for _ in range(_MAX_CHUNKS_PER_RECEIVE):
            try:
                data = sock.recv(_RECV_BYTES)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionRefusedError:
                self.counters.unreachable += 1   # ICMP port unreachable for an earlier datagram
                continue
            except OSError as exc:
                if self.is_tcp:
                    self._drop_tcp(exc.strerror or str(exc))
                break
            if not data:
                if self.is_tcp:
                    self._drop_tcp("closed by the simulator")
                break
            if udp and self._deliver_fast(data, on_message):
                count += 1
                continue
            self._parse(data, out)
            for msg in out:
                msg_id = msg.get_msgId()
                if msg_id == ID_HIL_SENSOR:
                    self.sensor_frame.fill_from_message(msg)
                    msg = self.sensor_frame
                on_message(msg_id, msg)
            count += len(out)
            out.clear()
        return count

    def _deliver_fast(self, data: bytes, on_message) -> bool:
        """One well-formed HIL frame decoded directly; False: leave the datagram to pymavlink."""
        msg_id = frame_message_id(data)
        if msg_id == ID_HIL_SENSOR:
            if not decode_hil_sensor(data, self.sensor_frame):
                return False
            msg = self.sensor_frame
        elif msg_id == ID_HIL_GPS:
            msg = decode_hil_gps(data)
        elif msg_id == ID_HIL_STATE_QUATERNION:
            msg = decode_hil_state_quaternion(data)
        else:
            return False
        if msg is None:
            return False
        self.fast_frames += 1
        on_message(msg_id, msg)
        return True

    def _parse(self, data: bytes, out: list) -> None:
        parser = self._parser
        try:
            msgs = parser.parse_buffer(data)
        except Exception as exc:  # pymavlink raises assorted errors on hostile input
            self.counters.bad_frame += 1
            self._limited.warning("bad_frame", "undecodable HIL input from %s: %s", self.address, exc)
            self._parser = _new_parser()
            return
        if not self.is_tcp:
            # each datagram stands alone: forget a partial frame
            parser.buf = bytearray()
            parser.buf_index = 0
            parser.expected_length = _HEADER_LEN_V1 + 2
        if not msgs:
            return
        for msg in msgs:
            msg_id = msg.get_msgId()
            if msg_id == _ID_BAD_DATA:
                self.counters.bad_frame += 1
                self._limited.warning("bad_frame", "bad MAVLink frame from %s: %s", self.address, msg.reason)
            elif msg_id == _ID_UNKNOWN:
                self.counters.unknown_message += 1
                self._limited.warning("unknown_message", "unknown MAVLink message from %s", self.address)
            else:
                out.append(msg)

