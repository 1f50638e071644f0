"""Control cascade: position -> velocity -> thrust vector/attitude -> quaternion attitude ->
body-rate PID. Entry point: autopilot.control.cascade.ControlCascade."""
