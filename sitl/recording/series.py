"""Arrays of one instance's telemetry out of a recording, for plotting."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sitl.recording.reader import Recording

TRUTH_KEY = "sitl/{instance}/truth"             # sitl/keys.py truth_key()
ESTIMATE_KEY = "autopilot/{instance}/estimate"  # autopilot/keys.py estimate_key()
AUTOPILOT_STATUS_KEY = "autopilot/{instance}/status"  # autopilot/keys.py status_key()


@dataclass
class StateSeries:
    """Time-ordered state samples of one publisher (truth or estimate)."""
    t_s: np.ndarray               # (N,) sim time, s (time_usec / 1e6)
    pos_ned_m: np.ndarray         # (N, 3) m, NED
    euler_rad: np.ndarray         # (N, 3) roll, pitch, yaw, rad (ZYX of q_wxyz FRD -> NED)
    rotor_rad_s: np.ndarray       # (N, k) rad/s (k = 0 for the estimate)
    armed: np.ndarray             # (N,) bool (False where the payload has no armed field)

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


def _usable(payload) -> bool:
    if not isinstance(payload, dict):
        return False
    try:
        return (isinstance(payload["time_usec"], int) and len(payload["pos_ned_m"]) == 3
                and len(payload["q_wxyz"]) == 4)
    except (KeyError, TypeError):
        return False


def state_series(recording: Recording, key: str) -> StateSeries:
    """The samples of `key` that carry time_usec, pos_ned_m and q_wxyz, sorted by time."""
    payloads = [p for p in recording.payloads(key) if _usable(p)]
    payloads.sort(key=lambda p: p["time_usec"])
    n = len(payloads)
    rotor_count = max((len(p.get("rotor_rad_s") or ()) for p in payloads), default=0)
    rotors = np.full((n, rotor_count), np.nan)
    for row, p in enumerate(payloads):
        values = p.get("rotor_rad_s") or ()
        rotors[row, :len(values)] = values
    return StateSeries(
        t_s=np.array([p["time_usec"] for p in payloads], dtype=np.int64) / 1e6,
        pos_ned_m=np.array([p["pos_ned_m"] for p in payloads], dtype=float).reshape(n, 3),
        euler_rad=euler_from_q_wxyz(np.array([p["q_wxyz"] for p in payloads], dtype=float)),
        rotor_rad_s=rotors,
        armed=np.array([bool(p.get("armed", False)) for p in payloads], dtype=bool),
    )
