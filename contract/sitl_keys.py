"""Zenoh key expressions published or served by the `sitl` daemon.

Every key the simulator uses is built here so that monitors, recorders and tests never spell a
key by hand. Instance `i` is the same number as `sitl run --instance i` (HIL port 4560+i).

| key | direction | payload |
|---|---|---|
| `sitl/{i}/truth`  | published at 50 Hz of sim time | ground truth, JSON (see docs/hil.md) |
| `sitl/{i}/status` | published at 1 Hz of sim time  | link state and bad-input counters, JSON |
| `sitl/{i}/reset`  | subscribed                     | any put: vehicle back to rest at home, HIL_SENSOR bit 31 |
| `sitl/{i}/fault`  | queryable                      | a get with a fault spec as payload: queued for the next step, answered with a JSON ack (docs/faults.md) |
"""

ROOT = "sitl"
TRUTH = "truth"
STATUS = "status"
RESET = "reset"
FAULT = "fault"


def instance_prefix(instance: int) -> str:
    """`sitl/{instance}`: the root of everything one simulator instance publishes."""
    return f"{ROOT}/{int(instance)}"


def truth_key(instance: int) -> str:
    """Ground-truth state of one instance, `sitl/{instance}/truth`."""
    return f"{instance_prefix(instance)}/{TRUTH}"


def status_key(instance: int) -> str:
    """Link status and counters of one instance, `sitl/{instance}/status`."""
    return f"{instance_prefix(instance)}/{STATUS}"


def reset_key(instance: int) -> str:
    """Put anything here to reset one instance's vehicle, `sitl/{instance}/reset`."""
    return f"{instance_prefix(instance)}/{RESET}"


def fault_key(instance: int) -> str:
    """Query (get) here with a fault spec as payload to inject a fault, `sitl/{instance}/fault`."""
    return f"{instance_prefix(instance)}/{FAULT}"


ALL_TRUTH = f"{ROOT}/*/{TRUTH}"    # subscribe to the ground truth of every instance
ALL_STATUS = f"{ROOT}/*/{STATUS}"  # subscribe to the status of every instance
