"""The lockstep cadence both ends of the HIL link keep: one HIL_SENSOR, and one
HIL_ACTUATOR_CONTROLS in reply, per sensor period of simulated time."""

SENSOR_RATE_HZ = 250                            # HIL_SENSOR rate of PX4's simulators (Gazebo classic IMU 250 Hz)
SENSOR_PERIOD_US = 1_000_000 // SENSOR_RATE_HZ  # 4000 us of sim time per lockstep step
