"""What the commander keeps of AUTO.MISSION: the stored mission (PlanStore), its progress
(MissionProgress, shared with the MAVLink side) and whether the navigator has flown this
upload yet. The commander asks it for the items, the feasibility refusal and the item to start at."""
from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.mission_checks import mission_refusal

MISSION_TYPE = mavlink.MAV_MISSION_TYPE_MISSION
STATE_ACTIVE = mavlink.MISSION_STATE_ACTIVE
STATE_PAUSED = mavlink.MISSION_STATE_PAUSED
STATE_COMPLETE = mavlink.MISSION_STATE_COMPLETE


class MissionMode:
    def __init__(self, plans, progress) -> None:
        """plans: PlanStore-like (get(mission_type).items) or None (no missions); progress: MissionProgress or None."""
        self._plans = plans
        self.progress = progress
        self.new_upload = True      # the navigator has not flown the stored mission yet

    @property
    def available(self) -> bool:
        return self._plans is not None and self.progress is not None

    def items(self) -> tuple:
        plan = self._plans.get(MISSION_TYPE) if self._plans is not None else None
        return tuple(plan.items) if plan is not None else ()

    def refusal(self, home, landed: bool, cfg, inside_fence=None) -> str | None:
        """PX4's reason not to fly the stored mission now, or None."""
        if not self.available:
            return "Mission rejected: this vehicle has no mission storage"
        return mission_refusal(self.items(), home, landed, cfg, inside_fence)

    def prepare_start(self, first_seq: int | None) -> str | None:
        """Set the item to start at (MISSION_START param1; a finished mission starts over);
        a refusal text when first_seq is not an item."""
        progress = self.progress
        if first_seq is not None:
            if not progress.request_current(first_seq):
                return f"Mission start denied: item {first_seq} does not exist ({len(self.items())} items)"
        elif progress.state == STATE_COMPLETE:
            progress.request_current(0)
        return None

    def note_started(self) -> None:
        self.new_upload = False

    def note_new_upload(self) -> None:
        self.new_upload = True

    def pause(self) -> None:
        """The vehicle left AUTO.MISSION mid-mission: it resumes at the current item."""
        if self.progress is not None and self.progress.state == STATE_ACTIVE:
            self.progress.set_state(STATE_PAUSED)
