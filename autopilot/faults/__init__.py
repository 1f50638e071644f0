"""Injected failures (MAV_CMD_INJECT_FAILURE, gated by SYS_FAILURE_EN), as PX4 injects them: inside
the flight stack, on the sensor data on its way to the estimator and on the motor outputs, so
the rest of the stack meets the failure the way it would meet a real one.

- injection.py: FailureInjection, the command's decision (ACCEPTED / UNSUPPORTED / DENIED, the
  units and types PX4 supports) and what is active;
- sensor_path.py: SensorFaults, applied to each HIL_SENSOR sample and HIL_GPS fix (OFF drops the
  data, STUCK repeats the last good value, WRONG offsets the GPS as PX4 does);
- params.py: SYS_FAILURE_EN.
Physical faults the autopilot is not told about are the simulator's (`sitl run --fault`).
"""
