"""Failsafe decisions of the commander: the GCS-link watch and the response to a link loss.

The commander carries the responses out (a disarm, a mode request) and announces them; what it
asks here is pure logic on simulation time.
- GcsLinkWatch: lost once no GCS heartbeat came for COM_DL_LOSS_T of simulation time and of
  wall time both (counted only after the first heartbeat); regained at the next heartbeat.
- link_loss_response: what NAV_DLL_ACT asks for (PX4 values; RTL without a home lands, an
  unknown action holds).
(What COM_OBL_RC_ACT asks for when the offboard setpoints stop: offboard_loss.py.)
"""
from __future__ import annotations

import time
from typing import Callable

from autopilot.commander.params import DLL_ACT_DISARM, DLL_ACT_LAND, DLL_ACT_RTL, DLL_ACT_TERMINATE

DISARM = "disarm"
RETURN = "return"
LAND = "land"
HOLD = "hold"
POSITION = "position"      # POSCTL on the sticks (offboard_loss.py)
# how each response is announced ("Failsafe: <cause>, <announcement>")
ANNOUNCEMENTS = {DISARM: "stopping motors", RETURN: "returning", LAND: "landing", HOLD: "holding",
                 POSITION: "switching to POSCTL"}


class GcsLinkWatch:
    """When the last GCS heartbeat came and whether the link counts as lost.

    A ground station beats once a wall second whatever the simulation's pace, so silence is
    measured on both clocks: the link is lost only when no heartbeat came for timeout_s of
    simulation time and for timeout_s of wall time. At --speed 1 that is PX4's COM_DL_LOSS_T;
    faster than real time (--speed 0 runs at 10-50x) a live station's 1 Hz heartbeats are tens of
    simulated seconds apart and must not read as a loss, and a station that really stopped is
    lost COM_DL_LOSS_T wall seconds later; slower than real time it takes COM_DL_LOSS_T of
    simulated flight. wall_clock: seconds, monotonic (injected by tests)."""

    def __init__(self, wall_clock: Callable[[], float] = time.monotonic) -> None:
        self._wall_clock = wall_clock
        self.last_heartbeat_us = -1
        self.last_heartbeat_wall_s = 0.0
        self.lost = False

    def heartbeat(self, t_us: int) -> bool:
        """A heartbeat at simulation time t_us (now on the wall clock); True when it ends a loss."""
        self.last_heartbeat_us = t_us
        self.last_heartbeat_wall_s = self._wall_clock()
        if self.lost:
            self.lost = False
            return True
        return False

    def check_lost(self, t_us: int, timeout_s: float) -> bool:
        """True once, at the first check more than timeout_s after the last heartbeat on both clocks."""
        if self.last_heartbeat_us < 0 or self.lost:
            return False
        if t_us - self.last_heartbeat_us <= timeout_s * 1_000_000:
            return False
        if self._wall_clock() - self.last_heartbeat_wall_s <= timeout_s:
            return False
        self.lost = True
        return True


def link_loss_response(action: int, home_set: bool) -> str:
    """DISARM, RETURN, LAND or HOLD for a NAV_DLL_ACT value (not DLL_ACT_DISABLED)."""
    if action in (DLL_ACT_TERMINATE, DLL_ACT_DISARM):
        return DISARM
    if action == DLL_ACT_RTL and home_set:
        return RETURN
    if action in (DLL_ACT_RTL, DLL_ACT_LAND):
        return LAND
    return HOLD
