"""The injected sensor failures applied to the data on its way to the estimator (PX4 does it in
its simulator interface, before the sensor topics: SimulatorMavlink / FailureInjection).

- OFF: the data does not arrive. Accelerometer or gyro: the IMU sample is non-finite, so the
  estimator counts it as bad and drops it (the IMU checks fail after the estimator's timeout);
  magnetometer, barometer: their fields_updated bits are cleared; GPS: the fix is dropped.
- STUCK: the first value after the request is repeated from then on (with new time stamps).
- WRONG (GPS): PX4's offsets, +1 deg latitude and longitude, +100 m altitude, velocity
  +5 / -8 / +2 m/s north / east / down (FailureInjection::handle_gps_failure).
The app calls it only while some failure is active; allocation-free per sample.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from autopilot.faults.injection import ACCEL, BARO, GPS, GYRO, MAG, OFF, STUCK, WRONG, FailureInjection

HIL_SENSOR_UPDATED_MAG = 0b111 << 6       # xmag, ymag, zmag (MAVLink HIL_SENSOR_UPDATED_FLAGS)
HIL_SENSOR_UPDATED_ABS_PRESSURE = 1 << 9
GPS_WRONG_DLAT_DEG = 1.0                  # PX4 FailureInjection::handle_gps_failure
GPS_WRONG_DLON_DEG = 1.0
GPS_WRONG_DALT_M = 100.0
GPS_WRONG_DVEL_NED_M_S = (5.0, -8.0, 2.0)


class _Held:
    """A sensor's value under STUCK: captured at the first sample after the request."""

    def __init__(self, size: int) -> None:
        self.value = np.zeros(size)
        self.revision = -1

    def apply(self, inj: FailureInjection, unit: int, value, out: np.ndarray) -> None:
        """out = value, its held copy (STUCK) or NaN (OFF)."""
        kind = inj.kind(unit)
        if kind == OFF:
            out[:] = np.nan
        elif kind == STUCK:
            if self.revision != inj.since(unit):
                self.value[:] = value
                self.revision = inj.since(unit)
            out[:] = self.value
        else:
            out[:] = value


class SensorFaults:
    """Applies the active sensor failures of a FailureInjection to HIL_SENSOR samples and fixes;
    the faulted sample is left in this object's attributes."""

    def __init__(self, injection: FailureInjection) -> None:
        self._inj = injection
        self.accel_frd_m_s2 = np.zeros(3)
        self.gyro_frd_rad_s = np.zeros(3)
        self.mag_frd_gauss = np.zeros(3)
        self.abs_pressure_hpa = np.zeros(1)
        self.fields_updated = 0
        self._accel, self._gyro, self._mag, self._baro = _Held(3), _Held(3), _Held(3), _Held(1)
        self._fix = None
        self._fix_revision = -1

    def sample(self, accel_frd_m_s2, gyro_frd_rad_s, mag_frd_gauss, abs_pressure_hpa: float,
               fields_updated: int) -> None:
        inj = self._inj
        self._accel.apply(inj, ACCEL, accel_frd_m_s2, self.accel_frd_m_s2)
        self._gyro.apply(inj, GYRO, gyro_frd_rad_s, self.gyro_frd_rad_s)
        self._mag.apply(inj, MAG, mag_frd_gauss, self.mag_frd_gauss)
        self._baro.apply(inj, BARO, abs_pressure_hpa, self.abs_pressure_hpa)
        fields = int(fields_updated)
        if inj.kind(MAG) == OFF:
            fields &= ~HIL_SENSOR_UPDATED_MAG
        if inj.kind(BARO) == OFF:
            fields &= ~HIL_SENSOR_UPDATED_ABS_PRESSURE
        self.fields_updated = fields

    def fix(self, fix):
        """A GpsFix (autopilot.hil.messages) as the estimator should see it, or None (dropped)."""
        inj = self._inj
        kind = inj.kind(GPS)
        if kind == OFF:
            return None
        if kind == STUCK:
            if self._fix_revision != inj.since(GPS):
                self._fix, self._fix_revision = fix, inj.since(GPS)
            return dataclasses.replace(self._fix, time_us=fix.time_us)
        if kind == WRONG:
            dv = GPS_WRONG_DVEL_NED_M_S
            return dataclasses.replace(
                fix, lat_deg=fix.lat_deg + GPS_WRONG_DLAT_DEG, lon_deg=fix.lon_deg + GPS_WRONG_DLON_DEG,
                alt_m=fix.alt_m + GPS_WRONG_DALT_M,
                vel_ned_m_s=tuple(v + d for v, d in zip(fix.vel_ned_m_s, dv)))
        return fix
