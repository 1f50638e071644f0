"""Shared helpers for the ground-station scripts.

One `Vehicle` wraps a pymavlink connection to one autopilot (one system id): it keeps the latest
message of each type from that system only, a clock in *vehicle* time (the autopilot's
`time_boot_ms`, so waits are right at any simulation speed), sends a GCS heartbeat every vehicle
second, and offers bounded waits and acknowledged COMMAND_LONGs. Every wait is bounded twice: in
vehicle time (the timeout the caller names) and in wall time when the vehicle clock stops
advancing (a stalled or dead simulator), so no script can hang.
"""

from __future__ import annotations

import struct
import sys
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from pymavlink import mavutil

from contract.ports import GCS_REMOTE_PORT, LOOPBACK_HOST

GCS_URL = f"udpin:{LOOPBACK_HOST}:{GCS_REMOTE_PORT}"   # where every autopilot's GCS link sends

MAV = mavutil.mavlink

# Messages whose time_boot_ms carries the autopilot's clock (MAVLink common.xml: SYSTEM_TIME,
# ATTITUDE, GLOBAL_POSITION_INT and LOCAL_POSITION_NED all carry time_boot_ms).
VEHICLE_TIME_MESSAGES = frozenset({"SYSTEM_TIME", "ATTITUDE", "GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"})

GCS_SYSTEM_ID = 255  # MAVLink convention for a ground station (QGroundControl uses 255)
GCS_COMPONENT_ID = MAV.MAV_COMP_ID_MISSIONPLANNER  # 190, the ground-station component id
AUTOPILOT_COMPONENT_ID = MAV.MAV_COMP_ID_AUTOPILOT1  # 1

HEARTBEAT_PERIOD_VEHICLE_MS = 1000  # GCS heartbeat at 1 Hz in vehicle time (PX4 expects >= 1 Hz)
HEARTBEAT_PERIOD_WALL_S = 1.0  # and at least 1 Hz of wall time when the vehicle clock is slow
STALL_WALL_S = 15.0  # wall seconds without the vehicle clock advancing before a wait gives up
POLL_WALL_S = 0.05  # one blocking read, wall seconds
COMMAND_RETRY_VEHICLE_MS = 1000  # resend an unacknowledged COMMAND_LONG after 1 s vehicle time
# A refusal's STATUSTEXT may arrive after its COMMAND_ACK (PX4 and this autopilot queue text
# separately from acks): after a refusal, wait this much vehicle time for the text that says why.
REASON_WAIT_VEHICLE_S = 0.5

# PX4 custom mode numbers (PX4 src/modules/commander/px4_custom_mode.h), as (main mode, sub mode).
PX4_MODES = {
    "MANUAL": (1, 0),
    "ALTCTL": (2, 0),
    "POSCTL": (3, 0),
    "TAKEOFF": (4, 2),  # AUTO / AUTO_TAKEOFF
    "HOLD": (4, 3),  # AUTO / AUTO_LOITER, shown as "Hold" by QGroundControl
    "MISSION": (4, 4),  # AUTO / AUTO_MISSION
    "RTL": (4, 5),  # AUTO / AUTO_RTL
    "LAND": (4, 6),  # AUTO / AUTO_LAND
    "OFFBOARD": (6, 0),
    "STABILIZED": (7, 0),
}

LANDED_STATE_NAMES = {
    MAV.MAV_LANDED_STATE_UNDEFINED: "undefined",
    MAV.MAV_LANDED_STATE_ON_GROUND: "on ground",
    MAV.MAV_LANDED_STATE_IN_AIR: "in air",
    MAV.MAV_LANDED_STATE_TAKEOFF: "taking off",
    MAV.MAV_LANDED_STATE_LANDING: "landing",
}


class ScriptError(Exception):
    """A step failed; the message says which step and why."""


def print_step(text: str, vehicle_time_s: float | None = None) -> None:
    """Print one step line, prefixed with the vehicle time (s) when it is known."""
    stamp = "   -.-- s" if vehicle_time_s is None else f"{vehicle_time_s:7.2f} s"
    print(f"[{stamp}] {text}", flush=True)


def result_name(result: int) -> str:
    """MAV_RESULT number -> its name without the prefix ('ACCEPTED', 'DENIED', ...)."""
    entry = MAV.enums["MAV_RESULT"].get(result)
    return entry.name.removeprefix("MAV_RESULT_") if entry is not None else f"result {result}"


def px4_mode_name(custom_mode: int) -> str:
    """HEARTBEAT custom_mode (PX4 encoding: main mode bits 16-23, sub mode bits 24-31) -> name."""
    main_mode = (custom_mode >> 16) & 0xFF
    sub_mode = (custom_mode >> 24) & 0xFF
    for name, (main, sub) in PX4_MODES.items():
        if main == main_mode and (sub == sub_mode or main != 4):
            return name
    return f"main {main_mode} sub {sub_mode}"


def int32_as_param_float(value: int) -> float:
    """An INT32 parameter value in PARAM_SET/PARAM_VALUE's float field, bytewise (PX4's encoding)."""
    return struct.unpack("<f", struct.pack("<i", value))[0]


def param_float_as_int32(value: float) -> int:
    """The inverse of int32_as_param_float."""
    return struct.unpack("<i", struct.pack("<f", value))[0]


class Vehicle:
    """One autopilot seen through a pymavlink connection (messages from other systems ignored)."""

    def __init__(self, conn: Any, sysid: int, compid: int = AUTOPILOT_COMPONENT_ID, echo_statustext: bool = True):
        self.conn = conn
        self.sysid = sysid
        self.compid = compid
        self.echo_statustext = echo_statustext
        self.last: dict[str, Any] = {}
        self.time_boot_ms: int | None = None
        self.acks: deque[Any] = deque(maxlen=32)
        self.param_values: deque[Any] = deque(maxlen=64)
        self.statustexts: deque[str] = deque(maxlen=32)
        self.statustext_count = 0        # STATUSTEXTs taken so far (the deque keeps the newest only)
        self._request_mark = 0           # statustext_count when the latest request was sent
        self.listeners: list[Callable[[Any], None]] = []
        self._address: Any = None
        self._last_hb_vehicle_ms: int | None = None
        self._last_hb_wall_s = 0.0
        conn.target_system = sysid
        conn.target_component = compid

    # ---- clock and printing -------------------------------------------------------------
    @property
    def time_s(self) -> float | None:
        """Vehicle time in seconds (autopilot time_boot_ms), None before the first timed message."""
        return None if self.time_boot_ms is None else self.time_boot_ms / 1000.0

    def step(self, text: str) -> None:
        print_step(text, self.time_s)

    # ---- receiving ----------------------------------------------------------------------
    def pump(self, wall_timeout_s: float = POLL_WALL_S) -> None:
        """Read every message that arrives within wall_timeout_s; keep those from our system."""
        msg = self.conn.recv_match(blocking=True, timeout=wall_timeout_s)
        while msg is not None:
            self._take(msg)
            msg = self.conn.recv_match(blocking=False)
        self._send_heartbeat_if_due()

    def _take(self, msg: Any) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA" or msg.get_srcSystem() != self.sysid:
            return
        # pymavlink's UDP server replies to whoever sent last; pin replies to this vehicle.
        address = getattr(self.conn, "last_address", None)
        if address is not None:
            self._address = address
        if msg.get_srcComponent() != self.compid and kind != "STATUSTEXT":
            return
        self.last[kind] = msg
        if kind in VEHICLE_TIME_MESSAGES:
            self.time_boot_ms = int(msg.time_boot_ms)
        elif kind == "COMMAND_ACK":
            self.acks.append(msg)
        elif kind == "PARAM_VALUE":
            self.param_values.append(msg)
        elif kind == "STATUSTEXT":
            self.statustexts.append(msg.text)
            self.statustext_count += 1
            if self.echo_statustext:
                print_step(f"vehicle says: {msg.text}", self.time_s)
        for listener in self.listeners:
            listener(msg)

    def _send_heartbeat_if_due(self) -> None:
        now_wall_s = time.monotonic()
        vehicle_due = (
            self.time_boot_ms is not None
            and (self._last_hb_vehicle_ms is None or self.time_boot_ms - self._last_hb_vehicle_ms >= HEARTBEAT_PERIOD_VEHICLE_MS)
        )
        if vehicle_due or now_wall_s - self._last_hb_wall_s >= HEARTBEAT_PERIOD_WALL_S:
            self._pin_address()
            self.conn.mav.heartbeat_send(MAV.MAV_TYPE_GCS, MAV.MAV_AUTOPILOT_INVALID, 0, 0, MAV.MAV_STATE_ACTIVE)
            self._last_hb_vehicle_ms = self.time_boot_ms
            self._last_hb_wall_s = now_wall_s

    def _pin_address(self) -> None:
        if self._address is not None and hasattr(self.conn, "last_address"):
            self.conn.last_address = self._address

    # ---- state --------------------------------------------------------------------------
    @property
    def armed(self) -> bool:
        hb = self.last.get("HEARTBEAT")
        return hb is not None and bool(hb.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED)

    @property
    def mode_name(self) -> str:
        hb = self.last.get("HEARTBEAT")
        return "unknown" if hb is None else px4_mode_name(hb.custom_mode)

    @property
    def landed_state(self) -> int:
        ext = self.last.get("EXTENDED_SYS_STATE")
        return MAV.MAV_LANDED_STATE_UNDEFINED if ext is None else int(ext.landed_state)

    @property
    def relative_alt_m(self) -> float | None:
        """Altitude above home (GLOBAL_POSITION_INT.relative_alt, mm -> m), None if not seen yet."""
        gpi = self.last.get("GLOBAL_POSITION_INT")
        return None if gpi is None else gpi.relative_alt / 1000.0

    @property
    def home_amsl_m(self) -> float | None:
        """Home altitude above mean sea level: GLOBAL_POSITION_INT alt - relative_alt (mm -> m)."""
        gpi = self.last.get("GLOBAL_POSITION_INT")
        return None if gpi is None else (gpi.alt - gpi.relative_alt) / 1000.0

    # ---- waiting ------------------------------------------------------------------------
    def wait_clock(self, wall_timeout_s: float) -> None:
        """Wait (wall time: there is no vehicle clock yet) for the first timed message."""
        deadline = time.monotonic() + wall_timeout_s
        while self.time_boot_ms is None:
            if time.monotonic() > deadline:
                raise ScriptError(
                    f"no SYSTEM_TIME/ATTITUDE from system {self.sysid} within {wall_timeout_s:.0f} s "
                    "(is the autopilot streaming telemetry to this port?)"
                )
            self.pump()

    def wait(
        self,
        what: str,
        condition: Callable[[], Any],
        timeout_s: float,
        status: Callable[[], str] | None = None,
    ) -> Any:
        """Pump messages until condition() is truthy; return its value.

        timeout_s is vehicle time. Raises ScriptError naming `what` (and `status()` if given) on
        a vehicle-time timeout, or when the vehicle clock stops advancing for STALL_WALL_S.
        """
        if self.time_boot_ms is None:
            self.wait_clock(STALL_WALL_S)
        start_ms = self.time_boot_ms
        seen_ms = start_ms
        seen_wall_s = time.monotonic()
        while True:
            value = condition()
            if value:
                return value
            self.pump()
            now_wall_s = time.monotonic()
            if self.time_boot_ms != seen_ms:
                seen_ms, seen_wall_s = self.time_boot_ms, now_wall_s
            detail = f" ({status()})" if status is not None else ""
            if self.time_boot_ms - start_ms > timeout_s * 1000.0:
                raise ScriptError(f"timed out after {timeout_s:g} s (vehicle time) waiting for {what}{detail}")
            if now_wall_s - seen_wall_s > STALL_WALL_S:
                raise ScriptError(
                    f"vehicle clock stopped for {STALL_WALL_S:.0f} s wall while waiting for {what}{detail}: "
                    "simulator or autopilot not running?"
                )

    def sleep(self, duration_s: float) -> None:
        """Let duration_s of vehicle time pass while keeping the link alive."""
        if self.time_boot_ms is None:
            self.wait_clock(STALL_WALL_S)
        end_ms = self.time_boot_ms + duration_s * 1000.0
        self.wait(f"{duration_s:g} s of vehicle time", lambda: self.time_boot_ms >= end_ms, duration_s + 1.0)

    # ---- commands -----------------------------------------------------------------------
    def mark_request(self) -> None:
        """Note that a request goes out now: refusal_reason() reads only text that comes after."""
        self._request_mark = self.statustext_count

    def refusal_reason(self, wait_s: float = REASON_WAIT_VEHICLE_S) -> str:
        """' (vehicle says: ...)' from the first STATUSTEXT since the latest request, waiting up
        to wait_s of vehicle time for one; '' if none comes."""
        def new_texts() -> int:
            return self.statustext_count - self._request_mark

        if new_texts() == 0 and self.time_boot_ms is not None:
            end_ms = self.time_boot_ms + wait_s * 1000.0
            try:
                self.wait("the reason for a refusal", lambda: new_texts() > 0 or self.time_boot_ms >= end_ms,
                          wait_s + 1.0)
            except ScriptError:
                return ""
        count = min(new_texts(), len(self.statustexts))
        return f" (vehicle says: {self.statustexts[-count]!r})" if count > 0 else ""

    def command_long(self, command: int, params: tuple[float, ...], what: str, timeout_s: float = 5.0) -> int:
        """Send COMMAND_LONG (params = param1..param7), resend each vehicle second until acknowledged.

        Returns the final MAV_RESULT (IN_PROGRESS acks are waited through). Raises ScriptError if
        no ack comes within timeout_s of vehicle time.
        """
        if len(params) != 7:
            raise ValueError(f"COMMAND_LONG takes 7 parameters, got {len(params)}")
        self.acks.clear()
        self.mark_request()
        confirmation = 0
        sent_ms: list[int | None] = [None]

        def send() -> None:
            nonlocal confirmation
            self._pin_address()
            self.conn.mav.command_long_send(self.sysid, self.compid, command, confirmation, *params)
            confirmation = min(confirmation + 1, 255)
            sent_ms[0] = self.time_boot_ms

        def final_ack() -> Any:
            for ack in self.acks:
                if ack.command == command and ack.result != MAV.MAV_RESULT_IN_PROGRESS:
                    return ack
            in_progress = any(ack.command == command for ack in self.acks)
            if not in_progress and self.time_boot_ms is not None and sent_ms[0] is not None:
                if self.time_boot_ms - sent_ms[0] >= COMMAND_RETRY_VEHICLE_MS:
                    send()
            return None

        send()
        ack = self.wait(f"the acknowledgement of {what}", final_ack, timeout_s)
        return int(ack.result)

    def request_message_interval(self, message_id: int, rate_hz: float) -> None:
        """Ask for a message stream (MAV_CMD_SET_MESSAGE_INTERVAL); a refusal is only reported."""
        result = self.command_long(
            MAV.MAV_CMD_SET_MESSAGE_INTERVAL,
            (
                message_id,  # param1: MAVLink message id
                1e6 / rate_hz,  # param2: interval between two messages, microseconds
                0,  # param3: unused
                0,  # param4: unused
                0,  # param5: unused
                0,  # param6: unused
                0,  # param7: response target (0 = default, the requesting link)
            ),
            f"the request for message {message_id} at {rate_hz:g} Hz",
        )
        if result != MAV.MAV_RESULT_ACCEPTED:
            self.step(f"vehicle refused the stream of message {message_id}: {result_name(result)}")


CONNECT_PROGRESS_S = 5.0   # wall s between two "still waiting" lines while connecting


def connect(url: str, sysid: int | None = None, wall_timeout_s: float = 30.0, echo_statustext: bool = True) -> Vehicle:
    """Open url (pymavlink syntax, e.g. udpin:127.0.0.1:14550), wait for an autopilot heartbeat.

    sysid picks one vehicle when several share the port; None takes the first autopilot heard.
    There is no vehicle clock before the first message, so this wait is in wall seconds.
    """
    try:
        conn = mavutil.mavlink_connection(url, source_system=GCS_SYSTEM_ID, source_component=GCS_COMPONENT_ID)
    except OSError as exc:
        raise ScriptError(f"cannot open {url}: {exc}") from exc
    except Exception as exc:  # pymavlink raises bare Exceptions for malformed urls
        raise ScriptError(f"cannot open {url}: {exc}") from exc
    print_step(f"listening on {url}, waiting for a heartbeat" + ("" if sysid is None else f" from system {sysid}"))
    start_s = time.monotonic()
    deadline = start_s + wall_timeout_s
    next_progress_s = start_s + CONNECT_PROGRESS_S
    while True:
        now_s = time.monotonic()
        remaining_s = deadline - now_s
        if remaining_s <= 0:
            conn.close()
            raise ScriptError(f"no autopilot heartbeat on {url} within {wall_timeout_s:.0f} s: start a vehicle "
                              "(`sitl up`), or point --url at the port its GCS link sends to "
                              f"({GCS_URL} for `sitl up`, or a `sitl bridge --udp` address)")
        if now_s >= next_progress_s:
            next_progress_s = now_s + CONNECT_PROGRESS_S
            print_step(f"still waiting for a heartbeat on {url} ({now_s - start_s:.0f} of {wall_timeout_s:.0f} s)")
        hb = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=min(remaining_s, 0.5))
        if hb is None or hb.autopilot == MAV.MAV_AUTOPILOT_INVALID or hb.type == MAV.MAV_TYPE_GCS:
            continue
        if sysid is None or hb.get_srcSystem() == sysid:
            break
    vehicle = Vehicle(conn, hb.get_srcSystem(), hb.get_srcComponent(), echo_statustext)
    vehicle._take(hb)
    vehicle.wait_clock(wall_timeout_s)
    vehicle.step(f"connected to system {vehicle.sysid} component {vehicle.compid}, mode {vehicle.mode_name}")
    return vehicle


def check_option_range(option: str, value: float, low: float, high: float, unit: str, why: str = "") -> None:
    """ScriptError naming the command-line option when value is outside [low, high] (or NaN)."""
    if not low <= value <= high:
        raise ScriptError(f"--{option} {value:g} {unit} is outside {low:g}..{high:g} {unit}" + (f" ({why})" if why else ""))


def add_connection_arguments(parser: Any) -> None:
    """The --url / --sysid options every script takes."""
    parser.add_argument("--url", default=GCS_URL, help="pymavlink connection url (default %(default)s)")
    parser.add_argument("--sysid", type=int, default=None, help="system id of the vehicle (default: first heard)")
    parser.add_argument("--connect-timeout", type=float, default=30.0, help="wall seconds to wait for a heartbeat")


def run_script(main: Callable[[], None]) -> None:
    """Run a script's main: exit 0 on success, print the failure and exit 1 on ScriptError."""
    try:
        main()
    except ScriptError as exc:
        print(f"FAILED: {exc}", file=sys.stderr, flush=True)
        sys.exit(1)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr, flush=True)
        sys.exit(130)
