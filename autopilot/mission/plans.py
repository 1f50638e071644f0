"""Plan and PlanStore: the one mission, geofence and rally-point plan the vehicle keeps.

A Plan is immutable: a download reads the Plan it started with even if an upload replaces it
meanwhile. Its opaque_id is PX4's: a CRC-32 over the items (PX4 src/modules/mavlink/
mavlink_mission.cpp crc32_for_mission_item, the NuttX crc32part: reflected polynomial
0xEDB88320, initial value 0, no final inversion), here over each item's frame, command,
autocontinue, param1-4, x, y and z packed little-endian; 0 for an empty plan, never 0 otherwise.
Ground stations compare it with the id of the plan they hold (MISSION_COUNT / MISSION_ACK
opaque_id, MISSION_CURRENT mission_id / fence_id / rally_points_id).

PlanStore.replace validates the plan (checks.py), writes the file with it (plan_file.py, atomic:
autopilot/state_file.py), and only then swaps it in and tells the subscribers; when the write
fails the old plan stays, whole, and the problem comes back in words. A file that cannot be read
never raises: the problem is an ERROR event, the file is kept as <name>.broken, and the vehicle
starts with no plans.
"""
from __future__ import annotations

import logging
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

from autopilot.events import ERROR
from autopilot.mission.checks import MISSION_TYPES, check_plan, type_name
from autopilot.mission.items import MissionItem
from autopilot.mission.plan_file import FORMAT_NAME, FORMAT_VERSION, PlanFileError, decode_plans, encode_plans
from autopilot.state_file import read_document, remove_stale_temp_files, set_aside, write_atomically

_log = logging.getLogger("autopilot.mission")

_CRC_ITEM = struct.Struct("<BHB4fiif")   # frame, command, autocontinue, param1-4, x, y, z
_CRC_MASK = 0xFFFFFFFF


def _crc32_part(data: bytes, crc: int) -> int:
    """NuttX crc32part (no inversion before or after) from zlib's CRC-32, which inverts both."""
    return zlib.crc32(data, crc ^ _CRC_MASK) ^ _CRC_MASK


def plan_checksum(items: Iterable[MissionItem]) -> int:
    """The opaque id of a plan of these items: 0 when empty, else a nonzero uint32."""
    crc, any_item = 0, False
    for it in items:
        any_item = True
        crc = _crc32_part(_CRC_ITEM.pack(it.frame, it.command, it.autocontinue, it.param1, it.param2, it.param3,
                                         it.param4, it.x, it.y, it.z), crc)
    return (crc or 1) if any_item else 0


@dataclass(frozen=True)
class Plan:
    mission_type: int                 # MAV_MISSION_TYPE
    items: tuple[MissionItem, ...]
    opaque_id: int                    # plan_checksum(items): 0 for an empty plan

    @classmethod
    def of(cls, mission_type: int, items: Iterable[MissionItem]) -> "Plan":
        items = tuple(items)
        return cls(mission_type, items, plan_checksum(items))

    def __len__(self) -> int:
        return len(self.items)


class PlanStore:
    """One Plan per MAV_MISSION_TYPE; path None keeps them in memory only."""

    def __init__(self, path: Path | None, events) -> None:
        self._path = Path(path) if path is not None else None
        self._events = events
        self._plans: dict[int, Plan] = {t: Plan.of(t, ()) for t in MISSION_TYPES}
        self._subscribers: list[Callable[[int], None]] = []
        self.subscriber_errors = 0
        self.load_problem: str | None = None
        if self._path is not None:
            self._load()

    @property
    def path(self) -> Path | None:
        return self._path

    def get(self, mission_type: int) -> Plan:
        """The plan of that type (an empty one for a type this vehicle does not keep)."""
        return self._plans.get(mission_type) or Plan.of(mission_type, ())

    def subscribe(self, callback: Callable[[int], None]) -> None:
        """callback(mission_type) after every change of that type's plan."""
        self._subscribers.append(callback)

    def replace(self, mission_type: int, items: Iterable[MissionItem]) -> str | None:
        """Make `items` the plan of `mission_type`: persisted first, then swapped in. Returns the
        problem in words (the old plan kept, whole) or None."""
        if mission_type not in MISSION_TYPES:
            return f"mission type {mission_type} is not kept by this vehicle"
        plan = Plan.of(mission_type, items)
        refusal = check_plan(mission_type, plan.items)
        if refusal is not None:
            return refusal.reason
        plans = {**self._plans, mission_type: plan}
        if self._path is not None:
            try:
                write_atomically(self._path, encode_plans(plans.values()))
            except OSError as exc:
                _log.error("plan file %s not written: %s", self._path, exc)
                return f"{type_name(mission_type)} not saved: {exc}"
        self._plans = plans
        self._notify(mission_type)
        return None

    def clear(self, mission_type: int) -> str | None:
        return self.replace(mission_type, ())

    def _notify(self, mission_type: int) -> None:
        for callback in tuple(self._subscribers):
            try:
                callback(mission_type)
            except Exception:   # a faulty listener must not undo the change nor stop the others
                self.subscriber_errors += 1
                _log.exception("plan listener %r failed on %s", callback, type_name(mission_type))

    def _load(self) -> None:
        assert self._path is not None
        remove_stale_temp_files(self._path)     # left by a writer killed mid-save; never the real file
        doc = read_document(self._path, FORMAT_NAME, FORMAT_VERSION, "plan file")
        problem = doc.problem
        if problem is None and doc.body is not None:
            try:
                self._plans.update({plan.mission_type: plan for plan in self._checked(doc.body)})
            except PlanFileError as exc:
                problem = str(exc)
        if problem is not None:
            self._plans = {t: Plan.of(t, ()) for t in MISSION_TYPES}
            self._report(problem)

    def _checked(self, body: dict) -> list[Plan]:
        """The file's plans, each valid and matching the opaque id stored with it."""
        plans = []
        for mission_type, items, stored_id in decode_plans(body, self._path):
            plan = Plan.of(mission_type, items)
            refusal = check_plan(mission_type, plan.items)
            if refusal is not None:
                raise PlanFileError(f"plan file {self._path}: {refusal.reason}")
            if plan.opaque_id != stored_id:
                raise PlanFileError(f"plan file {self._path}: {type_name(mission_type)} items do not match their "
                                    f"opaque id {stored_id} (computed {plan.opaque_id}): damaged")
            plans.append(plan)
        return plans

    def _report(self, problem: str) -> None:
        try:
            broken = set_aside(self._path)
            kept = f"; kept as {broken}" if broken is not None else ""
        except OSError as exc:
            kept = f"; could not move it aside: {exc}"
        self.load_problem = f"{problem}{kept}; starting with no plans"
        _log.error("%s", self.load_problem)
        self._events.emit(ERROR, self.load_problem, "info")
