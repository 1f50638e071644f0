"""GPS receiver: 10 Hz fixes with latency, Gauss-Markov plus white position error, velocity error.

Every sensor step the true position and velocity are recorded. When sim time reaches a fix
boundary (multiples of ``period_us``), the receiver reports the truth of ``latency_us`` earlier,
linearly interpolated between the recorded steps around it, with errors added:
- position, per NED axis: a Gauss-Markov error (stepped fix to fix) plus white noise;
- velocity, per NED axis: a Gauss-Markov error (white noise when its correlation time is 0).
Ground speed and course over ground come from the noisy velocity. Reported accuracy (eph, epv),
fix type and satellite count are constants from ``GpsParams``. Figures and sources there.

``Gps.interference`` (a ``GpsInterference``) is what the world does to the signal (the fault
injector, sitl/faults/, sets it): a jammed receiver reports no fix; a spoofed one reports a
position and velocity moved by the spoofer's offsets. The errors above advance at every fix
either way, so the noise after an interference is the noise a clean run has at that time.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from sitl.geo import GeoPoint, ned_to_geodetic
from sitl.sensors.noise import NormalStream, gauss_markov_coefficients
from sitl.sensors.params import GpsParams
from sitl.sensors.samples import GpsSample

_TWO_PI = 2.0 * math.pi
GPS_FIX_TYPE_NO_FIX = 1   # MAVLink GPS_FIX_TYPE: "no position information, GPS is connected"
# m: eph / epv without a fix; PX4 SensorGpsSim.cpp reports 100 m for both when it has no fix
NO_FIX_ACCURACY_M = 100.0


class GpsInterference:
    """What jamming and spoofing do to the receiver's fixes (sitl/faults/ writes it).

    jammed: no fix (HIL_GPS fix type NO_FIX, no satellites, eph/epv NO_FIX_ACCURACY_M, the last
    reported position held, velocity unknown). offset_ned_m / vel_offset_ned_m_s: added to the
    position (m NED, before the geodetic conversion, so lat, lon and alt move together) and to
    the velocity (m/s NED) of every fix while not jammed.
    """

    __slots__ = ("jammed", "offset_ned_m", "vel_offset_ned_m_s")

    def __init__(self) -> None:
        self.jammed = False
        self.offset_ned_m = [0.0, 0.0, 0.0]
        self.vel_offset_ned_m_s = [0.0, 0.0, 0.0]

    def clear(self) -> None:
        self.jammed = False
        self.offset_ned_m[:] = (0.0, 0.0, 0.0)
        self.vel_offset_ned_m_s[:] = (0.0, 0.0, 0.0)


class Gps:
    """A GPS receiver fed with truth every sensor step."""

    __slots__ = (
        "_params",
        "_home",
        "_stream",
        "_history",
        "_next_fix_us",
        "_last_fix_us",
        "_last_t_us",
        "_error_ned_m",
        "_vel_error_ned_m_s",
        "_dt_us",
        "_phi",
        "_step_h_m",
        "_step_v_m",
        "_vel_phi",
        "_vel_step_ned_m_s",
        "_last_geodetic",
        "interference",
    )

    def __init__(self, params: GpsParams, home: GeoPoint, stream: NormalStream | None) -> None:
        self._params = params
        self._home = home
        self._stream = stream
        self._error_ned_m = [0.0, 0.0, 0.0]  # Gauss-Markov position error, survives reset()
        self._vel_error_ned_m_s = [0.0, 0.0, 0.0]  # Gauss-Markov velocity error, survives reset()
        self._dt_us = 0
        self._phi = 1.0
        self._step_h_m = 0.0
        self._step_v_m = 0.0
        self._vel_phi = 0.0
        self._vel_step_ned_m_s = (0.0, 0.0, 0.0)
        self._last_geodetic = (home.lat_deg, home.lon_deg, home.alt_m)   # the last fix reported
        self.interference = GpsInterference()
        self.reset()

    def reset(self) -> None:
        """Forget the recorded truth and the fix schedule (sim time may restart)."""
        # entries: (t_us, north, east, down, v_north, v_east, v_down); oldest first
        self._history: deque[tuple] = deque()
        self._next_fix_us: int | None = None
        self._last_fix_us: int | None = None
        self._last_t_us: int | None = None

    @property
    def position_error_ned_m(self) -> np.ndarray:
        """Current Gauss-Markov part of the position error, NED, m."""
        return np.array(self._error_ned_m)

    def record(self, t_us: int, pos_ned_m, vel_ned_m_s) -> GpsSample | None:
        """Record the truth at ``t_us``; return a fix if a fix boundary was reached, else None."""
        last = self._last_t_us
        if last is not None and t_us <= last:
            raise ValueError(f"GPS sample time must increase: t_us {t_us} after {last}")
        n, e, d = pos_ned_m  # unpacked into scalars: the history never refers to the caller's
        vn, ve, vd = vel_ned_m_s  # arrays, which may be views the next step overwrites
        history = self._history
        history.append((t_us, n, e, d, vn, ve, vd))
        self._last_t_us = t_us
        period = self._params.period_us
        target_us = t_us - self._params.latency_us
        # keep exactly one entry at or before the (ever increasing) latency target
        while len(history) >= 2 and history[1][0] <= target_us:
            history.popleft()
        if self._next_fix_us is None:
            self._next_fix_us = -(-t_us // period) * period  # first boundary at or after t
        if t_us < self._next_fix_us:
            return None
        self._next_fix_us = (t_us // period + 1) * period
        return self._fix(t_us, target_us)

    def _delayed_truth(self, target_us: int) -> tuple[int, list[float]]:
        """(time described, [n, e, d, vn, ve, vd]) at ``target_us``, held at the oldest record if earlier."""
        history = self._history
        first = history[0]
        if first[0] >= target_us or len(history) == 1:
            return first[0], list(first[1:])
        second = history[1]
        frac = (target_us - first[0]) / (second[0] - first[0])
        return target_us, [a + frac * (b - a) for a, b in zip(first[1:], second[1:])]

    def _step_errors(self, t_us: int) -> tuple[list[float], list[float]]:
        """Advance the errors to this fix; (position error NED m, velocity error NED m/s)."""
        stream = self._stream
        if stream is None:
            return [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        p = self._params
        dt_us = p.period_us if self._last_fix_us is None else t_us - self._last_fix_us
        if dt_us != self._dt_us:
            self._set_fix_interval(dt_us)
        g0, g1, g2, w0, w1, w2, u0, u1, u2 = stream.take(9)
        phi = self._phi
        err = self._error_ned_m
        err[0] = phi * err[0] + self._step_h_m * g0
        err[1] = phi * err[1] + self._step_h_m * g1
        err[2] = phi * err[2] + self._step_v_m * g2
        h, v = p.horizontal_white_sigma_m, p.vertical_white_sigma_m
        vel_phi = self._vel_phi
        sn, se, sd = self._vel_step_ned_m_s
        vel = self._vel_error_ned_m_s
        vel[0] = vel_phi * vel[0] + sn * u0
        vel[1] = vel_phi * vel[1] + se * u1
        vel[2] = vel_phi * vel[2] + sd * u2
        return [err[0] + h * w0, err[1] + h * w1, err[2] + v * w2], list(vel)

    def _set_fix_interval(self, dt_us: int) -> None:
        """The Gauss-Markov coefficients for fixes ``dt_us`` apart."""
        p = self._params
        self._dt_us = dt_us
        dt_s = dt_us * 1e-6
        tau_s = p.position_correlation_time_s
        self._phi, self._step_h_m = gauss_markov_coefficients(dt_s, tau_s, p.horizontal_drift_sigma_m)
        _, self._step_v_m = gauss_markov_coefficients(dt_s, tau_s, p.vertical_drift_sigma_m)
        tau_s = p.velocity_correlation_time_s   # 0: white, gauss_markov_coefficients' exact limit
        steps = [gauss_markov_coefficients(dt_s, tau_s, sigma) for sigma in p.velocity_sigma_ned_m_s]
        self._vel_phi = steps[0][0]
        self._vel_step_ned_m_s = tuple(step for _, step in steps)

    def _fix(self, t_us: int, target_us: int) -> GpsSample:
        measured_us, truth = self._delayed_truth(target_us)
        pos_err, vel_err = self._step_errors(t_us)
        self._last_fix_us = t_us
        interference = self.interference
        if interference.jammed:
            return self._no_fix(t_us, measured_us)
        offset = interference.offset_ned_m
        vel_offset = interference.vel_offset_ned_m_s
        lat_deg, lon_deg, alt_m = ned_to_geodetic(
            self._home, (truth[0] + pos_err[0] + offset[0], truth[1] + pos_err[1] + offset[1],
                         truth[2] + pos_err[2] + offset[2])
        )
        self._last_geodetic = (lat_deg, lon_deg, alt_m)
        vn = truth[3] + vel_err[0] + vel_offset[0]
        ve = truth[4] + vel_err[1] + vel_offset[1]
        vd = truth[5] + vel_err[2] + vel_offset[2]
        cog_rad = math.atan2(ve, vn) % _TWO_PI
        if cog_rad >= _TWO_PI:  # a tiny negative angle rounds up to 2 pi
            cog_rad = 0.0
        p = self._params
        return GpsSample(
            time_usec=t_us,
            lat_deg=lat_deg,
            lon_deg=lon_deg,
            alt_m=alt_m,
            vel_ned_m_s=np.array([vn, ve, vd]),
            ground_speed_m_s=math.hypot(vn, ve),
            cog_rad=cog_rad,
            eph_m=p.eph_m,
            epv_m=p.epv_m,
            fix_type=p.fix_type,
            satellites_visible=p.satellites_visible,
            measurement_time_usec=measured_us,
        )

    def _no_fix(self, t_us: int, measured_us: int) -> GpsSample:
        """A jammed receiver's report: no fix, the last position held, velocity unknown."""
        lat_deg, lon_deg, alt_m = self._last_geodetic
        return GpsSample(
            time_usec=t_us,
            lat_deg=lat_deg,
            lon_deg=lon_deg,
            alt_m=alt_m,
            vel_ned_m_s=np.zeros(3),
            ground_speed_m_s=math.nan,   # HIL_GPS vel 65535: unknown
            cog_rad=math.nan,            # HIL_GPS cog 65535: unknown
            eph_m=NO_FIX_ACCURACY_M,
            epv_m=NO_FIX_ACCURACY_M,
            fix_type=GPS_FIX_TYPE_NO_FIX,
            satellites_visible=0,
            measurement_time_usec=measured_us,
        )
