"""One mission type of the plan source (fence or rally points), prepared once per plan.

The plan source (the MAVLink side's plan store) has `get(mission_type) -> plan` (plan.items, a
tuple; None when it holds none) and `subscribe(callback(mission_type))`. Its consumers turn the
items into local-frame geometry, which needs the estimator's local origin: `items_if_due(origin)`
hands the items over once after each new plan or new origin, and None otherwise, so the
geometry is built once per plan, not per step. Without a source nothing is ever due.
"""
from __future__ import annotations


class PlanFollower:
    def __init__(self, source, mission_type: int) -> None:
        self._source = source
        self._type = int(mission_type)
        self._changed = True
        self._origin = None
        if source is not None:
            source.subscribe(self._on_plan_changed)

    @property
    def has_source(self) -> bool:
        return self._source is not None

    def _on_plan_changed(self, mission_type) -> None:
        if mission_type == self._type:
            self._changed = True

    def items_if_due(self, origin) -> tuple | None:
        """The items when they need (re)building in origin's frame, else None."""
        if self._source is None or origin is None:
            return None
        if not self._changed and (origin is self._origin or origin == self._origin):
            return None
        self._changed = False
        self._origin = origin
        plan = self._source.get(self._type)
        return tuple(plan.items) if plan is not None else ()
