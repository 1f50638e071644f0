"""Arrays of one instance's telemetry out of a recording, for plotting.

Payload fields are checked one by one: a sample whose needed fields are missing, of the wrong
type, null or not finite is skipped and counted by the field that failed (`SkipCounts`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fleet.recording.reader import Recording

MAX_TIME_USEC = (1 << 63) - 1   # int64, the arrays' time type
MIN_QUATERNION_NORM = 1e-6      # a shorter q_wxyz has no direction: the sample is skipped


class Malformed(Exception):
    """A payload field is missing or unusable; args[0] names the field."""


@dataclass
class SkipCounts:
    """Payloads of one key: how many were seen, and the skipped ones by the field that failed."""
    key: str
    seen: int = 0
    skipped: dict[str, int] = field(default_factory=dict)

    def skip(self, field_name: str) -> None:
        self.skipped[field_name] = self.skipped.get(field_name, 0) + 1

    @property
    def used(self) -> int:
        return self.seen - sum(self.skipped.values())

    def summary(self) -> str:
        """'<key>: N used' plus ', M skipped (field k, ...)' when any were skipped."""
        text = f"{self.key}: {self.used} used"
        if self.skipped:
            detail = ", ".join(f"{name} {n}" for name, n in sorted(self.skipped.items()))
            text += f", {sum(self.skipped.values())} skipped ({detail})"
        return text


@dataclass
class Series:
    """Samples of one quantity over sim time."""
    t_s: np.ndarray               # (N,) sim time, s
    values: np.ndarray            # (N, k), or (N,) for a flag

    def __len__(self) -> int:
        return int(self.t_s.size)

    @classmethod
    def empty(cls, width: int) -> "Series":
        return cls(np.zeros(0), np.zeros((0, width)))


@dataclass
class StateSeries:
    """Time-ordered state samples of one publisher (truth or estimate)."""
    t_s: np.ndarray               # (N,) sim time, s (time_usec / 1e6)
    pos_ned_m: np.ndarray         # (N, 3) m, NED
    euler_rad: np.ndarray         # (N, 3) roll, pitch, yaw, rad (ZYX of q_wxyz FRD -> NED)
    rotor_rad_s: np.ndarray       # (N, k) rad/s (k = 0 for the estimate)
    armed: np.ndarray             # (N,) bool (False where the payload has no armed field)
    counts: SkipCounts | None = None

    def __len__(self) -> int:
        return int(self.t_s.size)


def euler_from_q_wxyz(q_wxyz: np.ndarray) -> np.ndarray:
    """(N, 4) [w, x, y, z] body FRD -> NED -> (N, 3) roll, pitch, yaw (rad), ZYX Tait-Bryan."""
    q = np.asarray(q_wxyz, dtype=float).reshape(-1, 4)
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.column_stack([roll, pitch, yaw])


def is_number(value) -> bool:
    """An int or float (not a bool), finite as a float."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:          # an int beyond float range
        return False


def time_usec_of(payload: dict) -> int:
    """The payload's `time_usec`, an int in 0 .. MAX_TIME_USEC; Malformed('time_usec')
    otherwise."""
    t_us = payload.get("time_usec")
    if isinstance(t_us, bool) or not isinstance(t_us, int) or not 0 <= t_us <= MAX_TIME_USEC:
        raise Malformed("time_usec")
    return t_us


def vector_of(payload: dict, name: str, size: int | None, null_ok: bool = False) -> list[float]:
    """payload[name] as a list of `size` finite numbers (any length when size is None); with
    null_ok a null element becomes NaN. Malformed(name) otherwise."""
    values = payload.get(name)
    if not isinstance(values, (list, tuple)) or (size is not None and len(values) != size):
        raise Malformed(name)
    out = []
    for value in values:
        if value is None and null_ok:
            out.append(math.nan)
        elif is_number(value):
            out.append(float(value))
        else:
            raise Malformed(name)
    return out


def unit_quaternion_of(payload: dict, name: str) -> list[float]:
    """payload[name] as a normalised [w, x, y, z]; Malformed(name) for a zero-length one."""
    q = vector_of(payload, name, 4)
    norm = math.sqrt(sum(c * c for c in q))
    if norm < MIN_QUATERNION_NORM:
        raise Malformed(name)
    return [c / norm for c in q]


def checked_payloads(recording: Recording, key: str, check) -> tuple[list, SkipCounts]:
    """`check(payload)` of each payload of `key` that passes it (a Malformed skips the payload,
    counted by field), sorted by its first element (the time); and the counts."""
    counts = SkipCounts(key)
    rows = []
    for payload in recording.payloads(key):
        counts.seen += 1
        try:
            if not isinstance(payload, dict):
                raise Malformed("not an object")
            rows.append(check(payload))
        except Malformed as bad:
            counts.skip(bad.args[0])
    rows.sort(key=lambda row: row[0])
    return rows, counts


def _state_row(payload: dict) -> tuple:
    t_us = time_usec_of(payload)
    pos_ned_m = vector_of(payload, "pos_ned_m", 3)
    q_wxyz = unit_quaternion_of(payload, "q_wxyz")
    rotors = vector_of(payload, "rotor_rad_s", None) if "rotor_rad_s" in payload else []
    armed = payload.get("armed", False)
    if not isinstance(armed, bool):
        raise Malformed("armed")
    return t_us, pos_ned_m, q_wxyz, rotors, armed


def padded(rows: list[list[float]]) -> np.ndarray:
    """Rows of unequal length -> (N, longest) array, NaN where a row is short."""
    width = max((len(row) for row in rows), default=0)
    out = np.full((len(rows), width), np.nan)
    for i, row in enumerate(rows):
        out[i, :len(row)] = row
    return out


def state_series(recording: Recording, key: str) -> StateSeries:
    """The usable samples of `key` (time_usec, pos_ned_m, q_wxyz; rotor_rad_s and armed when
    present), sorted by time; `counts` says how many were skipped and why."""
    rows, counts = checked_payloads(recording, key, _state_row)
    n = len(rows)
    return StateSeries(
        t_s=np.array([r[0] for r in rows], dtype=np.int64) / 1e6,
        pos_ned_m=np.array([r[1] for r in rows], dtype=float).reshape(n, 3),
        euler_rad=euler_from_q_wxyz(np.array([r[2] for r in rows], dtype=float)),
        rotor_rad_s=padded([r[3] for r in rows]),
        armed=np.array([r[4] for r in rows], dtype=bool),
        counts=counts,
    )
