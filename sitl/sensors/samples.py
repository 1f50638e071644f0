"""What the sensor suite hands to the HIL link: HIL_SENSOR fields and a GPS fix.

``HilSensorSample`` carries HIL_SENSOR's own units and field order (MAVLink common.xml,
message 107), so the link can pass it straight to the encoder. ``GpsSample`` is SI; the
link scales it to HIL_GPS (degE7, mm, cm/s, cm, cdeg).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

# HIL_SENSOR_UPDATED_FLAGS (MAVLink common.xml): which HIL_SENSOR fields carry fresh data.
HIL_SENSOR_UPDATED_XACC = 1 << 0
HIL_SENSOR_UPDATED_YACC = 1 << 1
HIL_SENSOR_UPDATED_ZACC = 1 << 2
HIL_SENSOR_UPDATED_XGYRO = 1 << 3
HIL_SENSOR_UPDATED_YGYRO = 1 << 4
HIL_SENSOR_UPDATED_ZGYRO = 1 << 5
HIL_SENSOR_UPDATED_XMAG = 1 << 6
HIL_SENSOR_UPDATED_YMAG = 1 << 7
HIL_SENSOR_UPDATED_ZMAG = 1 << 8
HIL_SENSOR_UPDATED_ABS_PRESSURE = 1 << 9
HIL_SENSOR_UPDATED_DIFF_PRESSURE = 1 << 10
HIL_SENSOR_UPDATED_PRESSURE_ALT = 1 << 11
HIL_SENSOR_UPDATED_TEMPERATURE = 1 << 12
HIL_SENSOR_UPDATED_RESET = 1 << 31  # full reset of attitude/position/velocities was performed in sim

# Every field this suite refreshes on every sample: accelerometer, gyroscope, magnetometer and
# barometer. diff_pressure is left out: a multirotor has no airspeed sensor, and PX4 publishes
# an airspeed reading whenever that bit is set. The sum is 7167 (0x1BFF).
HIL_SENSOR_FIELDS_UPDATED = (
    HIL_SENSOR_UPDATED_XACC
    | HIL_SENSOR_UPDATED_YACC
    | HIL_SENSOR_UPDATED_ZACC
    | HIL_SENSOR_UPDATED_XGYRO
    | HIL_SENSOR_UPDATED_YGYRO
    | HIL_SENSOR_UPDATED_ZGYRO
    | HIL_SENSOR_UPDATED_XMAG
    | HIL_SENSOR_UPDATED_YMAG
    | HIL_SENSOR_UPDATED_ZMAG
    | HIL_SENSOR_UPDATED_ABS_PRESSURE
    | HIL_SENSOR_UPDATED_PRESSURE_ALT
    | HIL_SENSOR_UPDATED_TEMPERATURE
)


class HilSensorSample(NamedTuple):
    """One HIL_SENSOR message's worth of data, in HIL_SENSOR's units and field order."""

    time_usec: int  # us, simulation time
    xacc: float  # m/s^2, specific force along body x (FRD)
    yacc: float  # m/s^2, body y (FRD)
    zacc: float  # m/s^2, body z (FRD); about -9.81 at rest, level
    xgyro: float  # rad/s, angular rate about body x (FRD)
    ygyro: float  # rad/s, body y (FRD)
    zgyro: float  # rad/s, body z (FRD)
    xmag: float  # gauss, magnetic field along body x (FRD)
    ymag: float  # gauss, body y (FRD)
    zmag: float  # gauss, body z (FRD)
    abs_pressure: float  # hPa, static pressure
    diff_pressure: float  # hPa, differential (pitot) pressure; 0, no airspeed sensor
    pressure_alt: float  # m AMSL, altitude from the measured pressure
    temperature: float  # degC, air temperature at the barometer
    fields_updated: int  # HIL_SENSOR_UPDATED_FLAGS bitmask

    # The same data grouped by sensor, with the unit in the name.
    @property
    def accel_frd_m_s2(self) -> tuple[float, float, float]:
        return self.xacc, self.yacc, self.zacc

    @property
    def gyro_frd_rad_s(self) -> tuple[float, float, float]:
        return self.xgyro, self.ygyro, self.zgyro

    @property
    def mag_frd_gauss(self) -> tuple[float, float, float]:
        return self.xmag, self.ymag, self.zmag

    @property
    def abs_pressure_hpa(self) -> float:
        return self.abs_pressure

    @property
    def diff_pressure_hpa(self) -> float:
        return self.diff_pressure

    @property
    def pressure_alt_m(self) -> float:
        return self.pressure_alt

    @property
    def temperature_degc(self) -> float:
        return self.temperature


class GpsSample(NamedTuple):
    """One GPS fix, SI units; the link converts to HIL_GPS scaling."""

    time_usec: int  # us, simulation time the fix is delivered (its HIL_GPS time stamp)
    lat_deg: float  # deg, WGS84 latitude
    lon_deg: float  # deg, WGS84 longitude
    alt_m: float  # m, altitude above mean sea level
    vel_ned_m_s: np.ndarray  # (3,) m/s, velocity north, east, down
    ground_speed_m_s: float  # m/s, horizontal speed; NaN: unknown (no fix)
    cog_rad: float  # rad in [0, 2 pi), course over ground (direction of motion), clockwise from north; NaN: unknown
    eph_m: float  # m, reported horizontal position accuracy (1 sigma)
    epv_m: float  # m, reported vertical position accuracy (1 sigma)
    fix_type: int  # GPS_FIX_TYPE (3 = 3D fix)
    satellites_visible: int
    measurement_time_usec: int  # us, the simulation time the fix describes: time_usec - latency
