"""Two checks on the GPS data itself, beyond EKF2's fix-quality checks, for a receiver that lies
consistently enough to pass the innovation gates (ours; PX4 EKF2 has neither in flight):

- stale: the same fix (latitude, longitude, altitude and velocity, to the bit) STALE_FIXES times
  in a row while in the air. A real receiver's noise never repeats; a stuck one (the injected GPS
  STUCK) pins the estimate while the vehicle drifts unseen, the accelerometer's reading learnt as
  bias. The idea is PX4's sensor DataValidator's stale-data check (src/lib/sensor/data_validator,
  VALUE_EQUAL_COUNT); on the ground it is not applied, a noise-free simulation at rest repeats
  its fixes. In the air a noise-free simulation holding its point to the centimetre could repeat
  a fix for a second too: with `sitl run --no-noise`, expect a position loss in a long calm hover.
- moving without moving: over each WINDOW_US the GPS displacement (north, east) against the
  integral of the GPS velocity; a difference beyond INCONSISTENT_M (a receiver reporting a speed
  its positions do not show, the injected GPS WRONG's velocity offset) fails the fix. A spoofer
  ramping the position with the matching velocity passes, as it passes PX4's gates.
A failing fix is not fused; the estimator then needs EKF2_REQ_GPS_H of passing fixes again.
"""
from __future__ import annotations

import math
from collections import deque

STALE_FIXES = 10               # identical fixes in a row (1 s at 10 Hz)
WINDOW_US = 1_000_000          # the consistency window, sim us
INCONSISTENT_M = 3.0           # displacement minus integrated velocity beyond this fails (GPS noise ~0.5 m)
_MAX_FIXES = 64


class GpsDataChecks:
    def __init__(self) -> None:
        self._last: tuple | None = None
        self._repeats = 0
        self._fixes: deque = deque(maxlen=_MAX_FIXES)   # (t_us, north_m, east_m, vn_m_s, ve_m_s)
        self.problem: str | None = None                 # why the last fix failed, None: it passed

    def reset(self) -> None:
        self.__init__()

    def check(self, t_us: int, raw: tuple, north_m: float, east_m: float, vn_m_s: float, ve_m_s: float,
              in_air: bool) -> bool:
        """One fix: raw = (lat, lon, alt, vn, ve, vd) as received; north/east in the local frame (m).
        True when it passes both checks."""
        self._repeats = self._repeats + 1 if raw == self._last else 0
        self._last = raw
        self._fixes.append((int(t_us), north_m, east_m, vn_m_s, ve_m_s))
        if in_air and self._repeats >= STALE_FIXES - 1:
            self.problem = f"GPS data stale: the same fix {self._repeats + 1} times"
            return False
        error_m = self._window_error_m(t_us)
        if error_m > INCONSISTENT_M:
            self.problem = f"GPS velocity and position disagree by {error_m:.1f} m over {WINDOW_US / 1e6:g} s"
            return False
        self.problem = None
        return True

    def _window_error_m(self, t_us: int) -> float:
        """|GPS displacement - integrated GPS velocity| over the last WINDOW_US (0 before a full window)."""
        fixes = self._fixes
        start = next((i for i in range(len(fixes) - 1, -1, -1) if t_us - fixes[i][0] >= WINDOW_US), None)
        if start is None:
            return 0.0
        dn = de = 0.0
        for k in range(start, len(fixes) - 1):
            dt_s = (fixes[k + 1][0] - fixes[k][0]) * 1e-6
            dn += 0.5 * (fixes[k][3] + fixes[k + 1][3]) * dt_s
            de += 0.5 * (fixes[k][4] + fixes[k + 1][4]) * dt_s
        first, last = fixes[start], fixes[-1]
        return math.hypot(last[1] - first[1] - dn, last[2] - first[2] - de)
