"""Control cascade: position -> velocity -> thrust vector/attitude -> quaternion attitude ->
body-rate PID -> allocation to the actuators (allocation.py). Entry point:
autopilot.control.cascade.ControlCascade."""
