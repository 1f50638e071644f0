"""EventBus: the autopilot's announcements (arming, mode changes, refusals, failsafes).

Modules emit events; subscribers (the MAVLink interface turns each into a STATUSTEXT, a
recorder may log them) receive every event in emission order. Severity numbers are MAVLink's
MAV_SEVERITY values (the syslog levels of RFC 5424), so no translation is needed at the edge.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Callable

EMERGENCY = 0  # MAV_SEVERITY_EMERGENCY
ALERT = 1
CRITICAL = 2
ERROR = 3
WARNING = 4
NOTICE = 5
INFO = 6
DEBUG = 7  # MAV_SEVERITY_DEBUG

KINDS = ("arming", "mode", "refusal", "failsafe", "info")

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Event:
    seq: int          # 0, 1, 2 ... in emission order
    severity: int     # MAV_SEVERITY (0 emergency .. 7 debug)
    text: str
    kind: str         # one of KINDS


class EventBus:
    """Synchronous fan-out of events to subscribers.

    A subscriber that raises is logged and counted in `subscriber_errors`; it never stops
    the emitter (the flight loop) nor the other subscribers.
    """

    def __init__(self) -> None:
        self._subscribers: list[Callable[[Event], None]] = []
        self._next_seq = 0
        self.subscriber_errors = 0

    @property
    def emitted_count(self) -> int:
        return self._next_seq

    def subscribe(self, fn: Callable[[Event], None]) -> None:
        if not callable(fn):
            raise TypeError(f"subscriber must be callable, got {fn!r}")
        self._subscribers.append(fn)

    def unsubscribe(self, fn: Callable[[Event], None]) -> None:
        self._subscribers = [s for s in self._subscribers if s != fn]

    def emit(self, severity: int, text: str, kind: str = "info") -> Event:
        if isinstance(severity, bool) or not isinstance(severity, int) or not EMERGENCY <= severity <= DEBUG:
            raise ValueError(f"event severity must be an int 0..7 (MAV_SEVERITY), got {severity!r}")
        if kind not in KINDS:
            raise ValueError(f"event kind must be one of {KINDS}, got {kind!r}")
        if not isinstance(text, str) or not text:
            raise ValueError(f"event text must be a non-empty string, got {text!r}")
        event = Event(self._next_seq, severity, text, kind)
        self._next_seq += 1
        for fn in tuple(self._subscribers):
            try:
                fn(event)
            except Exception:  # a faulty subscriber must not stop the flight loop
                self.subscriber_errors += 1
                _log.exception("event subscriber %r failed on %r", fn, event)
        return event
