"""A log that says one line per category per interval, however fast bad input arrives."""

from __future__ import annotations

import logging
import time
from typing import Callable

LOG_INTERVAL_S = 5.0   # at most one log line per bad-input category per this many seconds


class RateLimitedLog:
    """Logs at most one line per category per `interval_s` of `clock`, saying how many of that
    category were suppressed since the last line. `allow` is the same gate for anything else
    limited per category (a report on another channel, on another clock)."""

    def __init__(self, logger: logging.Logger, interval_s: float = LOG_INTERVAL_S,
                 clock: Callable[[], float] = time.monotonic):
        self._logger = logger
        self._interval_s = interval_s
        self._clock = clock
        self._last_s: dict[str, float] = {}
        self._suppressed: dict[str, int] = {}

    def allow(self, category: str) -> bool:
        """True at most once per category per interval_s of the clock (a clock that went back, as a
        simulation time after a restart, starts the interval again); each False counts as suppressed."""
        now = self._clock()
        last = self._last_s.get(category)
        if last is not None and 0.0 <= now - last < self._interval_s:
            self._suppressed[category] = self._suppressed.get(category, 0) + 1
            return False
        self._last_s[category] = now
        return True

    def warning(self, category: str, message: str, *args) -> None:
        if not self.allow(category):
            return
        suppressed = self._suppressed.pop(category, 0)
        if suppressed:
            message = f"{message} (+{suppressed} more {category} since last report)"
        self._logger.warning(message, *args)
