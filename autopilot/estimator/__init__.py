"""State estimation: attitude filter (gyro, accel, mag) and position/velocity Kalman filter
(GPS with latency, baro, accel). Entry point: autopilot.estimator.estimator.Estimator."""
