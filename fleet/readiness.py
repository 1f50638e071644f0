"""Watches the autopilots of a stack over Zenoh until every one reports itself ready.

An autopilot is ready when its status message (`autopilot/{i}/status`, JSON) says so: the
estimator has converged and every pre-arm check passes, i.e. a ground station could arm it now.
Until then `describe()` names what each instance is still waiting for (the failing checks), for
the launcher's progress lines.
"""

from __future__ import annotations

import json
import threading
from typing import Any

from contract import autopilot_keys

AUTOPILOT_STATUS_KEYS = autopilot_keys.ALL_STATUS  # one JSON status per instance


def instance_of_key(key: str) -> int | None:
    """'autopilot/3/status' -> 3; None for a key not of that shape."""
    parts = key.split("/")
    if len(parts) != 3 or not parts[1].isdigit():
        return None
    return int(parts[1])


def status_summary(status: dict[str, Any]) -> tuple[bool, str]:
    """(ready, what it is waiting for) from one autopilot status payload."""
    checks = [c for c in status.get("checks", ()) if isinstance(c, dict)]
    failing = [c.get("name", "?") for c in checks if not c.get("ok", False)]
    # checks_ok: every preflight check of the commander passes (autopilot/telemetry.py)
    ready = bool(status.get("checks_ok", False)) and bool(checks) and not failing
    if ready:
        return True, "ready"
    if failing:
        return False, "waiting for " + ", ".join(failing)
    if not checks:
        return False, "no preflight checks reported yet"
    return False, "not ready"


class ReadinessMonitor:
    """Subscribes to every autopilot status on `session`; thread-safe queries."""

    def __init__(self, session: Any, instances):
        self.instances = tuple(instances)
        self._lock = threading.Lock()
        self._state: dict[int, tuple[bool, str]] = {}
        self._subscriber = session.declare_subscriber(AUTOPILOT_STATUS_KEYS, self._on_sample)

    def _on_sample(self, sample: Any) -> None:
        instance = instance_of_key(str(sample.key_expr))
        if instance is None or instance not in self.instances:
            return
        try:
            status = json.loads(sample.payload.to_bytes())
        except (ValueError, UnicodeDecodeError):
            summary = (False, "unreadable status")
        else:
            summary = status_summary(status) if isinstance(status, dict) else (False, "unreadable status")
        with self._lock:
            self._state[instance] = summary

    def ready(self, instance: int) -> bool:
        with self._lock:
            return self._state.get(instance, (False, ""))[0]

    def all_ready(self) -> bool:
        return all(self.ready(i) for i in self.instances)

    def describe(self) -> str:
        with self._lock:
            parts = [f"vehicle {i}: {self._state.get(i, (False, 'no status yet'))[1]}" for i in self.instances]
        return "; ".join(parts)

    def close(self) -> None:
        try:
            self._subscriber.undeclare()
        except Exception:  # the session may already be closed; nothing left to release then
            pass
