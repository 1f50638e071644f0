"""Navigation error of a flight: where the simulator says the vehicle was (ground truth) minus
where the autopilot believed it was (its estimate), both as geodetic positions on Zenoh
(`sitl/{i}/truth` and `autopilot/{i}/estimate` carry `time_usec`, `lat_deg`, `lon_deg`, `alt_m`
AMSL), so that neither local frame's origin enters. The demo prints it beside the control error
(the estimate about its setpoint, from LOCAL_POSITION_NED): together they say whether a hover
figure measured against truth comes from the controller or from the sensors.

The difference is taken at the estimate's times with the truth interpolated linearly in sim time,
in metres north / east of the truth point (PX4's map projection, contract/map_projection.py) and
up, over a window of sim time.
"""
from __future__ import annotations

import json
import math
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np

from contract.map_projection import project


class GeodeticRecorder:
    """Subscribes to `key` and keeps (time_usec, lat_deg, lon_deg, alt_m) of every well-formed,
    finite sample; the others are counted in `bad_samples`."""

    def __init__(self, session: Any, key: str) -> None:
        self.key = key
        self._lock = threading.Lock()
        self._rows: list[tuple[float, float, float, float]] = []
        self.bad_samples = 0
        self._subscriber = session.declare_subscriber(key, self._on_sample)

    def _on_sample(self, sample: Any) -> None:
        try:
            data = json.loads(sample.payload.to_bytes())
            row = (int(data["time_usec"]) / 1e6, float(data["lat_deg"]), float(data["lon_deg"]), float(data["alt_m"]))
        except (ValueError, KeyError, TypeError, UnicodeDecodeError):
            self.bad_samples += 1
            return
        if not math.isfinite(sum(row)):
            self.bad_samples += 1
            return
        with self._lock:
            self._rows.append(row)

    def rows(self) -> np.ndarray:
        """(N, 4): t_s (sim time), lat_deg, lon_deg, alt_m; a copy."""
        with self._lock:
            return np.asarray(self._rows, dtype=float).reshape(-1, 4)

    def close(self) -> None:
        try:
            self._subscriber.undeclare()
        except Exception:  # session already closed: nothing left to release
            pass


@dataclass(frozen=True)
class NavigationError:
    rms_horizontal_m: float   # RMS of the horizontal distance truth - estimate over the window
    rms_vertical_m: float     # RMS of the altitude difference truth - estimate
    max_horizontal_m: float
    samples: int

    def line(self, window: str) -> str:
        return (f"navigation error (truth - estimate, {window}): RMS horizontal {self.rms_horizontal_m:.3f} m, "
                f"vertical {self.rms_vertical_m:.3f} m, max horizontal {self.max_horizontal_m:.3f} m "
                f"({self.samples} samples)")


def navigation_error(truth_rows: np.ndarray, estimate_rows: np.ndarray, start_s: float,
                     end_s: float) -> NavigationError | None:
    """Truth minus estimate over [start_s, end_s] of sim time (rows as GeodeticRecorder.rows);
    None when no estimate sample of the window lies within the truth's time span."""
    if len(truth_rows) < 2 or len(estimate_rows) == 0:
        return None
    t_truth = truth_rows[:, 0]
    order = np.argsort(t_truth, kind="stable")
    truth_rows, t_truth = truth_rows[order], t_truth[order]
    t_est = estimate_rows[:, 0]
    inside = (t_est >= start_s) & (t_est <= end_s) & (t_est >= t_truth[0]) & (t_est <= t_truth[-1])
    est = estimate_rows[inside]
    if len(est) == 0:
        return None
    lat = np.interp(est[:, 0], t_truth, truth_rows[:, 1])
    lon = np.interp(est[:, 0], t_truth, truth_rows[:, 2])
    alt = np.interp(est[:, 0], t_truth, truth_rows[:, 3])
    horizontal = np.array([math.hypot(*project(la, lo, e_la, e_lo))
                           for la, lo, e_la, e_lo in zip(lat, lon, est[:, 1], est[:, 2])])
    vertical = alt - est[:, 3]
    return NavigationError(float(np.sqrt(np.mean(horizontal ** 2))), float(np.sqrt(np.mean(vertical ** 2))),
                           float(horizontal.max()), len(est))
