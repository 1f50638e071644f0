"""Zenoh key expressions published or served by the `autopilot` process.

Every key the autopilot uses is built here so that monitors, recorders, the MAVLink bridge and
tests never spell a key by hand. Instance `i` is the same number as `autopilot run --instance i`
(MAVLink system id 1+i, HIL port 4560+i). docs/telemetry.md lists every payload field.

| key | direction | payload |
|---|---|---|
| `autopilot/{i}/status`    | published at 10 Hz of sim time | armed, mode, landed state, checks, failsafe; JSON |
| `autopilot/{i}/estimate`  | published at 50 Hz of sim time | estimated state, JSON |
| `autopilot/{i}/setpoint`  | published at 50 Hz of sim time | position/velocity/attitude/rate/thrust setpoints, JSON |
| `autopilot/{i}/actuators` | published at 50 Hz of sim time | actuator commands, torque/thrust demanded and achieved, JSON |
| `autopilot/{i}/events`    | published on each event        | arming, mode changes, refusals, failsafes; JSON |
| `mavlink/{i}/out`         | published per frame            | one MAVLink 2 frame the autopilot sends (raw bytes) |
| `mavlink/{i}/in`          | subscribed                     | MAVLink frames for the autopilot (raw bytes, one or more whole frames a put) |
"""

ROOT = "autopilot"
STATUS = "status"
ESTIMATE = "estimate"
SETPOINT = "setpoint"
ACTUATORS = "actuators"
EVENTS = "events"

MAVLINK_ROOT = "mavlink"
MAVLINK_OUT = "out"
MAVLINK_IN = "in"


def instance_prefix(instance: int) -> str:
    """`autopilot/{instance}`: the root of everything one autopilot instance publishes."""
    return f"{ROOT}/{int(instance)}"


def status_key(instance: int) -> str:
    """Commander status of one instance, `autopilot/{instance}/status`."""
    return f"{instance_prefix(instance)}/{STATUS}"


def estimate_key(instance: int) -> str:
    """Estimated state of one instance, `autopilot/{instance}/estimate`."""
    return f"{instance_prefix(instance)}/{ESTIMATE}"


def setpoint_key(instance: int) -> str:
    """Controller setpoints of one instance, `autopilot/{instance}/setpoint`."""
    return f"{instance_prefix(instance)}/{SETPOINT}"


def actuators_key(instance: int) -> str:
    """Actuator commands of one instance, `autopilot/{instance}/actuators`."""
    return f"{instance_prefix(instance)}/{ACTUATORS}"


def events_key(instance: int) -> str:
    """Commander events of one instance, `autopilot/{instance}/events`."""
    return f"{instance_prefix(instance)}/{EVENTS}"


def mavlink_out_key(instance: int) -> str:
    """MAVLink frames instance `instance` sends, `mavlink/{instance}/out`."""
    return f"{MAVLINK_ROOT}/{int(instance)}/{MAVLINK_OUT}"


def mavlink_in_key(instance: int) -> str:
    """MAVLink frames for instance `instance`, `mavlink/{instance}/in`."""
    return f"{MAVLINK_ROOT}/{int(instance)}/{MAVLINK_IN}"


def instance_of_mavlink_key(key: str) -> int | None:
    """The instance number in `mavlink/{i}/out` or `mavlink/{i}/in`; None for any other key."""
    parts = str(key).split("/")
    if len(parts) != 3 or parts[0] != MAVLINK_ROOT or parts[2] not in (MAVLINK_OUT, MAVLINK_IN):
        return None
    if not parts[1].isdigit():
        return None
    return int(parts[1])


ALL_STATUS = f"{ROOT}/*/{STATUS}"            # subscribe to the status of every instance
ALL_ESTIMATE = f"{ROOT}/*/{ESTIMATE}"        # subscribe to the estimate of every instance
ALL_EVENTS = f"{ROOT}/*/{EVENTS}"            # subscribe to the events of every instance
ALL_MAVLINK_OUT = f"{MAVLINK_ROOT}/*/{MAVLINK_OUT}"  # every vehicle's outgoing MAVLink
