"""The HIL shell: the autopilot's end of PX4's HIL link toward the simulator (link.py), the direct
MAVLink 2 framing of the lockstep messages (frames.py), their conversion to and from the flight
core's units (messages.py) and the CPU-core steering that keeps lockstep fast (core_steering.py)."""
