"""The geofence: fence areas from a plan in the local frame (plan_items.py, geometry.py,
fence.py), PX4's braking distances for the breach prediction (braking.py), the breach check and
the point a breach hold stops at (breach.py), and its parameters (params.py). Pure logic; the
commander's geofence failsafe (autopilot/commander/geofence_failsafe.py) runs it."""
