"""Sensor models of the simulated vehicle: IMU, magnetometer, barometer, GPS (docs/sensors.md)."""

from sitl.sensors.params import (
    GPS_PROFILES,
    STANDALONE_GPS,
    BarometerParams,
    GpsParams,
    ImuParams,
    MagnetometerParams,
    SensorParams,
)
from sitl.sensors.samples import (
    HIL_SENSOR_FIELDS_UPDATED,
    HIL_SENSOR_UPDATED_RESET,
    GpsSample,
    HilSensorSample,
)
from sitl.sensors.suite import SensorSuite

__all__ = [
    "GPS_PROFILES",
    "STANDALONE_GPS",
    "BarometerParams",
    "GpsParams",
    "GpsSample",
    "HIL_SENSOR_FIELDS_UPDATED",
    "HIL_SENSOR_UPDATED_RESET",
    "HilSensorSample",
    "ImuParams",
    "MagnetometerParams",
    "SensorParams",
    "SensorSuite",
]
