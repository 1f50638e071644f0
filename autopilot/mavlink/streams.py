"""Stream scheduling in simulation time.

One StreamScheduler per endpoint (rates are per link, as in PX4, and SET_MESSAGE_INTERVAL
changes only the link it arrived on). Each stream has an interval in microseconds of sim
time and a precomputed next-due time; `next_due_us` is the earliest of them, so a poll with
nothing due costs one integer comparison. A stream sends at most once per poll, so rates
above the poll rate (250 Hz, one poll per HIL_SENSOR) are capped at the poll rate.
"""
from __future__ import annotations

from typing import Mapping

from pymavlink.dialects.v20 import common as mavlink

NEVER_US = 1 << 62

# Default rates (Hz of sim time): PX4's MAVLINK_MODE_NORMAL, the mode of PX4 SITL's GCS link
# (PX4 src/modules/mavlink/mavlink_main.cpp, configure_streams_to_default). HEARTBEAT is
# PX4's fixed 1 Hz. SYSTEM_TIME is not in PX4's normal mode (1 Hz in its onboard mode); it
# is sent at 1 Hz here so every client can learn the vehicle's time.
NORMAL_RATES_HZ: Mapping[int, float] = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 15.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: 10.0,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 1.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 5.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 1.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 4.0,
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: 1.0,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 0.5,
    mavlink.MAVLINK_MSG_ID_ALTITUDE: 1.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_TARGET: 2.0,
    mavlink.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: 1.5,
    mavlink.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT: 1.0,   # PX4 mavlink_main.cpp, MAVLINK_MODE_NORMAL
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 1.0,      # PX4's SERVO_OUTPUT_RAW_0
    mavlink.MAVLINK_MSG_ID_ORBIT_EXECUTION_STATUS: 2.0,   # sent only while orbiting
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,       # PX4 mavlink_mission.h _slow_rate_limiter 1 Hz (and at once
                                                       # on a change: mission_protocol.py)
}

# PX4's MAVLINK_MODE_ONBOARD, the mode of PX4 SITL's API (offboard) link, same source; its
# "unlimited" GPS_RAW_INT (every fix) is the GPS rate here, 10 Hz.
ONBOARD_RATES_HZ: Mapping[int, float] = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 5.0,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 5.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 100.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: 50.0,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 30.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 50.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 10.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 10.0,
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: 1.0,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 0.5,
    mavlink.MAVLINK_MSG_ID_ALTITUDE: 10.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_TARGET: 10.0,
    mavlink.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: 10.0,
    mavlink.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT: 10.0,
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 10.0,
    mavlink.MAVLINK_MSG_ID_ORBIT_EXECUTION_STATUS: 5.0,   # sent only while orbiting
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,       # PX4's mission manager sends it at 1 Hz on every link
}

# "normal" is the default on both links: PX4's onboard rates cost about 5x more per simulated
# second, which matters at high speed factors; a client wanting them asks per message with
# SET_MESSAGE_INTERVAL, or the link is configured with the "onboard" profile.
STREAM_PROFILES: Mapping[str, Mapping[int, float]] = {"normal": NORMAL_RATES_HZ, "onboard": ONBOARD_RATES_HZ}
DEFAULT_RATES_HZ = NORMAL_RATES_HZ

STREAM_STAGGER_US = 2000   # first sends of the streams spread over polls, not one burst


def interval_us_from_rate(rate_hz: float) -> int:
    return 0 if rate_hz <= 0.0 else max(1, int(round(1e6 / rate_hz)))


class StreamScheduler:
    def __init__(self, rates_hz: Mapping[int, float] = DEFAULT_RATES_HZ) -> None:
        self._ids: tuple[int, ...] = tuple(rates_hz)
        self._slot: dict[int, int] = {mid: k for k, mid in enumerate(self._ids)}
        self._default_us: tuple[int, ...] = tuple(interval_us_from_rate(rates_hz[m]) for m in self._ids)
        self._interval_us: list[int] = list(self._default_us)     # 0 = stream off
        self._next_us: list[int] = [NEVER_US] * len(self._ids)
        self._started = False
        self.next_due_us = 0   # forces the first call to due() to initialise the schedule

    @property
    def message_ids(self) -> tuple[int, ...]:
        return self._ids

    def has_stream(self, msg_id: int) -> bool:
        return msg_id in self._slot

    def interval_us(self, msg_id: int) -> int:
        """Current interval in us (0 if the stream is off). KeyError if not a stream here."""
        return self._interval_us[self._slot[msg_id]]

    def set_interval(self, msg_id: int, interval_us: int, now_us: int) -> None:
        """SET_MESSAGE_INTERVAL semantics: -1 off, 0 default rate, >0 that interval (sim us)."""
        k = self._slot[msg_id]
        if interval_us == -1:
            self._interval_us[k] = 0
            self._next_us[k] = NEVER_US
        else:
            self._interval_us[k] = self._default_us[k] if interval_us == 0 else interval_us
            self._next_us[k] = now_us if self._interval_us[k] > 0 else NEVER_US
        self.next_due_us = min(self._next_us)

    def due(self, t_us: int) -> list[int]:
        """Message ids due at t_us (call when t_us >= next_due_us); schedules their next send."""
        if not self._started:
            self.restart(t_us)
        out: list[int] = []
        nexts = self._next_us
        for k, due_us in enumerate(nexts):
            if due_us <= t_us:
                out.append(self._ids[k])
                nxt = due_us + self._interval_us[k]
                nexts[k] = nxt if nxt > t_us else t_us + self._interval_us[k]
        self.next_due_us = min(nexts)
        return out

    def restart(self, t_us: int) -> None:
        """Start (or restart, when simulation time went backwards) the schedule at t_us."""
        self._started = True
        for k, interval in enumerate(self._interval_us):
            self._next_us[k] = t_us + k * STREAM_STAGGER_US if interval > 0 else NEVER_US
        self.next_due_us = min(self._next_us)
