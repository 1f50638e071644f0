"""A minimal PX4-like HIL responder: answers every HIL_SENSOR with one HIL_ACTUATOR_CONTROLS.

Used by the integration tests (in the test process, driven step by step with `run_until`) and
by bench/lockstep.py (as its own process: `python scripted_autopilot.py --port 4560 --sim-s 10`).
It behaves like PX4's simulator module as far as the simulator can tell: it speaks first with a
HEARTBEAT (then one per wall second), replies to each HIL_SENSOR of id 0 with the actuator
values of a deterministic script of sim time, sets the lockstep flag, and can send
COMMAND_LONG SET_MESSAGE_INTERVAL. Over TCP it connects as a client, as PX4 does.

A script maps the HIL_SENSOR time_usec to (controls[16], armed); the same script gives the same
replies, so two runs of the simulator with the same seed must produce identical messages.
"""

from __future__ import annotations

import argparse
import json
import math
import select
import socket
import struct
import sys
import time
from collections import defaultdict
from typing import Callable, Sequence

from pymavlink.dialects.v20 import common as mavlink

Script = Callable[[int], tuple[Sequence[float], bool]]   # time_usec -> (controls[16], armed)

HEARTBEAT_PERIOD_S = 1.0           # wall; PX4 sends its HEARTBEAT to the simulator at 1 Hz
BUSY_POLL_S = 200e-6               # wall; non-blocking polling before a blocking wait
AUTOPILOT_SYSTEM_ID = 1            # PX4 instance 0
AUTOPILOT_COMPONENT_ID = mavlink.MAV_COMP_ID_AUTOPILOT1
_MODE_BASE = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_HIL_ENABLED
_ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
_LOCKSTEP = mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP
_N_CONTROLS = 16
# Fast path of the benchmark (keep_messages=False): a datagram holding exactly one unsigned
# MAVLink 2 HIL_SENSOR frame is checked and its time_usec read directly, without decoding.
_SENSOR_ID = mavlink.MAVLINK_MSG_ID_HIL_SENSOR
_SENSOR_CRC_EXTRA = bytes([mavlink.MAVLink_hil_sensor_message.crc_extra])
_SENSOR_PAYLOAD = mavlink.MAVLink_hil_sensor_message.unpacker   # wire order, time_usec first
_SENSOR_ID_OFFSET = _SENSOR_PAYLOAD.size - 1                     # `id` is the last wire byte


def fast_sensor_time_us(data: bytes) -> int | None:
    """time_usec of a datagram that is exactly one valid HIL_SENSOR frame of IMU id 0, else None."""
    if (len(data) < 12 or data[0] != 0xFD or data[2] != 0 or len(data) != data[1] + 12
            or data[7] != _SENSOR_ID or data[8] or data[9]):
        return None
    crc = mavlink.x25crc(data[1:-2])
    crc.accumulate(_SENSOR_CRC_EXTRA)
    if crc.crc != struct.unpack_from("<H", data, len(data) - 2)[0]:
        return None
    payload = data[10:-2] + bytes(max(0, _SENSOR_PAYLOAD.size - (len(data) - 12)))
    if payload[_SENSOR_ID_OFFSET] != 0:
        return None
    return struct.unpack_from("<Q", payload, 0)[0]


def idle_script(t_us: int) -> tuple[Sequence[float], bool]:
    """Disarmed, all controls zero."""
    return (0.0,) * _N_CONTROLS, False


def throttle_script(throttle: float, armed: bool, motors: int = 4,
                    start_us: int = 0) -> Script:
    """`throttle` on the first `motors` channels from sim time start_us on (zero before)."""
    on = tuple([float(throttle)] * motors + [0.0] * (_N_CONTROLS - motors))
    off = (0.0,) * _N_CONTROLS

    def script(t_us: int) -> tuple[Sequence[float], bool]:
        return (on, armed) if t_us >= start_us else (off, False)
    return script


def wobble_script(motors: int = 4) -> Script:
    """Armed after 0.2 s, throttle ramps to lift-off with a per-motor pattern that tilts the
    vehicle: a trajectory that exercises position, attitude and rates (for determinism)."""
    def script(t_us: int) -> tuple[Sequence[float], bool]:
        if t_us < 200_000:
            return (0.0,) * _N_CONTROLS, False
        k = (t_us // 4000) % 50
        base = min(0.75, 0.4 + (t_us - 200_000) * 1e-6)
        controls = [base + (0.05 if (i + k // 25) % 2 else -0.05) for i in range(motors)]
        return controls + [0.0] * (_N_CONTROLS - motors), True
    return script


class ScriptedAutopilot:
    """The autopilot end of a HIL link to a simulator on 127.0.0.1:sim_port."""

    def __init__(self, sim_port: int, script: Script = idle_script, tcp: bool = False,
                 lockstep_flag: bool = True, keep_messages: bool = True,
                 connect_timeout_s: float = 10.0, host: str = "127.0.0.1"):
        self.sim_address = (host, sim_port)
        self.script = script
        self.tcp = tcp
        self.keep_messages = keep_messages
        self.flags = _LOCKSTEP if lockstep_flag else 0
        self.mav = mavlink.MAVLink(None, AUTOPILOT_SYSTEM_ID, AUTOPILOT_COMPONENT_ID)
        self.parser = mavlink.MAVLink(None)
        self.parser.robust_parsing = True
        self.sock = self._open_socket(connect_timeout_s)
        self.messages: dict[str, list] = defaultdict(list)   # type -> decoded messages
        self.counts: dict[str, int] = defaultdict(int)       # type -> messages received
        self.last_sensor_us = -1                             # time_usec of the last HIL_SENSOR
        self.pending_us: int | None = None                   # last HIL_SENSOR not yet answered
        self.replies = 0
        self.before_reply: Callable[[ScriptedAutopilot, int], None] | None = None
        self._actuators = mavlink.MAVLink_hil_actuator_controls_message(
            0, [0.0] * _N_CONTROLS, 0, self.flags)
        self._last_heartbeat_s = -1e9
        self._reply_before_us = -math.inf    # fast path: answer HIL_SENSOR stamped before this

    def _open_socket(self, connect_timeout_s: float) -> socket.socket:
        if not self.tcp:
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.bind(("127.0.0.1", 0))
            sock.setblocking(False)
            return sock
        deadline = time.monotonic() + connect_timeout_s
        while True:   # like PX4: retry until the simulator listens
            sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            sock.settimeout(1.0)
            try:
                sock.connect(self.sim_address)
                break
            except OSError:
                sock.close()
                if time.monotonic() > deadline:
                    raise TimeoutError(f"no simulator listening on TCP {self.sim_address}")
                time.sleep(0.05)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.setblocking(False)
        return sock

    @property
    def local_address(self) -> tuple[str, int]:
        return self.sock.getsockname()

    # --- sending -------------------------------------------------------------------------------
    def send_raw(self, data: bytes) -> None:
        try:
            if self.tcp:
                self.sock.sendall(data)
            else:
                self.sock.sendto(data, self.sim_address)
        except (BlockingIOError, ConnectionRefusedError):
            pass

    def _send(self, msg) -> None:
        data = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) & 0xFF
        self.send_raw(data)

    def send_heartbeat(self) -> None:
        self._send(mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, _MODE_BASE, 0,
            mavlink.MAV_STATE_STANDBY, 3))
        self._last_heartbeat_s = time.monotonic()

    def send_set_message_interval(self, msg_id: int, interval_us: float) -> None:
        self._send(mavlink.MAVLink_command_long_message(
            0, 0, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
            float(msg_id),       # param1: message id
            float(interval_us),  # param2: interval in us, -1 disables, 0 default rate
            0, 0, 0, 0, 0))

    def send_actuators(self, t_us: int, controls: Sequence[float], armed: bool,
                       flags: int | None = None) -> None:
        m = self._actuators
        m.time_usec = t_us
        m.controls = list(controls)
        m.mode = _MODE_BASE | (_ARMED if armed else 0)
        m.flags = self.flags if flags is None else flags
        self._send(m)

    # --- receiving -----------------------------------------------------------------------------
    def _read_available(self, timeout_s: float) -> list:
        """Messages from the socket, waiting up to timeout_s (busy-polling first) for the first."""
        busy_end = time.perf_counter() + min(BUSY_POLL_S, timeout_s)
        while True:
            try:
                data = self.sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                if time.perf_counter() < busy_end:
                    continue
                remaining = timeout_s - BUSY_POLL_S
                if remaining <= 0 or not select.select([self.sock], [], [], remaining)[0]:
                    return []
                timeout_s = 0.0
                continue
            except ConnectionRefusedError:      # ICMP: simulator not (yet) listening
                return []
            if not data:
                raise ConnectionError("the simulator closed the TCP connection")
            if not self.keep_messages and not self.tcp:
                t_us = fast_sensor_time_us(data)
                if t_us is not None:
                    self.counts["HIL_SENSOR"] += 1
                    self._sensor_seen(t_us, self._reply_before_us)
                    return []
            return self.parser.parse_buffer(data) or []

    def _reply(self, t_us: int) -> None:
        if self.before_reply is not None:
            self.before_reply(self, t_us)
        controls, armed = self.script(t_us)
        self.send_actuators(t_us, controls, armed)
        self.replies += 1
        self.pending_us = None

    def reply_pending(self) -> None:
        """Answer the HIL_SENSOR left unanswered (by run_until or listen), if any."""
        if self.pending_us is not None:
            self._reply(self.pending_us)

    def _handle(self, msg, reply_before_us: float) -> None:
        kind = msg.get_type()
        self.counts[kind] += 1
        if self.keep_messages:
            self.messages[kind].append(msg)
        if kind == "HIL_SENSOR" and msg.id == 0:
            self._sensor_seen(msg.time_usec, reply_before_us)

    def _sensor_seen(self, t_us: int, reply_before_us: float) -> None:
        self.last_sensor_us = t_us
        self.pending_us = t_us
        if t_us < reply_before_us:
            self._reply(t_us)

    def _heartbeat_if_due(self) -> None:
        if time.monotonic() - self._last_heartbeat_s >= HEARTBEAT_PERIOD_S:
            self.send_heartbeat()

    def run_until(self, sim_time_us: int, wall_timeout_s: float = 30.0) -> int:
        """Reply to every HIL_SENSOR before sim_time_us; return at the first one at or after it,
        left unanswered (`pending_us`): the simulator then waits at that step.

        Answers a HIL_SENSOR left pending earlier first. TimeoutError (with what was received)
        if that takes longer than wall_timeout_s.
        """
        deadline = time.monotonic() + wall_timeout_s
        self._heartbeat_if_due()
        if self.pending_us is not None and self.pending_us < sim_time_us:
            self.reply_pending()
        while self.last_sensor_us < sim_time_us:
            now = time.monotonic()
            if now > deadline:
                raise TimeoutError(f"sim time {sim_time_us} us not reached within {wall_timeout_s} s:"
                                   f" last HIL_SENSOR {self.last_sensor_us} us, received "
                                   f"{dict(self.counts)}")
            if now - self._last_heartbeat_s >= HEARTBEAT_PERIOD_S:
                self.send_heartbeat()
            self._reply_before_us = sim_time_us
            for msg in self._read_available(min(0.05, deadline - now)):
                self._handle(msg, sim_time_us)
        return self.last_sensor_us

    def listen(self, wall_s: float, reply: bool = False, heartbeat: bool = False) -> list:
        """Everything received during wall_s seconds (optionally replying / sending heartbeats)."""
        got = []
        end = time.monotonic() + wall_s
        while (now := time.monotonic()) < end:
            if heartbeat:
                self._heartbeat_if_due()
            self._reply_before_us = math.inf if reply else -math.inf
            for msg in self._read_available(min(0.05, end - now)):
                got.append(msg)
                self._handle(msg, self._reply_before_us)
        return got

    def wait_for(self, kind: str, wall_timeout_s: float, reply: bool = True,
                 heartbeat: bool = True):
        """The next message of type `kind`; TimeoutError after wall_timeout_s."""
        end = time.monotonic() + wall_timeout_s
        while (now := time.monotonic()) < end:
            if heartbeat:
                self._heartbeat_if_due()
            self._reply_before_us = math.inf if reply else -math.inf
            for msg in self._read_available(min(0.05, end - now)):
                self._handle(msg, self._reply_before_us)
                if msg.get_type() == kind:
                    return msg
        raise TimeoutError(f"no {kind} within {wall_timeout_s} s; received {dict(self.counts)}")

    def close(self) -> None:
        self.sock.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Minimal PX4-like HIL responder (tests, bench).")
    parser.add_argument("--port", type=int, default=4560, help="simulator HIL port")
    parser.add_argument("--tcp", action="store_true", help="connect over TCP instead of UDP")
    parser.add_argument("--sim-s", type=float, default=10.0, help="sim seconds to run")
    parser.add_argument("--throttle", type=float, default=0.0, help="armed throttle (0: idle)")
    parser.add_argument("--timeout-s", type=float, default=300.0, help="wall-time limit")
    args = parser.parse_args(argv)
    script = throttle_script(args.throttle, True) if args.throttle > 0 else idle_script
    ap = ScriptedAutopilot(args.port, script, tcp=args.tcp, keep_messages=False)
    try:
        first_us = ap.run_until(0, args.timeout_s)
        wall0 = time.perf_counter()
        last_us = ap.run_until(first_us + int(args.sim_s * 1e6), args.timeout_s)
        wall_s = time.perf_counter() - wall0
        ap.reply_pending()
    finally:
        ap.close()
    print(json.dumps({"sim_s": (last_us - first_us) / 1e6, "wall_s": wall_s,
                      "replies": ap.replies, "counts": dict(ap.counts)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
