"""The physics daemon: one simulated multirotor (airframe, dynamics, environment, sensors)
serving PX4's simulator (HIL) MAVLink protocol in lockstep, with ground truth over Zenoh.

Started as `python -m sitl run` (sitl/cli.py); it imports the contract only, never the
autopilot nor the fleet tooling (fleet/), which launches and watches it.
"""
