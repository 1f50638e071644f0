"""Fault specs arriving at run time (the Zenoh queryable `sitl/{i}/fault`), handed to the loop.

`submit` runs on a Zenoh thread: it parses the payload (one spec, UTF-8), checks it against this
vehicle (rotor indices, a duration already over) and queues it for the loop, which takes the
queue at its next step (`take`). It returns the reply the querier gets, JSON-ready:

    {"ok": true, "spec": "motor:2@t=30", "kind": "motor", "start_usec": 30000000,
     "end_usec": null, "sim_time_usec": 12004000, "faults": [...]}
    {"ok": false, "error": "'motor:9': rotor 9 does not exist: ...", "sim_time_usec": 12004000}

`start_usec` and `end_usec` are `FaultSpec.window` at the loop's last step time, the window the
schedule gives the spec: `start_usec` null when it starts at the next step (no start, or one
not after that time); `end_usec` null until a clear. An end counted from the next step (a spec
without a start) is counted here from the last step, up to one sensor step earlier than the
schedule will count it (the step that takes the spec is not known yet). `faults` is the schedule as
the loop last reported it (before this spec is added). A rejected payload changes nothing; it
is counted (`rejected`) and logged at most once per RateLimitedLog interval.
"""

from __future__ import annotations

import logging
import threading
from collections import deque

from contract.rate_limited_log import RateLimitedLog
from sitl.faults.spec import (MAX_SPEC_CHARS, Clear, FaultSpec, FaultSpecError, parse_fault_spec,
                              seconds_text)

log = logging.getLogger("sitl.faults")

MAX_FAULTS = 32      # faults and future clears held at once (a clear due now is always accepted)
MAX_PENDING = 64     # specs queued for the next step (the loop may be paused)


class FaultInbox:
    """Thread-safe queue of accepted specs with the counts of accepted and rejected payloads."""

    def __init__(self, n_rotors: int, limited_log: RateLimitedLog | None = None) -> None:
        self.n_rotors = n_rotors
        self.now_us = 0                 # sim time of the loop's last step (the loop writes it)
        self.report: tuple[dict, ...] = ()   # the schedule as last reported (the loop writes it)
        self.scheduled_count = 0        # faults and future clears the schedule holds (the loop writes it)
        self.accepted = 0
        self.rejected = 0
        self._limited = limited_log or RateLimitedLog(log)
        self._pending: deque[FaultSpec] = deque()
        self._lock = threading.Lock()

    def submit(self, payload: bytes | None) -> dict:
        """Parse, check and queue one spec; the reply (see the module docstring)."""
        now_us = self.now_us
        try:
            spec = self._parse(payload, now_us)
            with self._lock:
                self._check_room(spec, now_us)
                self._pending.append(spec)
                self.accepted += 1
        except FaultSpecError as exc:
            with self._lock:
                self.rejected += 1
                self._limited.warning("fault_rejected", "fault request rejected at sim t=%.6f s: "
                                      "%s", now_us / 1e6, exc)
            return {"ok": False, "error": str(exc), "sim_time_usec": now_us}
        start_us, end_us = spec.window(now_us)
        return {"ok": True, "spec": spec.text, "kind": spec.kind,
                "start_usec": start_us if start_us > now_us else None, "end_usec": end_us,
                "sim_time_usec": now_us, "faults": list(self.report)}

    def _parse(self, payload, now_us: int) -> FaultSpec:
        if payload is None or len(payload) == 0:
            raise FaultSpecError("empty payload: send one fault spec (docs/faults.md)")
        if len(payload) > 4 * MAX_SPEC_CHARS:     # UTF-8: at most 4 bytes a character
            raise FaultSpecError(f"payload of {len(payload)} bytes; a fault spec has at most "
                                 f"{MAX_SPEC_CHARS} characters")
        try:
            text = bytes(payload).decode("utf-8")
        except UnicodeDecodeError:
            raise FaultSpecError(f"payload of {len(payload)} bytes is not UTF-8 text") from None
        spec = parse_fault_spec(text, self.n_rotors)
        _, end_us = spec.window(now_us)
        if end_us is not None and end_us <= now_us:
            raise FaultSpecError(f"{spec.text!r} would end at {seconds_text(end_us)} s; sim time "
                                 f"is {seconds_text(now_us)} s")
        return spec

    def _check_room(self, spec: FaultSpec, now_us: int) -> None:
        if len(self._pending) >= MAX_PENDING:
            raise FaultSpecError(f"{len(self._pending)} requests wait for the next step "
                                 f"(at most {MAX_PENDING}); is the simulation paused?")
        if not is_held(spec, now_us):
            return                                  # a clear due now: always accepted
        held = self.scheduled_count + sum(is_held(s, now_us) for s in self._pending)
        if held >= MAX_FAULTS:
            raise FaultSpecError(f"{held} faults or future clears held, at most {MAX_FAULTS}: "
                                 f"send `clear` first")

    def take(self) -> tuple[FaultSpec, ...]:
        """The specs queued since the last call, in arrival order (the loop's thread)."""
        if not self._pending:
            return ()
        with self._lock:
            specs = tuple(self._pending)
            self._pending.clear()
        return specs


def is_held(spec: FaultSpec, now_us: int) -> bool:
    """True for what counts against MAX_FAULTS at sim time now_us: any fault, and a clear that
    starts after now_us (it waits in the schedule); a clear due now leaves at the next step."""
    return not isinstance(spec.effect, Clear) or (spec.start_us is not None
                                                  and spec.start_us > now_us)
