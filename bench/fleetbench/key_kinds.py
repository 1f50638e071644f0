"""Key forms and the nominal rate of each key kind (Hz of sim time, from the publishers' constants)."""
from __future__ import annotations

import re

from autopilot import telemetry as autopilot_telemetry
from sitl import lockstep as sitl_loop

US_PER_S = 1_000_000
KEY_FORM = re.compile(r"^(?P<root>[^/]+)/(?P<instance>\d+)/(?P<leaf>[^/]+)$")

NOMINAL_HZ = {
    "sitl/truth": US_PER_S / sitl_loop.TELEMETRY_INTERVAL_US,               # sitl/lockstep.py
    "sitl/status": US_PER_S / sitl_loop.STATUS_INTERVAL_US,                 # sitl/lockstep.py
    "autopilot/status": US_PER_S / autopilot_telemetry.STATUS_INTERVAL_US,  # autopilot/telemetry.py
    "autopilot/estimate": US_PER_S / autopilot_telemetry.STATE_INTERVAL_US,
    "autopilot/setpoint": US_PER_S / autopilot_telemetry.STATE_INTERVAL_US,
    "autopilot/actuators": US_PER_S / autopilot_telemetry.STATE_INTERVAL_US,
}
MONITORED_KINDS = ("sitl/truth", "autopilot/estimate", "autopilot/status")
UNRECORDED_KEYS = "mavlink/**"   # beyond `sitl record`'s default keys: counted in process


def kind_and_instance(key: str) -> tuple[str, int] | None:
    """("root/leaf", instance) of a key of the form root/{i}/leaf; None for any other key."""
    match = KEY_FORM.match(key)
    if match is None:
        return None
    return f"{match['root']}/{match['leaf']}", int(match["instance"])
