"""Parameters owned by the MAVLink interface itself."""
from __future__ import annotations

from autopilot.params.definitions import ParamDef

PARAMS = (
    ParamDef(
        "SYS_AUTOSTART", 4001, "", 0, 9999999,
        "PX4 airframe number reported to ground stations (PX4 numbering: 4001 generic "
        "quadcopter, 6001 generic hexarotor); informational only, the airframe file decides "
        "the geometry and tuning. The app sets it per airframe.",
        is_int=True,
    ),
)
