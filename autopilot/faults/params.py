"""The failure-injection switch (PX4 name and default)."""
from __future__ import annotations

from autopilot.params.definitions import ParamDef

PARAMS = (
    ParamDef("SYS_FAILURE_EN", 0, "", 0, 1,
             "Enable failure injection: MAV_CMD_INJECT_FAILURE is DENIED while 0 (PX4 "
             "src/modules/mavlink/mavlink_receiver.cpp, param in src/lib/systemlib/system_params.c, "
             "default 0)", is_int=True),
)
