"""Faults the simulator injects without telling the autopilot (docs/faults.md).

`spec.py` (the spec language, pure Python: the `sitl fault` command imports it alone),
`schedule.py` (which faults act at a sim time and their combined effects), `injector.py` (the
effects applied to the vehicle, the GPS and the wind, once per step), `inbox.py` (specs arriving
over Zenoh, checked and queued for the loop). Nothing here is imported by this package file, so
importing `sitl.faults.spec` loads neither numpy nor numba.
"""
