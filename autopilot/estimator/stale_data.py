"""Stale sensor data: the same value again and again, as a stuck sensor gives (PX4's sensor
DataValidator, src/modules/sensors/data_validator/DataValidator.cpp: ERROR_FLAG_STALE_DATA).

As PX4 counts it: each axis equal to its last value adds one to a count shared by the axes, any
axis that changed resets it; beyond VALUE_EQUAL_COUNT the data is stale (a 3-axis magnetometer
after 34 identical samples, a barometer after 101). The estimator applies it to the barometer and
the magnetometer, in the air only: PX4 applies it on the ground too, where a noise-free
simulation at rest repeats its readings ("Arming denied"); here `sitl run --no-noise` still arms.
A stale sample is not fused (the sensor's check and health bit go off after 1 s).
"""
from __future__ import annotations

import math

VALUE_EQUAL_COUNT = 100        # PX4 DataValidator VALUE_EQUAL_COUNT_DEFAULT


class StaleWatch:
    def __init__(self, axes: int) -> None:
        self._last = [math.nan] * axes     # plain floats: compared at every sample
        self.count = 0

    def is_stale(self, values, in_air: bool) -> bool:
        """values: this sample's axes (a sequence of numbers). True when stale and in the air."""
        last = self._last
        for i in range(len(last)):
            v = float(values[i])
            if v == last[i]:
                self.count += 1
            else:
                self.count = 0
                last[i] = v
        return in_air and self.count > VALUE_EQUAL_COUNT
