"""MissionProgress: where the vehicle is in its mission, shared by the mission executor (which
moves it) and the MAVLink side (which reports it).

current_seq is the item being flown or flown next, state a MAVLink MISSION_STATE. Every change
bumps `version`; the MAVLink interface sends MISSION_CURRENT at once when it sees a new version
(and at 1 Hz besides). note_reached counts the items reached; the interface sends one
MISSION_ITEM_REACHED per call (reached_since). A ground station's request to fly another item
(MISSION_SET_CURRENT, MAV_CMD_DO_SET_MISSION_CURRENT) goes through request_current: it moves
current_seq and tells the executor through subscribe_jumps.
"""
from __future__ import annotations

import logging
from collections import deque
from typing import Callable

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mission.checks import MISSION

MISSION_STATE_UNKNOWN = mavlink.MISSION_STATE_UNKNOWN          # 0 (MAVLink common.xml MISSION_STATE)
MISSION_STATE_NO_MISSION = mavlink.MISSION_STATE_NO_MISSION    # 1
MISSION_STATE_NOT_STARTED = mavlink.MISSION_STATE_NOT_STARTED  # 2
MISSION_STATE_ACTIVE = mavlink.MISSION_STATE_ACTIVE            # 3
MISSION_STATE_PAUSED = mavlink.MISSION_STATE_PAUSED            # 4
MISSION_STATE_COMPLETE = mavlink.MISSION_STATE_COMPLETE        # 5
REACHED_HISTORY = 64     # reached items remembered for reached_since (more between two polls are not resent)

_log = logging.getLogger("autopilot.mission")


class MissionProgress:
    def __init__(self) -> None:
        self.current_seq = 0                   # item being flown or to fly next
        self.state = MISSION_STATE_NO_MISSION  # MISSION_STATE_*
        self.total = 0                         # items in the mission
        self.version = 0                       # bumps on every change
        self.reached_count = 0                 # note_reached calls so far (never reset)
        self.last_reached_seq = -1             # the last item reached in this mission, -1: none yet
        self._recent_reached: deque[int] = deque(maxlen=REACHED_HISTORY)
        self._jump_subscribers: list[Callable[[int], None]] = []

    def follow(self, plans) -> None:
        """Start from the stored mission and take every new one (a PlanStore's mission plan)."""
        plans.subscribe(lambda mission_type: mission_type == MISSION and self.on_new_mission(plans.get(MISSION)))
        self.on_new_mission(plans.get(MISSION))

    def on_new_mission(self, plan) -> None:
        """A new mission plan: current item 0, state NOT_STARTED (NO_MISSION if it is empty)."""
        self.total = len(plan.items)
        self.current_seq = 0
        self.last_reached_seq = -1
        self.state = MISSION_STATE_NOT_STARTED if self.total else MISSION_STATE_NO_MISSION
        self.version += 1

    def request_current(self, seq: int) -> bool:
        """A ground station asks to fly item `seq` next: False (nothing changes) if it is not an
        item of the mission; else current_seq moves and the executor hears of the jump."""
        if not 0 <= seq < self.total:
            return False
        self.current_seq = seq
        self.version += 1          # even for the same item: MISSION_CURRENT answers every request
        for callback in tuple(self._jump_subscribers):
            try:
                callback(seq)
            except Exception:   # the executor's bug must not stop the MAVLink side
                _log.exception("mission jump listener %r failed on item %d", callback, seq)
        return True

    def subscribe_jumps(self, callback: Callable[[int], None]) -> None:
        """callback(seq) after each accepted request_current."""
        self._jump_subscribers.append(callback)

    # ----- the executor ------------------------------------------------------------------
    def advance_to(self, seq: int) -> None:
        """The executor now flies item `seq` (ValueError if it is not an item of the mission)."""
        self._check_seq(seq, "advance to")
        self._set_current(seq)

    def note_reached(self, seq: int) -> None:
        """The executor reached item `seq` (ValueError if it is not an item of the mission)."""
        self._check_seq(seq, "reached")
        self.reached_count += 1
        self.last_reached_seq = seq
        self._recent_reached.append(seq)
        self.version += 1

    def set_state(self, state: int) -> None:
        """MISSION_STATE_* (ValueError for other numbers)."""
        if not MISSION_STATE_UNKNOWN <= state <= MISSION_STATE_COMPLETE:
            raise ValueError(f"mission state must be a MISSION_STATE 0..5, got {state!r}")
        if state != self.state:
            self.state = state
            self.version += 1

    def reached_since(self, count: int) -> tuple[int, ...]:
        """The items of the note_reached calls after the first `count` ones, oldest first (at most
        the last REACHED_HISTORY of them)."""
        new = self.reached_count - count
        if new <= 0:
            return ()
        recent = tuple(self._recent_reached)
        return recent[-min(new, len(recent)):]

    def _set_current(self, seq: int) -> None:
        if seq != self.current_seq:
            self.current_seq = seq
            self.version += 1

    def _check_seq(self, seq: int, what: str) -> None:
        if not 0 <= seq < self.total:
            raise ValueError(f"mission progress: {what} item {seq!r}, the mission has {self.total} items")
