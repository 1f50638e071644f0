"""The geofence failsafe: what the commander does when the vehicle leaves (or would leave) the
fence, and whether the fence lets it arm.

    gf = GeofenceFailsafe(params, plans, emit, check_period_s)
    response = gf.update(est, home, armed, in_air, mode)   # a GeofenceResponse once per breach, else None
    gf.arming_check(est, home) -> Check                    # "geofence", appended to the preflight checks

The fence comes from the plan source (plan_follower.py), built once per plan in the estimator's
local frame; GF_MAX_HOR_DIST / GF_MAX_VER_DIST need no plan. As PX4 (navigator_main.cpp
geofence_breach_check, commander failsafe.cpp fromGfActParam): nothing is checked with GF_ACTION
0; a breach is the moment the check (the predicted stopping point with GF_PREDICT 1, else the
position) turns outside while armed in the air, and it answers once, until the check passes again:
a warning, Hold at a point inside the fence (breach.py), Return (Land without a home), Land or
motors off. A breach while the Return or Land it started is still flying starts nothing new (PX4
keeps the failsafe action until the mode changes), and Return is not started over a Land (PX4
failsafe framework: "If already landing, do not go into RTL"). The commander carries the
response out and announces it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot import events as ev
from autopilot.commander import failsafes
from autopilot.commander.checks import Check
from autopilot.commander.plan_follower import PlanFollower
from autopilot.commander.px4_modes import MAIN_AUTO, SUB_AUTO_LAND, SUB_AUTO_RTL
from autopilot.geofence.breach import Breach, breach_hold_point, check_breach
from autopilot.geofence.fence import Fence, FenceError, build_fence
from autopilot.geofence.params import (
    GF_ACTION_HOLD, GF_ACTION_LAND, GF_ACTION_NONE, GF_ACTION_RTL, GF_ACTION_TERMINATE, PARAM_NAMES,
    GeofenceConfig,
)
from autopilot.geofence.plan_items import MISSION_TYPE_FENCE

WARN = "warn"
CHECK_NAME = "geofence"
# PX4 geofence.cpp checkCurrentPositionRequirementsForGeofence: an area uploaded in flight that
# the vehicle is not allowed in is dropped, with this text
DROPPED_IN_FLIGHT_TEXT = "Geofence invalid, doesn't contain current vehicle position"
RTL_NEEDS_HOME_TEXT = "Geofence RTL requires valid home"   # PX4 geofenceCheck.cpp
_MODE_OF = {failsafes.RETURN: (MAIN_AUTO, SUB_AUTO_RTL), failsafes.LAND: (MAIN_AUTO, SUB_AUTO_LAND)}


@dataclass(frozen=True)
class GeofenceResponse:
    action: str                                  # failsafes.HOLD / RETURN / LAND / DISARM, or WARN
    text: str                                    # the STATUSTEXT (PX4's words for the violation)
    hold_ned_m: tuple[float, float, float] | None  # where a HOLD stops, local NED m


class GeofenceFailsafe:
    def __init__(self, params, plans, emit, check_period_s: float) -> None:
        self._params = params
        self._emit = emit                        # emit(severity, text, kind)
        self._period_s = float(check_period_s)
        self._cfg = GeofenceConfig.from_params(params, self._period_s)
        self._cfg_dirty = False
        if hasattr(params, "subscribe"):
            params.subscribe(self._on_param_change)
        self._plan = PlanFollower(plans, MISSION_TYPE_FENCE)
        self._fence = Fence()
        self._fence_problem: str | None = None
        self._breached = False
        self._last: Breach | None = None
        self._acting_mode: tuple[int, int] | None = None   # mode of the Return / Land it started
        self._flying = False                     # armed in the air at the last update

    @property
    def fence(self) -> Fence:
        return self._fence

    @property
    def config(self) -> GeofenceConfig:
        return self._cfg

    @property
    def breached(self) -> bool:
        return self._breached

    @property
    def last_breach(self) -> Breach | None:
        """The last check's result while armed in the air (None before one)."""
        return self._last

    # ------------------------------------------------------------------ per commander step
    def update(self, est, home, armed: bool, in_air: bool, mode: tuple[int, int]) -> GeofenceResponse | None:
        self._flying = armed and in_air
        self._refresh(est)
        cfg = self._cfg
        if mode != self._acting_mode:
            self._acting_mode = None
        nothing_to_check = self._fence.empty and cfg.max_hor_dist_m <= 0.0 and cfg.max_ver_dist_m <= 0.0
        if cfg.action == GF_ACTION_NONE or nothing_to_check or not self._flying or not _position_known(est):
            self._breached = False
            return None
        home_ned = home.pos_ned_m if home is not None else None
        breach = check_breach(self._fence, cfg, home_ned, est.pos_ned_m, est.vel_ned_m_s, cfg.predict)
        self._last = breach
        started = breach.any and not self._breached
        self._breached = breach.any
        if not started or self._acting_mode is not None:
            return None
        response = self._response(breach, est, home_ned, mode)
        self._acting_mode = _MODE_OF.get(response.action)
        return response

    def arming_check(self, est, home) -> Check:
        """Refuses arming outside the fence or beyond the maximum distances (the position, not the
        prediction: PX4 geofenceCheck.cpp words the failure)."""
        self._refresh(est)
        cfg = self._cfg
        if cfg.action == GF_ACTION_NONE:
            return Check(CHECK_NAME, True, "")
        if self._fence_problem is not None:
            return Check(CHECK_NAME, False, f"fence not usable: {self._fence_problem}")
        if cfg.action == GF_ACTION_RTL and home is None:
            return Check(CHECK_NAME, False, RTL_NEEDS_HOME_TEXT)
        if not (self._plan.has_source or cfg.max_hor_dist_m > 0.0 or cfg.max_ver_dist_m > 0.0):
            return Check(CHECK_NAME, True, "")
        if not _position_known(est):
            return Check(CHECK_NAME, False, "no position estimate to check it against")
        home_ned = home.pos_ned_m if home is not None else None
        breach = check_breach(self._fence, cfg, home_ned, est.pos_ned_m, (0.0, 0.0, 0.0), predict=False)
        if breach.any:
            return Check(CHECK_NAME, False, breach.reason.removeprefix("Geofence: "))
        return Check(CHECK_NAME, True, "")

    # ------------------------------------------------------------------ internals
    def _response(self, breach: Breach, est, home_ned, mode) -> GeofenceResponse:
        action = _action_of(self._cfg.action, home_ned is not None, mode)
        hold = None
        if action == failsafes.HOLD:
            hold = breach_hold_point(breach, self._fence, self._cfg, home_ned, est.pos_ned_m)
        if action == WARN:
            return GeofenceResponse(WARN, breach.reason, None)
        return GeofenceResponse(action, f"{breach.reason}, {failsafes.ANNOUNCEMENTS[action]}", hold)

    def _refresh(self, est) -> None:
        if self._cfg_dirty:
            self._cfg = GeofenceConfig.from_params(self._params, self._period_s)
            self._cfg_dirty = False
        items = self._plan.items_if_due(est.origin)
        if items is None:
            return
        try:
            fence = build_fence(items, est.origin)
        except FenceError as error:
            self._fence, self._fence_problem = Fence(), str(error)
            self._emit(ev.CRITICAL, f"Geofence refused: {error}", "refusal")
            return
        self._fence_problem = None
        if self._flying and self._cfg.action != GF_ACTION_NONE and _position_known(est):
            fence, dropped = fence.keeping(float(est.pos_ned_m[0]), float(est.pos_ned_m[1]))
            if dropped:
                self._emit(ev.CRITICAL, DROPPED_IN_FLIGHT_TEXT, "refusal")
        self._fence = fence

    def _on_param_change(self, name: str, value: float) -> None:
        if name in PARAM_NAMES:
            self._cfg_dirty = True


def _action_of(gf_action: int, home_set: bool, mode: tuple[int, int]) -> str:
    """The response GF_ACTION asks for (PX4 failsafe.cpp fromGfActParam; an unknown value warns)."""
    if gf_action == GF_ACTION_HOLD:
        return failsafes.HOLD
    if gf_action == GF_ACTION_RTL:
        if mode == (MAIN_AUTO, SUB_AUTO_LAND):
            return WARN                      # already landing
        return failsafes.RETURN if home_set else failsafes.LAND
    if gf_action == GF_ACTION_LAND:
        return failsafes.LAND
    if gf_action == GF_ACTION_TERMINATE:
        return failsafes.DISARM
    return WARN                              # GF_ACTION_WARN


def _position_known(est) -> bool:
    return bool(est.flags.position_ok) and est.origin is not None and math.isfinite(est.pos_ned_m[0]) \
        and math.isfinite(est.pos_ned_m[2])
