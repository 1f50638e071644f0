"""Records timed samples from Zenoh: a simulator's ground truth, an autopilot's estimate.

Both `sitl/{i}/truth` (docs/hil.md) and `autopilot/{i}/estimate` (docs/commander.md) are JSON
objects with `time_usec` (simulation time) and `pos_ned_m`; the truth also has `on_ground`,
`vel_ned_m_s`, `q_wxyz` and `omega_frd_rad_s`. PositionRecorder / TruthRecorder keep the position;
TruthStateRecorder keeps the whole state. A malformed sample is counted (`bad_samples`), never kept.
"""

from __future__ import annotations

import json
import math
import threading
from typing import Any, NamedTuple

import numpy as np

from contract import sitl_keys as keys


class PositionRecorder:
    """Subscribes to `key` and keeps (time_usec, pos_ned_m, on_ground) samples."""

    def __init__(self, session: Any, key: str):
        self.key = key
        self._lock = threading.Lock()
        self._t_us: list[int] = []
        self._pos_ned_m: list[list[float]] = []
        self._on_ground: list[bool] = []
        self.bad_samples = 0
        self._subscriber = session.declare_subscriber(self.key, self._on_sample)

    def _on_sample(self, sample: Any) -> None:
        try:
            truth = json.loads(sample.payload.to_bytes())
            t_us = int(truth["time_usec"])
            pos = [float(v) for v in truth["pos_ned_m"]]
            on_ground = bool(truth.get("on_ground", False))
            if len(pos) != 3:
                raise ValueError("pos_ned_m is not 3 numbers")
        except (ValueError, KeyError, TypeError, UnicodeDecodeError):
            self.bad_samples += 1
            return
        with self._lock:
            self._t_us.append(t_us)
            self._pos_ned_m.append(pos)
            self._on_ground.append(on_ground)

    @property
    def count(self) -> int:
        with self._lock:
            return len(self._t_us)

    def latest(self) -> tuple[int, list[float], bool] | None:
        with self._lock:
            if not self._t_us:
                return None
            return self._t_us[-1], list(self._pos_ned_m[-1]), self._on_ground[-1]

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t_s (N,), pos_ned_m (N, 3), on_ground (N,)) copies of everything recorded so far."""
        with self._lock:
            t_s = np.asarray(self._t_us, dtype=np.int64) / 1e6
            pos = np.asarray(self._pos_ned_m, dtype=float).reshape(-1, 3)
            on_ground = np.asarray(self._on_ground, dtype=bool)
        return t_s, pos, on_ground

    def close(self) -> None:
        try:
            self._subscriber.undeclare()
        except Exception:  # session already closed: nothing left to release
            pass


class TruthRecorder(PositionRecorder):
    """Ground truth of simulator `instance` (sitl/{instance}/truth)."""

    def __init__(self, session: Any, instance: int):
        super().__init__(session, keys.truth_key(instance))


class TruthRow(NamedTuple):
    t_s: float                      # simulation time
    pos_ned_m: np.ndarray           # (3,) NED, m
    vel_ned_m_s: np.ndarray         # (3,) NED, m/s
    q_wxyz: np.ndarray              # (4,) q_ned_frd
    omega_frd_rad_s: np.ndarray     # (3,) body rates
    on_ground: bool


def _vector(value: Any, size: int) -> np.ndarray:
    v = np.asarray([float(x) for x in value])
    if v.shape != (size,):
        raise ValueError(f"expected {size} numbers, got {len(v)}")
    return v


class TruthStateRecorder:
    """The whole ground truth of simulator `instance`, one TruthRow per sample."""

    def __init__(self, session: Any, instance: int) -> None:
        self._lock = threading.Lock()
        self.rows: list[TruthRow] = []
        self.bad_samples = 0
        self._subscriber = session.declare_subscriber(keys.truth_key(instance), self._on_sample)

    def _on_sample(self, sample: Any) -> None:
        try:
            truth = json.loads(sample.payload.to_bytes())
            row = TruthRow(int(truth["time_usec"]) / 1e6, _vector(truth["pos_ned_m"], 3),
                           _vector(truth["vel_ned_m_s"], 3), _vector(truth["q_wxyz"], 4),
                           _vector(truth["omega_frd_rad_s"], 3), bool(truth.get("on_ground", False)))
        except (ValueError, KeyError, TypeError, UnicodeDecodeError):
            self.bad_samples += 1
            return
        with self._lock:
            self.rows.append(row)

    def latest(self) -> TruthRow | None:
        with self._lock:
            return self.rows[-1] if self.rows else None

    @property
    def t_s(self) -> float:
        """Simulation time of the latest sample (NaN before one)."""
        row = self.latest()
        return math.nan if row is None else row.t_s

    @property
    def pos_ned_m(self) -> np.ndarray:
        """The latest position (NaN before one)."""
        row = self.latest()
        return np.full(3, math.nan) if row is None else row.pos_ned_m

    def since(self, t_s: float) -> list[TruthRow]:
        """The rows at or after simulation time t_s."""
        with self._lock:
            return [r for r in self.rows if r.t_s >= t_s]

    def close(self) -> None:
        try:
            self._subscriber.undeclare()
        except Exception:  # session already closed: nothing left to release
            pass

