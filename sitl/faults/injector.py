"""The fault injector: the schedule's effects applied to the vehicle, the GPS and the wind.

The loop calls `step(t_us)` once per sensor step, before the sensors are sampled and the
physics run, and `wind_ned_m_s(wind)` when it advances the wind:

- rotor faults -> `Vehicle.set_rotor_faults` (the rotor table's kF, kM, w_max), only when they
  change; the kernels and their zero-allocation step are untouched;
- GPS jamming and spoofing -> the receiver's `GpsInterference`;
- a gust -> added to the wind the physics see (and the truth and HIL_STATE_QUATERNION report).

Everything depends on the sim time and the schedule only, so the same seed, the same actuator
replies and the same schedule give bit-identical runs. A spec arriving over Zenoh (`inbox`) is
taken at the next step; unless it names a start time, that step is its start, which depends
on when it arrived. With no fault held, or only steady ones, a step writes the inbox's time,
finds its queue empty and compares t_us with the next start, end or clear (`schedule.due`):
no allocation, ~0.3 us; while a spoof's ramp or a gust's edge moves, it recomputes the effects
every step (~3 us; docs/faults.md).
"""

from __future__ import annotations

import logging

import numpy as np

from sitl.faults.inbox import FaultInbox, is_held
from sitl.faults.schedule import FaultSchedule
from sitl.faults.spec import FaultSpec

log = logging.getLogger("sitl.faults")

_VERBS = {"started": "started", "ended": "ended", "expired": "ended before it could act",
          "cleared": "cleared", "applied": "applied"}


class FaultInjector:
    """One simulator's faults: `add` at start-up, `inbox` at run time, `step` every step."""

    def __init__(self, vehicle, gps_interference, inbox: FaultInbox | None = None) -> None:
        self._vehicle = vehicle
        self._gps = gps_interference
        self.inbox = inbox
        self.schedule = FaultSchedule(vehicle.n_rotors)
        self._applied_scale = [1.0] * vehicle.n_rotors      # what the rotor table holds now
        self._applied_stopped = [False] * vehicle.n_rotors
        self._wind = np.zeros(3)        # the wind with the gust, returned by wind_ned_m_s
        self.report: tuple[dict, ...] = ()

    def add(self, spec: FaultSpec, now_us: int) -> None:
        """Schedule a spec (the command line's, given before the run at now_us)."""
        entry = self.schedule.add(spec, now_us)
        log.info("fault %s scheduled: from sim t=%.6f s%s", spec.text, entry.start_us / 1e6,
                 "" if entry.end_us is None else f" to {entry.end_us / 1e6:.6f} s")
        self._report(now_us)

    def step(self, t_us: int) -> None:
        """Take the inbox, then move the faults to sim time t_us and apply what changed."""
        inbox = self.inbox
        if inbox is not None:
            inbox.now_us = t_us
            for spec in inbox.take():
                self.add(spec, t_us)
        schedule = self.schedule
        if not schedule.due(t_us):
            return
        transitions = schedule.advance(t_us)
        for what, entry in transitions:
            log.info("fault %s %s at sim t=%.6f s", entry.spec.text, _VERBS[what], t_us / 1e6)
        self._apply(schedule.effects)
        if transitions:
            self._report(t_us)

    def _apply(self, fx) -> None:
        if fx.thrust_scale != self._applied_scale or fx.stopped != self._applied_stopped:
            self._vehicle.set_rotor_faults(fx.thrust_scale, fx.stopped)
            self._applied_scale[:] = fx.thrust_scale
            self._applied_stopped[:] = fx.stopped
        gps = self._gps
        gps.jammed = fx.gps_jammed
        gps.offset_ned_m[:] = fx.gps_offset_ned_m
        gps.vel_offset_ned_m_s[:] = fx.gps_vel_offset_ned_m_s

    def wind_ned_m_s(self, wind_ned_m_s: np.ndarray) -> np.ndarray:
        """The wind the physics see: wind_ned_m_s (NED m/s) plus the active gusts. Without a
        gust the same array; else an internal buffer the next call overwrites."""
        effects = self.schedule.effects
        if not effects.gusting:
            return wind_ned_m_s
        np.add(wind_ned_m_s, effects.gust_ned_m_s, out=self._wind)
        return self._wind

    def _report(self, now_us: int) -> None:
        self.report = tuple(entry.report() for entry in self.schedule.entries)
        if self.inbox is not None:
            self.inbox.report = self.report
            self.inbox.scheduled_count = sum(is_held(e.spec, now_us) for e in self.schedule.entries)

    def status(self) -> dict:
        """The `faults` and `fault_requests` fields of `sitl/{i}/status` (docs/telemetry.md)."""
        inbox = self.inbox
        return {"faults": list(self.report),
                "fault_requests": {"accepted": inbox.accepted if inbox else 0,
                                   "rejected": inbox.rejected if inbox else 0}}
