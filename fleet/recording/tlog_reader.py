"""A MAVLink telemetry log (.tlog: 8-byte big-endian epoch microseconds + one raw frame per
record, as autopilot/mavlink/tlog.py, QGroundControl and MAVProxy write it) as FlightData.

Records come from fleet/recording/tlog_records.py (pymavlink's decoder; every byte outside a
decoded record is counted as skipped). Only the messages of the vehicle, system id
1 + instance and component 1, are used:
LOCAL_POSITION_NED (x, y, z m NED) and ATTITUDE (roll, pitch, yaw rad) are the actual state (a
tlog has no truth: the vehicle's estimate stands for it), HEARTBEAT's base_mode gives armed,
POSITION_TARGET_LOCAL_NED (x, y, z) and ATTITUDE_TARGET (q) the setpoints, SERVO_OUTPUT_RAW
(port 0, servo1_raw .. servo16_raw, PWM us) the motor outputs. The time axis is the vehicle's
clock, time_boot_ms / 1000 (sim time); SERVO_OUTPUT_RAW's uint32 time_usec (us since boot) is
unwrapped; a HEARTBEAT, which carries no time, takes the time of the vehicle's latest timed
message before it.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from contract import ports
from fleet.recording.flight_data import FlightData, MotorCommands, PlotError, Track
from fleet.recording.reader import RecordingError, read_file_bytes
from fleet.recording.series import MIN_QUATERNION_NORM, Malformed, Series, euler_from_q_wxyz
from fleet.recording.tlog_records import tlog_messages

TLOG_SUFFIX = ".tlog"
AUTOPILOT_COMPONENT_ID = 1            # MAV_COMP_ID_AUTOPILOT1, MAVLink common.xml
MAV_MODE_FLAG_SAFETY_ARMED = 128      # MAV_MODE_FLAG, MAVLink common.xml
POSITION_TARGET_IGNORE_XYZ = (1, 2, 4)   # POSITION_TARGET_TYPEMASK_X/Y/Z_IGNORE, common.xml
ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE = 128   # ATTITUDE_TARGET_TYPEMASK, common.xml
MAV_FRAME_LOCAL_NED = 1               # MAV_FRAME, common.xml
SERVO_CHANNELS = 16                   # servo1_raw .. servo16_raw (9-16: MAVLink 2 extensions)
UINT32_WRAP = 1 << 32
CLOCK_RESTART_MS = 1000               # time_boot_ms stepping back more than this: a restart
MIN_ACTUAL_SAMPLES = 2
FOUND_LIST_LENGTH = 8                 # message kinds named in a PlotError
NO_TRUTH_NOTE = "a .tlog holds no truth:\nthe vehicle's estimate is drawn as the actual"

USED_TYPES = ("LOCAL_POSITION_NED", "ATTITUDE", "HEARTBEAT", "POSITION_TARGET_LOCAL_NED",
              "ATTITUDE_TARGET", "SERVO_OUTPUT_RAW")


def is_tlog(path) -> bool:
    return Path(path).suffix.lower() == TLOG_SUFFIX


def system_id_of(instance: int) -> int:
    """MAVLink system id of autopilot instance i (contract/ports.py: 1 + i)."""
    return ports.system_id(instance)


def _finite(msg, *names: str) -> list[float]:
    values = [getattr(msg, name) for name in names]
    for name, value in zip(names, values):
        if not math.isfinite(value):
            raise Malformed(name)
    return [float(v) for v in values]


def _local_position(msg) -> list[float]:
    return _finite(msg, "x", "y", "z")


def _attitude(msg) -> list[float]:
    return _finite(msg, "roll", "pitch", "yaw")


def _position_target(msg) -> list[float]:
    if msg.coordinate_frame != MAV_FRAME_LOCAL_NED:
        raise Malformed("coordinate_frame")
    held = [name for name, bit in zip("xyz", POSITION_TARGET_IGNORE_XYZ)
            if not msg.type_mask & bit]         # an ignored axis may carry anything, even NaN
    _finite(msg, *held)
    return [float(getattr(msg, name)) if name in held else math.nan for name in "xyz"]


def _attitude_target(msg) -> list[float]:
    if msg.type_mask & ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE:
        return [math.nan] * 3
    q = np.array([float(v) for v in msg.q])
    norm = float(np.linalg.norm(q))
    if not math.isfinite(norm) or norm < MIN_QUATERNION_NORM:
        raise Malformed("q")
    return [float(v) for v in euler_from_q_wxyz(q / norm)[0]]


def _servo_outputs(msg) -> list[float]:
    if msg.port != 0:
        raise Malformed("port")
    return [float(getattr(msg, f"servo{k}_raw", 0)) for k in range(1, SERVO_CHANNELS + 1)]


EXTRACTORS = {"LOCAL_POSITION_NED": _local_position, "ATTITUDE": _attitude,
              "POSITION_TARGET_LOCAL_NED": _position_target,
              "ATTITUDE_TARGET": _attitude_target, "SERVO_OUTPUT_RAW": _servo_outputs}


@dataclass
class TlogScan:
    """What one pass over a .tlog found for one system / component."""
    path: Path
    system_id: int
    component_id: int
    size_bytes: int
    parsed_bytes: int = 0                 # bytes of records that parsed (timestamp + frame)
    found: Counter = field(default_factory=Counter)       # ((sysid, compid), type) -> messages
    rows: dict = field(default_factory=lambda: {t: [] for t in USED_TYPES})   # type -> rows
    unusable: Counter = field(default_factory=Counter)    # "TYPE field" -> skipped messages
    clock_restarts: int = 0
    _last_boot_ms: int | None = None
    _last_servo_us: int | None = None
    _servo_wraps: int = 0
    _untimed_heartbeats: list = field(default_factory=list)

    @property
    def skipped_bytes(self) -> int:
        return max(0, self.size_bytes - self.parsed_bytes)

    def own_count(self, kind: str) -> int:
        return self.found[((self.system_id, self.component_id), kind)]

    def add(self, msg, record_bytes: int) -> None:
        kind = msg.get_type()
        self.parsed_bytes += record_bytes
        source = (msg.get_srcSystem(), msg.get_srcComponent())
        self.found[(source, kind)] += 1
        if source != (self.system_id, self.component_id):
            return
        boot_ms = getattr(msg, "time_boot_ms", None)
        if boot_ms is not None:
            self._advance_clock(int(boot_ms))
        if kind in USED_TYPES:
            self._add_own(kind, msg)

    def _advance_clock(self, boot_ms: int) -> None:
        """The vehicle's clock from any of its timed messages; untimed heartbeats before the
        first one take its time."""
        if self._last_boot_ms is None:
            self.rows["HEARTBEAT"] = [(boot_ms / 1000.0, a) for a in self._untimed_heartbeats]
            self._untimed_heartbeats = []
        elif boot_ms < self._last_boot_ms - CLOCK_RESTART_MS:
            self.clock_restarts += 1
        self._last_boot_ms = boot_ms

    def _add_own(self, kind: str, msg) -> None:
        if kind == "HEARTBEAT":
            armed = bool(msg.base_mode & MAV_MODE_FLAG_SAFETY_ARMED)
            if self._last_boot_ms is None:
                self._untimed_heartbeats.append(armed)
            else:
                self.rows[kind].append((self._last_boot_ms / 1000.0, armed))
            return
        try:
            values = EXTRACTORS[kind](msg)
        except Malformed as bad:
            self.unusable[f"{kind} {bad.args[0]}"] += 1
            return
        if kind == "SERVO_OUTPUT_RAW":
            t_s = self._servo_time_s(int(msg.time_usec))
        else:
            t_s = msg.time_boot_ms / 1000.0
        self.rows[kind].append((t_s, values))

    def _servo_time_s(self, t_us: int) -> float:
        """SERVO_OUTPUT_RAW's uint32 microseconds since boot, unwrapped, in s."""
        if self._last_servo_us is not None and t_us < self._last_servo_us - UINT32_WRAP // 2:
            self._servo_wraps += 1
        self._last_servo_us = t_us
        return (t_us + self._servo_wraps * UINT32_WRAP) / 1e6


def _read_bytes(path: Path) -> bytes:
    data = read_file_bytes(path)
    if not data:
        raise RecordingError(f"{path} is empty")
    return data


def scan_tlog(path, system_id: int, component_id: int = AUTOPILOT_COMPONENT_ID) -> TlogScan:
    """One pass over the file; RecordingError for a missing, unreadable or empty file."""
    path = Path(path)
    data = _read_bytes(path)
    scan = TlogScan(path, system_id, component_id, len(data))
    for _offset, record_bytes, msg in tlog_messages(data):
        scan.add(msg, record_bytes)
    return scan


def _series(rows: list, width: int) -> Series:
    if not rows:
        return Series.empty(width)
    return Series(np.array([r[0] for r in rows], dtype=float),
                  np.array([r[1] for r in rows], dtype=float).reshape(len(rows), width))


def _found_text(scan: TlogScan) -> str:
    if not scan.found:
        return "no MAVLink message parsed"
    items = [f"{kind} x{n} from {sysid}/{compid}"
             for ((sysid, compid), kind), n in scan.found.most_common(FOUND_LIST_LENGTH)]
    more = len(scan.found) - FOUND_LIST_LENGTH
    return ", ".join(items) + (f" and {more} more kinds" if more > 0 else "")


def _motor_commands(scan: TlogScan) -> MotorCommands | None:
    servo = _series(scan.rows["SERVO_OUTPUT_RAW"], SERVO_CHANNELS)
    if not len(servo):
        return None
    used = [k for k in range(SERVO_CHANNELS) if np.any(servo.values[:, k] != 0)]
    if not used:
        return None
    return MotorCommands(Series(servo.t_s, servo.values[:, used]), "servo output PWM (us)",
                         [f"servo{k + 1}" for k in used])


def _skipped_text(scan: TlogScan) -> str:
    return f"{scan.skipped_bytes} of {scan.size_bytes} bytes skipped (not a parseable record)"


def _notes(scan: TlogScan, pos: Series, att: Series) -> list[str]:
    times = np.concatenate([pos.t_s, att.t_s])
    lines = [f"sim time {times.min():.2f} .. {times.max():.2f} s (time_boot_ms)",
             f"system {scan.system_id} component {scan.component_id}:"]
    lines += [f"  {kind:<26} {scan.own_count(kind):7d}" for kind in USED_TYPES]
    if len(pos):
        lines.append(f"max height {np.max(-pos.values[:, 2]):.2f} m (estimate)")
    others = sorted({src for (src, _kind) in scan.found if src != (scan.system_id,
                                                                     scan.component_id)})
    if others:
        lines.append("other sources: " + ", ".join(f"{s}/{c}" for s, c in others))
    lines.append(_skipped_text(scan))
    lines += [f"{n} {name} unusable, skipped" for name, n in sorted(scan.unusable.items())]
    if scan.clock_restarts:
        lines.append(f"time_boot_ms stepped back {scan.clock_restarts} times (restarts)")
    return lines


def flight_from_tlog(path, instance: int = 0) -> FlightData:
    """The flight of autopilot `instance` in a .tlog; RecordingError for a missing or empty
    file, PlotError when it has neither LOCAL_POSITION_NED nor ATTITUDE of the vehicle."""
    path = Path(path)
    system_id = system_id_of(instance)
    scan = scan_tlog(path, system_id)
    pos = _series(scan.rows["LOCAL_POSITION_NED"], 3)
    att = _series(scan.rows["ATTITUDE"], 3)
    if len(pos) < MIN_ACTUAL_SAMPLES and len(att) < MIN_ACTUAL_SAMPLES:
        raise PlotError(f"{path}: no LOCAL_POSITION_NED or ATTITUDE of system {system_id} "
                        f"component {AUTOPILOT_COMPONENT_ID} (instance {instance}) to plot; "
                        f"found: {_found_text(scan)}; {_skipped_text(scan)}")
    armed_rows = scan.rows["HEARTBEAT"]
    warnings = [_skipped_text(scan)] if scan.skipped_bytes else []
    return FlightData(
        title=f"instance {instance} (system {system_id}): {path.name}",
        actual=Track("estimate", pos, att),
        estimate=None,
        armed=Series(np.array([r[0] for r in armed_rows], dtype=float),
                     np.array([r[1] for r in armed_rows], dtype=bool)),
        pos_sp_ned_m=_series(scan.rows["POSITION_TARGET_LOCAL_NED"], 3),
        euler_sp_rad=_series(scan.rows["ATTITUDE_TARGET"], 3),
        rotor_speed_rad_s=Series.empty(0),
        motor_commands=_motor_commands(scan),
        no_truth_note=NO_TRUTH_NOTE,
        notes=_notes(scan, pos, att),
        warnings=warnings,
    )
