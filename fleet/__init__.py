"""The fleet tooling, above both processes: it starts simulator/autopilot pairs and a Zenoh
router (stack, launcher, readiness, zenoh_router), watches and records them (monitor/,
recording/ with the plot), bridges their MAVLink to a ground station (bridge), flies and
measures the demo (demo_flight, flight_metrics, truth_recorder), and holds the installed
`sitl` command line (cli.py, commands/).

It may import sitl, autopilot, contract and gcs_scripts; sitl and autopilot never import it.
"""
