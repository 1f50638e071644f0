"""The commander: the vehicle's state machine (state_machine.py: arming, PX4 flight modes,
landed state, auto-disarm), its preflight checks (checks.py), what it reports (status.py), its
parameters (params.py), the failsafe decisions (failsafes.py; the geofence's in
geofence_failsafe.py, its plan from plan_follower.py), the land detector
(landing_detector.py) and the PX4 mode encoding (px4_modes.py). The navigator flies the task the
commander starts."""
