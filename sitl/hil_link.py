"""The simulator's end of PX4's HIL link: UDP or TCP transport, MAVLink framing, peer locking and
bad-input accounting.

Roles, as with PX4's own simulators: the simulator listens on 127.0.0.1:4560+instance and the
autopilot speaks first. Over UDP the first HEARTBEAT names the peer address; over TCP
(`--tcp`, like jMAVSim and Gazebo) the autopilot connects as a client and its first HEARTBEAT
on that connection makes it the peer. From then on only the peer's messages are acted upon.

Peer rules:
- Traffic from any other address (a second autopilot on the same port) is counted as
  `foreign_peer` and dropped unparsed.
- Once the peer has been silent for `PEER_SILENT_TAKEOVER_S` (in lockstep: the simulation is
  paused), a HEARTBEAT from a new address takes over the link; so does any HEARTBEAT after a TCP
  peer disconnected.

Bad input never raises out of this module: corrupted or truncated frames, random bytes,
unknown message ids and messages the simulator does not use are counted per category and
logged at most once per category every `LOG_INTERVAL_S`.
"""

from __future__ import annotations

import logging
import math
import os
import select
import socket
import time
from typing import Callable

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from contract.busy_poll import SIM_DEFAULT_US
from contract.mavlink_framing import (CRC_EXTRA_BYTES, HIL_ACTUATOR_WIRE, ID_HIL_ACTUATOR_CONTROLS, crc_ok,
                                 frame_message_id, full_payload)
from contract.rate_limited_log import RateLimitedLog

log = logging.getLogger("sitl.hil_link")

PEER_SILENT_TAKEOVER_S = 1.0      # wall time of peer silence after which another address may take over
MAX_TCP_CONNECTIONS = 4           # open connections (peer + candidates); more are refused
MAX_TCP_BACKLOG_BYTES = 1 << 20   # output queued for a TCP peer that stopped reading; beyond it, drop
_RECV_BYTES = 65536
_MAX_CHUNKS_PER_RECEIVE = 256     # bound one drain so a flood cannot starve the loop

_ID_HEARTBEAT = mavlink.MAVLINK_MSG_ID_HEARTBEAT
_ID_ACTUATORS = mavlink.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS
_ID_COMMAND_LONG = mavlink.MAVLINK_MSG_ID_COMMAND_LONG
_ID_BAD_DATA = mavlink.MAVLINK_MSG_ID_BAD_DATA
_ID_UNKNOWN = mavlink.MAVLINK_MSG_ID_UNKNOWN
_HEADER_LEN_V1 = 6

# Fast path for the one message that arrives every step: a datagram holding exactly one unsigned
# MAVLink 2 HIL_ACTUATOR_CONTROLS frame is checked and unpacked here directly (about 2 us instead
# of pymavlink's ~7 us generic decode) with the layouts of contract/mavlink_framing.py; anything else
# goes through pymavlink.
_ACTUATORS_CRC_EXTRA = CRC_EXTRA_BYTES[ID_HIL_ACTUATOR_CONTROLS]


class LinkError(Exception):
    """The link cannot be opened (port in use, bad address); the message says which and why."""


COUNTER_NAMES = (
    "bad_frame",            # CRC, prefix, length or header errors (MAVLink_bad_data)
    "truncated",            # bytes left at the end of a datagram: an incomplete frame
    "unknown_message",      # valid frame, message id not in the common dialect
    "unhandled_message",    # valid common message the simulator does not use
    "foreign_peer",         # datagrams or connections from an address that is not the peer
    "actuator_invalid",     # NaN / inf / out-of-range actuator values clamped (ActuatorMap)
    "unsupported_command",  # COMMAND_LONG the simulator does not implement (answered)
    "send_error",           # outgoing messages the OS refused or the TCP backlog dropped
    "peer_unreachable",     # ICMP port unreachable from the peer (autopilot process gone)
    "peer_takeover",        # a new autopilot address took over a silent link
    "pause",                # lockstep pauses on a silent autopilot
)


class LinkCounters:
    """Per-category counters of bad input and link events (names in COUNTER_NAMES)."""

    __slots__ = COUNTER_NAMES

    def __init__(self):
        for name in COUNTER_NAMES:
            setattr(self, name, 0)

    def as_dict(self) -> dict[str, int]:
        return {name: getattr(self, name) for name in COUNTER_NAMES}

    def summary(self) -> str:
        return " ".join(f"{name}={getattr(self, name)}" for name in COUNTER_NAMES)


def _wait_readable(socks: list, timeout_s: float) -> bool:
    """Block until one of `socks` is readable or `timeout_s` passes (microsecond resolution)."""
    try:
        readable, _, _ = select.select(socks, [], [], max(0.0, timeout_s))
    except (OSError, ValueError):
        return False
    return bool(readable)


class UdpTransport:
    """One UDP socket bound to host:port; the peer is an (ip, port) pair."""

    kind = "udp"
    is_stream = False

    def __init__(self, host: str, port: int, counters: LinkCounters):
        self._counters = counters
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.bind((host, port))
        except OSError as exc:
            self._sock.close()
            raise LinkError(f"cannot listen on UDP {host}:{port}: {exc.strerror or exc}") from None
        self._sock.setblocking(False)
        self._wait_list = [self._sock]
        # readiness check without a failing recvfrom (poll(0): 0.3 us; an empty recvfrom raises
        # BlockingIOError, 0.9 us), for the drain of every step and the busy polling
        self._poller = select.poll()
        self._poller.register(self._sock, select.POLLIN)
        self.peer: tuple | None = None
        self.on_closed: Callable[[object], None] | None = None   # unused for datagrams

    @property
    def local_address(self) -> tuple[str, int]:
        return self._sock.getsockname()

    def describe(self, source) -> str:
        return f"{source[0]}:{source[1]}" if source else "none"

    def receive(self, on_chunk: Callable[[bytes, object], None], timeout_s: float) -> int:
        """Deliver pending datagrams to on_chunk(data, address); wait up to timeout_s for the first."""
        recvfrom = self._sock.recvfrom
        ready = self._poller.poll
        count = 0
        while count < _MAX_CHUNKS_PER_RECEIVE:
            if not ready(0):
                if count or timeout_s <= 0.0 or not _wait_readable(self._wait_list, timeout_s):
                    return count
                timeout_s = 0.0
            try:
                data, address = recvfrom(_RECV_BYTES)
            except BlockingIOError:   # readable, yet nothing to read (e.g. a dropped datagram)
                if count or timeout_s <= 0.0:
                    return count
                continue
            except ConnectionRefusedError:
                # ICMP port unreachable for an earlier send: the autopilot process went away
                self._counters.peer_unreachable += 1
                continue
            except OSError:
                return count
            on_chunk(data, address)
            count += 1
        return count

    def send(self, data: bytes) -> bool:
        peer = self.peer
        if peer is None:
            return False
        try:
            self._sock.sendto(data, peer)
            return True
        except ConnectionRefusedError:
            self._counters.peer_unreachable += 1
        except OSError:
            self._counters.send_error += 1
        return False

    def set_peer(self, source) -> None:
        self.peer = source

    def close(self) -> None:
        self._sock.close()


class TcpTransport:
    """A listening TCP socket; each accepted connection is a source, the peer is one of them."""

    kind = "tcp"
    is_stream = True

    def __init__(self, host: str, port: int, counters: LinkCounters):
        self._counters = counters
        self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._listener.bind((host, port))
            self._listener.listen(MAX_TCP_CONNECTIONS)
        except OSError as exc:
            self._listener.close()
            raise LinkError(f"cannot listen on TCP {host}:{port}: {exc.strerror or exc}") from None
        self._listener.setblocking(False)
        self._conns: dict[int, socket.socket] = {}       # fd -> connection
        self._addresses: dict[int, tuple] = {}           # fd -> remote address
        self._wait_list: list = [self._listener]
        self._out = bytearray()                          # bytes not yet accepted by the peer socket
        self.peer: int | None = None
        self.on_closed: Callable[[object], None] | None = None

    @property
    def local_address(self) -> tuple[str, int]:
        return self._listener.getsockname()

    def describe(self, source) -> str:
        address = self._addresses.get(source)
        return f"{address[0]}:{address[1]}" if address else "none"

    def _accept_pending(self) -> None:
        while True:
            try:
                conn, address = self._listener.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            if len(self._conns) >= MAX_TCP_CONNECTIONS:
                self._counters.foreign_peer += 1
                conn.close()
                continue
            conn.setblocking(False)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            fd = conn.fileno()
            self._conns[fd] = conn
            self._addresses[fd] = address
            self._wait_list.append(conn)
            log.info("HIL TCP connection from %s:%d", address[0], address[1])

    def _close(self, fd: int) -> None:
        conn = self._conns.pop(fd, None)
        if conn is None:
            return
        address = self._addresses.pop(fd, None)
        self._wait_list.remove(conn)
        conn.close()
        if fd == self.peer:
            self.peer = None
            self._out.clear()
            log.warning("autopilot at %s:%d disconnected", *address)
        if self.on_closed is not None:
            self.on_closed(fd)

    def receive(self, on_chunk: Callable[[bytes, object], None], timeout_s: float) -> int:
        """Accept new connections and deliver pending bytes of each to on_chunk(data, fd)."""
        try:
            readable, _, _ = select.select(self._wait_list, [], [], max(0.0, timeout_s))
        except (OSError, ValueError):
            return 0
        count = 0
        for sock in readable:
            if sock is self._listener:
                self._accept_pending()
                continue
            fd = sock.fileno()
            try:
                data = sock.recv(_RECV_BYTES)
            except (BlockingIOError, InterruptedError):
                continue
            except OSError:
                data = b""
            if not data:
                self._close(fd)
                continue
            on_chunk(data, fd)
            count += 1
        if self._out:
            self._flush()
        return count

    def _flush(self) -> None:
        conn = self._conns.get(self.peer)
        if conn is None:
            self._out.clear()
            return
        try:
            sent = conn.send(self._out)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            self._close(self.peer)
            return
        del self._out[:sent]

    def send(self, data: bytes) -> bool:
        conn = self._conns.get(self.peer)
        if conn is None:
            return False
        if self._out:
            if len(self._out) + len(data) > MAX_TCP_BACKLOG_BYTES:
                self._counters.send_error += 1
                return False
            self._out += data
            self._flush()
            return True
        try:
            sent = conn.send(data)
        except (BlockingIOError, InterruptedError):
            sent = 0
        except OSError:
            self._counters.send_error += 1
            self._close(self.peer)
            return False
        if sent < len(data):
            self._out += data[sent:]
        return True

    def set_peer(self, source) -> None:
        old = self.peer
        self.peer = source
        self._out.clear()
        if old is not None and old != source:
            conn = self._conns.pop(old, None)
            self._addresses.pop(old, None)
            if conn is not None:
                self._wait_list.remove(conn)
                conn.close()
            if self.on_closed is not None:
                self.on_closed(old)

    def close(self) -> None:
        for fd in list(self._conns):
            conn = self._conns.pop(fd)
            conn.close()
        self._listener.close()


def open_transport(tcp: bool, host: str, port: int, counters: LinkCounters):
    """UdpTransport or TcpTransport bound to host:port; LinkError when that is impossible."""
    if not 0 < port < 65536:
        raise LinkError(f"HIL port {port} is outside 1..65535")
    return (TcpTransport if tcp else UdpTransport)(host, port, counters)


def _new_parser() -> mavlink.MAVLink:
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True   # bad bytes come back as MAVLink_bad_data instead of raising
    return parser


def _reset_parser(parser: mavlink.MAVLink) -> None:
    """Forget any partial frame (pymavlink's public parser state): each datagram stands alone."""
    parser.buf = bytearray()
    parser.buf_index = 0
    parser.expected_length = _HEADER_LEN_V1 + 2


CommandHandler = Callable[[object], int]   # COMMAND_LONG message -> MAV_RESULT


_yield_cpu = getattr(os, "sched_yield", lambda: None)   # Linux; elsewhere a plain busy poll


class HilLink:
    """Receives and dispatches the autopilot's messages; sends the simulator's frames to the peer.

    The loop reads the latest actuator message from `controls` (16 floats), `actuator_mode`,
    `actuator_flags` and `actuator_time_usec`; `actuator_count` increments on each one accepted.
    `peer_generation` increments whenever a (new) peer is adopted.
    """

    def __init__(self, transport, counters: LinkCounters, packer,
                 clock: Callable[[], float] = time.perf_counter,
                 command_handler: CommandHandler | None = None,
                 busy_poll_s: float = SIM_DEFAULT_US * 1e-6):
        self._transport = transport
        self.busy_poll_s = busy_poll_s        # wall s of non-blocking polling before service() blocks
        self.counters = counters
        self._packer = packer
        self._clock = clock
        self._limited = RateLimitedLog(log)
        self.command_handler = command_handler
        self.controls = np.zeros(16)          # HIL_ACTUATOR_CONTROLS.controls, as received
        self.actuator_mode = 0                # HIL_ACTUATOR_CONTROLS.mode (MAV_MODE_FLAG bits)
        self.actuator_flags = 0               # HIL_ACTUATOR_CONTROLS.flags
        self.actuator_time_usec = 0
        self.actuator_count = 0
        self.heartbeat_count = 0
        self.peer_generation = 0
        self.last_peer_rx_s = -math.inf       # clock() of the last valid message from the peer
        self._datagram_parser = _new_parser()
        self._stream_parsers: dict[object, mavlink.MAVLink] = {}
        transport.on_closed = self._forget_source

    # --- state ---------------------------------------------------------------------------------
    @property
    def transport(self):
        return self._transport

    @property
    def has_peer(self) -> bool:
        return self._transport.peer is not None

    def peer_description(self) -> str:
        return self._transport.describe(self._transport.peer)

    def takeover_allowed(self) -> bool:
        return (self._transport.peer is None
                or self._clock() - self.last_peer_rx_s >= PEER_SILENT_TAKEOVER_S)

    # --- I/O -----------------------------------------------------------------------------------
    def send(self, data: bytes) -> bool:
        return self._transport.send(data)

    def service(self, timeout_s: float) -> int:
        """Process all pending input; if there is none, wait up to timeout_s for some.

        Busy-polls for busy_poll_s before blocking, which cuts a loopback round trip from
        ~85 us to a few us (contract/busy_poll.py). Returns the number of datagrams / stream chunks processed.
        """
        receive = self._transport.receive
        on_chunk = self._on_chunk
        count = receive(on_chunk, 0.0)
        if count or timeout_s <= 0.0:
            return count
        clock = self._clock
        busy_s = self.busy_poll_s
        busy_end_s = clock() + min(busy_s, timeout_s)
        while clock() < busy_end_s:
            count = receive(on_chunk, 0.0)
            if count:
                return count
            _yield_cpu()   # lets an autopilot that shares this core run its reply
        remaining_s = timeout_s - busy_s
        return receive(on_chunk, remaining_s) if remaining_s > 0.0 else 0

    def close(self) -> None:
        self._transport.close()

    # --- parsing -------------------------------------------------------------------------------
    def _forget_source(self, source) -> None:
        self._stream_parsers.pop(source, None)

    def _on_chunk(self, data: bytes, source) -> None:
        transport = self._transport
        if source != transport.peer and not self.takeover_allowed():
            self.counters.foreign_peer += 1
            self._limited.warning("foreign_peer", "ignoring HIL traffic from %s: the link belongs "
                                  "to the autopilot at %s", transport.describe(source),
                                  self.peer_description())
            return
        if not transport.is_stream and self._take_actuators_fast(data, source):
            return
        if transport.is_stream:
            parser = self._stream_parsers.get(source)
            if parser is None:
                parser = self._stream_parsers[source] = _new_parser()
        else:
            parser = self._datagram_parser
        try:
            messages = parser.parse_buffer(data)
        except Exception as exc:  # pymavlink raises assorted errors on hostile input
            self.counters.bad_frame += 1
            self._limited.warning("bad_frame", "undecodable HIL input from %s: %s",
                                  transport.describe(source), exc)
            _reset_parser(parser)
            return
        if not transport.is_stream:
            if len(parser.buf) - parser.buf_index > 0:
                self.counters.truncated += 1
                self._limited.warning("truncated", "truncated MAVLink frame in a datagram from %s",
                                      transport.describe(source))
            _reset_parser(parser)
        if messages:
            for msg in messages:
                self._dispatch(msg, source)

    def _take_actuators_fast(self, data: bytes, source) -> bool:
        """True if `data` was one valid HIL_ACTUATOR_CONTROLS frame from the peer, now applied."""
        if frame_message_id(data) != ID_HIL_ACTUATOR_CONTROLS or source != self._transport.peer:
            return False
        if not crc_ok(data, _ACTUATORS_CRC_EXTRA):
            return False                   # let the generic parser count it as a bad frame
        values = HIL_ACTUATOR_WIRE.unpack(full_payload(data, HIL_ACTUATOR_WIRE))
        self.controls[:] = values[2:18]
        self.actuator_time_usec = values[0]
        self.actuator_flags = values[1]
        self.actuator_mode = values[18]
        self.actuator_count += 1
        self.last_peer_rx_s = self._clock()
        return True

    def _dispatch(self, msg, source) -> None:
        msg_id = msg.get_msgId()
        is_peer = source == self._transport.peer
        if msg_id == _ID_ACTUATORS:
            if not is_peer:
                self.counters.foreign_peer += 1
                return
            self.controls[:] = msg.controls
            self.actuator_mode = msg.mode
            self.actuator_flags = msg.flags
            self.actuator_time_usec = msg.time_usec
            self.actuator_count += 1
            self.last_peer_rx_s = self._clock()
        elif msg_id == _ID_HEARTBEAT:
            if is_peer:
                self.heartbeat_count += 1
                self.last_peer_rx_s = self._clock()
            else:
                self._adopt_peer(source)
        elif msg_id == _ID_COMMAND_LONG:
            if is_peer:
                self.last_peer_rx_s = self._clock()
                self._answer_command(msg)
            else:
                self.counters.foreign_peer += 1
        elif msg_id == _ID_BAD_DATA:
            self.counters.bad_frame += 1
            self._limited.warning("bad_frame", "bad MAVLink frame from %s: %s",
                                  self._transport.describe(source), msg.reason)
        elif msg_id == _ID_UNKNOWN:
            self.counters.unknown_message += 1
            self._limited.warning("unknown_message", "unknown MAVLink message from %s: %s",
                                  self._transport.describe(source), msg.get_type())
        else:
            self.counters.unhandled_message += 1
            if is_peer:
                self.last_peer_rx_s = self._clock()
            self._limited.warning("unhandled_message", "ignoring %s from %s (not used by the "
                                  "simulator)", msg.get_type(), self._transport.describe(source))

    def _adopt_peer(self, source) -> None:
        transport = self._transport
        old = transport.peer
        now = self._clock()
        if old is None:
            log.info("autopilot at %s: HEARTBEAT received, HIL link established",
                     transport.describe(source))
        else:
            self.counters.peer_takeover += 1
            log.warning("HEARTBEAT from %s after the autopilot at %s was silent for %.1f s: "
                        "%s takes over the HIL link", transport.describe(source),
                        transport.describe(old), now - self.last_peer_rx_s,
                        transport.describe(source))
        transport.set_peer(source)
        self.heartbeat_count += 1
        self.last_peer_rx_s = now
        self.peer_generation += 1

    def _answer_command(self, msg) -> None:
        handler = self.command_handler
        result = handler(msg) if handler is not None else mavlink.MAV_RESULT_UNSUPPORTED
        if result == mavlink.MAV_RESULT_UNSUPPORTED:
            self.counters.unsupported_command += 1
            self._limited.warning("unsupported_command", "COMMAND_LONG %d is not supported by the "
                                  "simulator", msg.command)
        src_system, src_component = msg.get_srcSystem(), msg.get_srcComponent()
        self.send(self._packer.pack_command_ack(msg.command, result, src_system, src_component))
