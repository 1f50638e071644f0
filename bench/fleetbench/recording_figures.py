"""Figures of a `sitl record` recording: per key kind the wall rate of each vehicle, samples
and seq gaps; every simulator's real-time factor; receive times for the monitor's share."""
from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from pathlib import Path

from fleet.recording.reader import read_recording
from fleet.recording.sequence import SequenceTracker

from .key_kinds import US_PER_S, kind_and_instance

TRUTH_KIND = "sitl/truth"


@dataclass
class KindFigures:
    """One key kind over the vehicles: wall rate of each vehicle (Hz), samples, seq gaps."""
    rates_hz: dict[int, float] = field(default_factory=dict)
    samples: int = 0
    dropped: int = 0
    seq_restarts: int = 0


@dataclass
class RecordingFigures:
    kinds: dict[str, KindFigures]
    other_keys: dict[str, int]           # keys not of the {root}/{i}/{leaf} form: samples
    total_samples: int
    span_s: float
    real_time_factor: dict[int, float]   # instance -> sim s per wall s (truth time_usec)
    malformed: int
    recv_wall_s: list[float]             # every sample's receive time (unix s), sorted

    def samples_between(self, t0_wall_s: float, t1_wall_s: float) -> int:
        return bisect.bisect_right(self.recv_wall_s, t1_wall_s) - bisect.bisect_left(self.recv_wall_s, t0_wall_s)


def _rate_hz(times_s: list[float]) -> float:
    """Samples per second over a key's own span (start-up of the recorder excluded)."""
    if len(times_s) < 2 or times_s[-1] <= times_s[0]:
        return 0.0
    return (len(times_s) - 1) / (times_s[-1] - times_s[0])


def real_time_factors(recording) -> dict[int, float]:
    """instance -> sim s per wall s, from the truth's time_usec against its receive times."""
    factors = {}
    for key in recording.keys():
        split = kind_and_instance(key)
        if split is None or split[0] != TRUTH_KIND:
            continue
        rows = [(s["recv_wall_s"], s["payload"]["time_usec"]) for s in recording.samples
                if s["key"] == key and isinstance(s["payload"], dict) and "time_usec" in s["payload"]]
        if len(rows) >= 2 and rows[-1][0] > rows[0][0]:
            factors[split[1]] = ((rows[-1][1] - rows[0][1]) / US_PER_S) / (rows[-1][0] - rows[0][0])
    return factors


def analyse_recording(path: Path) -> RecordingFigures:
    recording = read_recording(path)
    samples = [s for s in recording.samples if not s["key"].startswith("#")]
    times: dict[str, list[float]] = {}
    for s in samples:
        times.setdefault(s["key"], []).append(s["recv_wall_s"])
    tracker = SequenceTracker()
    for s in samples:
        payload = s["payload"]
        tracker.add(s["key"], payload.get("seq") if isinstance(payload, dict) else None)
    kinds: dict[str, KindFigures] = {}
    other: dict[str, int] = {}
    for key, key_times in times.items():
        split = kind_and_instance(key)
        if split is None:
            other[key] = len(key_times)
            continue
        figures = kinds.setdefault(split[0], KindFigures())
        figures.rates_hz[split[1]] = _rate_hz(key_times)
        counts = tracker.keys[key]
        figures.samples += counts.samples
        figures.dropped += counts.dropped
        figures.seq_restarts += counts.seq_restarts
    all_times = [t for key_times in times.values() for t in key_times]
    summary = next((s["payload"] for s in recording.samples if s["key"] == "#record/summary"), {})
    return RecordingFigures(kinds=kinds, other_keys=other, total_samples=len(samples),
                            span_s=max(all_times) - min(all_times) if all_times else 0.0,
                            real_time_factor=real_time_factors(recording),
                            malformed=int(summary.get("malformed", 0)), recv_wall_s=sorted(all_times))
