"""Zenoh key expressions published by the `autopilot` process.

Every key the autopilot uses is built here so that monitors, recorders and tests never spell a
key by hand. Instance `i` is the same number as `autopilot run --instance i` (MAVLink system
id 1+i, HIL port 4560+i).

| key | direction | payload |
|---|---|---|
| `autopilot/{i}/status`   | published at 10 Hz of sim time | armed, mode, landed state, checks, failsafe; JSON (docs/commander.md) |
| `autopilot/{i}/estimate` | published at 50 Hz of sim time | estimated state, JSON (docs/commander.md) |
"""

ROOT = "autopilot"
STATUS = "status"
ESTIMATE = "estimate"


def instance_prefix(instance: int) -> str:
    """`autopilot/{instance}`: the root of everything one autopilot instance publishes."""
    return f"{ROOT}/{int(instance)}"


def status_key(instance: int) -> str:
    """Commander status of one instance, `autopilot/{instance}/status`."""
    return f"{instance_prefix(instance)}/{STATUS}"


def estimate_key(instance: int) -> str:
    """Estimated state of one instance, `autopilot/{instance}/estimate`."""
    return f"{instance_prefix(instance)}/{ESTIMATE}"


ALL_STATUS = f"{ROOT}/*/{STATUS}"      # subscribe to the status of every instance
ALL_ESTIMATE = f"{ROOT}/*/{ESTIMATE}"  # subscribe to the estimate of every instance
