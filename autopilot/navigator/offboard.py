"""Offboard (PX4 OFFBOARD): fly the latest setpoint a companion computer streams, as PX4's
controllers take it. Facts from PX4 src/modules/mc_pos_control/MulticopterPositionControl.cpp and
PositionControl/PositionControl.cpp (v1.14).

- Position, velocity, acceleration, yaw and yaw rate go to the position controller as given, axis
  by axis (Setpoint: a NaN position flies the velocity; neither position nor velocity but an
  acceleration flies the acceleration); a NaN yaw with a yaw rate turns at that rate.
- PX4 PositionControl::_inputValid: every axis needs a position, velocity or acceleration, and
  north/east come in pairs for each; otherwise PX4 flies its failsafe setpoint (stop: zero
  velocity, generateFailsafeSetpoint). So does this task, with one log line per such stretch.
- On the ground the motors stay at idle until the setpoint asks to take off: a position above the
  vehicle, an upward velocity or an upward acceleration (mc_pos_control, offboard want_takeoff).
- An attitude or body-rate setpoint (SET_ATTITUDE_TARGET) is flown with its collective thrust by
  the attitude or rate controller (Setpoint.q_ned_frd / rate_frd_rad_s).
Local NED m, m/s, m/s^2, rad.
"""
from __future__ import annotations

import logging
import math

from autopilot.commander.offboard_signal import ATTITUDE, BODY_RATE, OffboardSetpoint, OffboardSignal
from autopilot.navigator.setpoint_writer import SetpointWriter
from autopilot.navigator.track import Track
from autopilot.setpoint import Setpoint

OFFBOARD = "offboard"

_log = logging.getLogger("autopilot.navigator")


def controls_every_axis(sp: OffboardSetpoint) -> bool:
    """PX4 PositionControl::_inputValid: each axis has a position, velocity or acceleration, and
    north/east are both set or both NaN in each of them."""
    vectors = (sp.pos_ned_m, sp.vel_ned_m_s, sp.acc_ned_m_s2)
    if any(math.isnan(v[0]) != math.isnan(v[1]) for v in vectors):
        return False
    return all(any(not math.isnan(v[axis]) for v in vectors) for axis in range(3))


def wants_takeoff(sp: OffboardSetpoint, pos_ned_m) -> bool:
    """The setpoint asks a landed vehicle to climb (PX4 mc_pos_control offboard want_takeoff)."""
    return (sp.pos_ned_m[2] < pos_ned_m[2] or sp.vel_ned_m_s[2] < 0.0 or sp.acc_ned_m_s2[2] < 0.0)   # NaN: False


class OffboardTask:
    phase = OFFBOARD

    def __init__(self, track: Track, out: SetpointWriter) -> None:
        self._track = track
        self._out = out
        self._signal = OffboardSignal()
        self._stopped = False       # flying PX4's failsafe setpoint for an invalid one

    def start(self, signal: OffboardSignal, yaw_rad: float) -> None:
        """Fly signal.latest from now on; yaw_rad is held while a setpoint leaves it free."""
        self._signal = signal
        self._track.yaw_rad = yaw_rad
        self._stopped = False

    def fly(self, pos_ned_m, landed: bool) -> Setpoint:
        sp = self._signal.latest
        out = self._out
        if sp is None:
            return out.fill(math.nan, math.nan, math.nan, 0.0, 0.0, 0.0, self._track.yaw_rad)
        kind = sp.kind
        if kind in (ATTITUDE, BODY_RATE):
            return out.fill_inner_loop(sp.q_ned_frd if kind == ATTITUDE else (math.nan,) * 4, sp.rate_frd_rad_s,
                                       sp.thrust, sp.yawspeed_rad_s)
        if not controls_every_axis(sp):
            if not self._stopped:
                _log.warning("offboard setpoint does not set every axis (or sets one of north/east): stopping "
                             "(PX4 PositionControl's failsafe setpoint)")
            self._stopped = True
            return out.fill(math.nan, math.nan, math.nan, 0.0, 0.0, 0.0, self._track.yaw_rad)
        self._stopped = False
        if landed and not wants_takeoff(sp, pos_ned_m):
            return out.idle()
        p, v = sp.pos_ned_m, sp.vel_ned_m_s
        return out.fill(p[0], p[1], p[2], v[0], v[1], v[2], sp.yaw_rad, acc_ned_m_s2=sp.acc_ned_m_s2,
                        yawspeed_rad_s=sp.yawspeed_rad_s)
