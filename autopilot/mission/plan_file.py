"""The plan file of one instance (missions_instance<i>.json in the state directory).

    {"format": "mavsitl-plans", "version": 1,
     "plans": {"mission": {"opaque_id": 123, "items": [ITEM, ...]}, "fence": {...}, "rally": {...}}}

ITEM is an object with MissionItem's fields except mission_type (the plan's): seq, frame,
command, current, autocontinue, param1..param4, x, y, z. A float that is not finite is written
as the string "nan", "inf" or "-inf" (JSON has no such numbers). decode_plans reads every field
strictly and raises PlanFileError naming the file, the plan and the field; the caller also checks
each plan (checks.py) and its stored opaque id against the items, so a file edited by hand or
damaged on disk is caught, never half loaded.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Iterable

from autopilot.mission.checks import TYPE_NAMES
from autopilot.mission.items import INT32_MAX, INT32_MIN, MissionItem
from autopilot.state_file import encode_document

FORMAT_NAME = "mavsitl-plans"
FORMAT_VERSION = 1

_TYPE_OF_NAME = {name: t for t, name in TYPE_NAMES.items()}
_INT_FIELDS = {"seq": (0, 0xFFFF), "frame": (0, 0xFF), "command": (0, 0xFFFF), "current": (0, 0xFF),
               "autocontinue": (0, 0xFF), "x": (INT32_MIN, INT32_MAX), "y": (INT32_MIN, INT32_MAX)}
_FLOAT_FIELDS = ("param1", "param2", "param3", "param4", "z")
_NON_FINITE = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}


class PlanFileError(ValueError):
    """The plan file is not a valid plan document (the text names file, plan and field)."""


def _float_out(value: float) -> float | str:
    if math.isfinite(value):
        return value
    return "nan" if value != value else ("inf" if value > 0 else "-inf")


def encode_plans(plans: Iterable) -> bytes:
    """The file's bytes for these plans (objects with mission_type, items, opaque_id)."""
    body = {}
    for plan in plans:
        items = [{"seq": it.seq, "frame": it.frame, "command": it.command, "current": it.current,
                  "autocontinue": it.autocontinue, **{f: _float_out(getattr(it, f)) for f in _FLOAT_FIELDS},
                  "x": it.x, "y": it.y} for it in plan.items]
        body[TYPE_NAMES[plan.mission_type]] = {"opaque_id": plan.opaque_id, "items": items}
    return encode_document(FORMAT_NAME, FORMAT_VERSION, {"plans": body})


def decode_plans(body: dict, source: Path) -> list[tuple[int, tuple[MissionItem, ...], int]]:
    """(mission_type, items, stored opaque_id) of each plan in the document's body."""
    plans = body.get("plans")
    if not isinstance(plans, dict):
        raise PlanFileError(f"plan file {source} has no 'plans' table")
    out = []
    for name, plan in plans.items():
        where = f"plan file {source}, {name}"
        mission_type = _TYPE_OF_NAME.get(name)
        if mission_type is None:
            raise PlanFileError(f"{where}: not a plan type ({', '.join(_TYPE_OF_NAME)})")
        if not isinstance(plan, dict) or not isinstance(plan.get("items"), list):
            raise PlanFileError(f"{where}: needs an 'items' list")
        opaque_id = _integer(plan.get("opaque_id"), 0, 0xFFFFFFFF, f"{where}, opaque_id")
        items = tuple(_item(raw, mission_type, f"{where}, item {k}") for k, raw in enumerate(plan["items"]))
        out.append((mission_type, items, opaque_id))
    return out


def _item(raw: object, mission_type: int, where: str) -> MissionItem:
    if not isinstance(raw, dict):
        raise PlanFileError(f"{where}: not an object")
    missing = sorted((set(_INT_FIELDS) | set(_FLOAT_FIELDS)) - set(raw))
    if missing:
        raise PlanFileError(f"{where}: missing {', '.join(missing)}")
    ints = {f: _integer(raw[f], lo, hi, f"{where}, {f}") for f, (lo, hi) in _INT_FIELDS.items()}
    floats = {f: _number(raw[f], f"{where}, {f}") for f in _FLOAT_FIELDS}
    return MissionItem(mission_type=mission_type, **ints, **floats)


def _integer(value: object, lo: int, hi: int, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise PlanFileError(f"{where}: {value!r} is not an integer in [{lo}, {hi}]")
    return value


def _number(value: object, where: str) -> float:
    if isinstance(value, str) and value in _NON_FINITE:
        return _NON_FINITE[value]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise PlanFileError(f"{where}: {value!r} is not a number (or \"nan\", \"inf\", \"-inf\")")
    return float(value)
