"""Which faults act at a sim time, and what they add up to: pure bookkeeping in integer us.

A fault acts at the steps whose time t satisfies start <= t < end (end: start + duration, or
never until a clear). A clear at time T removes every fault added before it, active or not.
Faults of one kind add up: two spoofs' offsets and two gusts' winds sum, two prop faults on one
rotor multiply what is left (0.7 x 0.5 = 0.35 of the thrust), a stopped motor stops its rotor
whatever else acts on it. `FaultSchedule.advance(t_us)` moves the bookkeeping to t_us and says
what started and ended; `effects` holds what acts at that time (arrays reused, never replaced).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sitl.environment.gust import gust_factor
from sitl.faults.spec import (Clear, FaultSpec, GpsJam, GpsSpoof, Gust, MotorStop, PropDamage,
                              US_PER_S)


@dataclass
class ScheduledFault:
    """One fault of the schedule: its spec, when it acts (us of sim time), whether it has begun."""
    seq: int                     # order of arrival: a clear removes the faults of lower seq
    spec: FaultSpec
    start_us: int
    end_us: int | None           # None: until a clear
    active: bool = False

    @property
    def state(self) -> str:
        return "active" if self.active else "scheduled"

    def report(self) -> dict:
        """The entry as `sitl/{i}/status` and the fault key's reply list it (docs/telemetry.md)."""
        return {"spec": self.spec.text, "kind": self.spec.kind, "state": self.state,
                "start_usec": self.start_us, "end_usec": self.end_us}


class FaultEffects:
    """What the active faults do at one time (containers reused by every update; plain lists
    where the loop compares or copies them, a few items each)."""

    __slots__ = ("thrust_scale", "stopped", "gps_jammed", "gps_offset_ned_m",
                 "gps_vel_offset_ned_m_s", "gust_ned_m_s", "gusting", "_healthy", "_running")

    def __init__(self, n_rotors: int) -> None:
        self._healthy = (1.0,) * n_rotors
        self._running = (False,) * n_rotors
        self.thrust_scale = list(self._healthy)   # per rotor, fraction of thrust and torque left
        self.stopped = list(self._running)        # per rotor, motor stopped
        self.gps_jammed = False
        self.gps_offset_ned_m = [0.0, 0.0, 0.0]          # m NED, spoofed position offset
        self.gps_vel_offset_ned_m_s = [0.0, 0.0, 0.0]    # m/s NED, spoofed velocity offset
        self.gust_ned_m_s = np.zeros(3)                  # m/s NED, added to the mean wind
        self.gusting = False                             # gust_ned_m_s is not zero

    def reset(self) -> None:
        self.thrust_scale[:] = self._healthy
        self.stopped[:] = self._running
        self.gps_jammed = False
        self.gps_offset_ned_m[:] = _ZERO3
        self.gps_vel_offset_ned_m_s[:] = _ZERO3
        self.gust_ned_m_s[:] = 0.0
        self.gusting = False


_ZERO3 = (0.0, 0.0, 0.0)


class FaultSchedule:
    """The faults of one simulator, kept in arrival order."""

    def __init__(self, n_rotors: int) -> None:
        self.n_rotors = n_rotors
        self.entries: list[ScheduledFault] = []
        self.effects = FaultEffects(n_rotors)
        self._next_seq = 0
        self._next_change_us = math.inf   # the earliest start, end or clear still ahead
        self._varying = False             # a spoof on its ramp or a gust on an edge: effects change each step

    def add(self, spec: FaultSpec, now_us: int) -> ScheduledFault:
        """Schedule `spec` given at sim time now_us, over `spec.window(now_us)`: a start before
        now (or none) is now; the end stays start + duration of the spec (a fault whose end has
        passed never acts)."""
        start_us, end_us = spec.window(now_us)
        entry = ScheduledFault(self._next_seq, spec, start_us, end_us)
        self._next_seq += 1
        self.entries.append(entry)
        self._next_change_us = min(self._next_change_us, start_us)
        return entry

    def due(self, t_us: int) -> bool:
        """advance(t_us) would change something: a start, end or clear is due, or an active
        fault's effect varies in time."""
        return t_us >= self._next_change_us or self._varying

    def advance(self, t_us: int) -> list[tuple[str, ScheduledFault]]:
        """Apply the clears, starts and ends due at t_us and recompute `effects`; returns the
        transitions in order: ("cleared" | "applied" | "started" | "ended" | "expired", entry);
        "expired": ended without ever acting."""
        if t_us < self._next_change_us:       # nothing starts or ends: only a ramp or an edge moves
            self._compute_effects(t_us)
            return []
        transitions = self._apply_clears(t_us)
        kept = []
        for entry in self.entries:
            if entry.end_us is not None and entry.end_us <= t_us:
                transitions.append(("ended" if entry.active else "expired", entry))
                continue
            if not entry.active and entry.start_us <= t_us:
                entry.active = True
                transitions.append(("started", entry))
            kept.append(entry)
        self.entries = kept
        self._next_change_us = min(
            (e.end_us if e.active else e.start_us for e in kept
             if not (e.active and e.end_us is None)), default=math.inf)
        self._compute_effects(t_us)       # may bring _next_change_us forward (a gust's fall)
        return transitions

    def _apply_clears(self, t_us: int) -> list[tuple[str, ScheduledFault]]:
        """Remove what the clears due at t_us remove: every entry below the latest of them (an
        earlier due clear is "applied", anything else "cleared"), in arrival order."""
        last_seq = max((e.seq for e in self.entries if _is_due_clear(e, t_us)), default=None)
        if last_seq is None:
            return []
        transitions = []
        kept = []
        for entry in self.entries:
            if entry.seq > last_seq:
                kept.append(entry)
            else:
                transitions.append(("applied" if _is_due_clear(entry, t_us) else "cleared", entry))
        self.entries = kept
        return transitions

    def _compute_effects(self, t_us: int) -> None:
        fx = self.effects
        fx.reset()
        varying = False
        gust = fx.gust_ned_m_s
        for entry in self.entries:
            if not entry.active:
                continue
            effect = entry.spec.effect
            since_s = (t_us - entry.start_us) / US_PER_S
            if isinstance(effect, MotorStop):
                fx.stopped[effect.rotor] = True
            elif isinstance(effect, PropDamage):
                fx.thrust_scale[effect.rotor] *= 1.0 - effect.thrust_loss
            elif isinstance(effect, GpsJam):
                fx.gps_jammed = True
            elif isinstance(effect, GpsSpoof):
                varying |= _add_spoof(fx, effect, since_s)
            elif isinstance(effect, Gust):
                until_s = math.inf if entry.end_us is None else (entry.end_us - t_us) / US_PER_S
                factor = gust_factor(since_s, until_s, effect.rise_s)
                north, east, down = effect.wind_ned_m_s
                gust[0] += factor * north
                gust[1] += factor * east
                gust[2] += factor * down
                fx.gusting |= factor != 0.0 and (north != 0.0 or east != 0.0 or down != 0.0)
                varying |= factor < 1.0          # on its rise: it changes every step
                if entry.end_us is not None and effect.rise_s > 0.0:
                    fall_us = entry.end_us - round(effect.rise_s * US_PER_S)
                    if fall_us > t_us:           # the fall is ahead: recompute from its start
                        self._next_change_us = min(self._next_change_us, fall_us)
                    else:                        # on its fall
                        varying = True
        self._varying = varying


def _is_due_clear(entry: ScheduledFault, t_us: int) -> bool:
    return isinstance(entry.spec.effect, Clear) and entry.start_us <= t_us


def _add_spoof(fx: FaultEffects, spoof: GpsSpoof, since_s: float) -> bool:
    """Add one spoof's offsets at since_s after its start; True while its ramp runs."""
    ramping = spoof.ramp_s > 0.0 and since_s < spoof.ramp_s
    fraction = since_s / spoof.ramp_s if ramping else 1.0
    rate = 1.0 / spoof.ramp_s if ramping else 0.0         # 1/s: d(fraction)/dt on the ramp
    for axis in range(3):
        fx.gps_offset_ned_m[axis] += fraction * spoof.offset_ned_m[axis]
        fx.gps_vel_offset_ned_m_s[axis] += spoof.vel_offset_ned_m_s[axis] + rate * spoof.offset_ned_m[axis]
    return ramping
