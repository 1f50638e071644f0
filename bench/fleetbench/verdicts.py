"""The bench's targets: one (passed, text) per target."""
from __future__ import annotations

import math

from .key_kinds import NOMINAL_HZ
from .measure import Run
from .memory import memory_verdict
from .monitor_watch import MONITOR_REFRESH_S, newest_age_s
from .recording_figures import KindFigures

RATE_TOLERANCE = 0.05         # relative: a vehicle keeps its rate within 5 % of nominal x speed
MONITOR_SHARE = 0.99          # of the samples the recorder got in the same wall interval
MONITOR_REFRESH_SHARE = 0.9   # of the requested snapshot rate
MAX_NEWEST_AGE_S = 0.5        # wall s: the monitor's freshest sample is never older than this


def monitor_share(run: Run) -> tuple[int, int]:
    """(samples the monitor ingested, samples the recorder got) between the first and the last
    snapshot of the run, by the monitor's own sample counter and the recording's receive times."""
    (wall0, first), (wall1, last) = run.snapshots[0], run.snapshots[-1]
    return last["samples"] - first["samples"], run.recording.samples_between(wall0, wall1)


def verdicts(run: Run, args) -> list[tuple[bool, str]]:
    return [rate_verdict(run, args), recorder_verdict(run), speed_verdict(run, args),
            monitor_verdict(run, args), memory_verdict(run.memory)]


def rate_verdict(run: Run, args) -> tuple[bool, str]:
    short = []
    for kind, nominal in NOMINAL_HZ.items():
        rates = run.recording.kinds.get(kind, KindFigures()).rates_hz
        floor = (1 - RATE_TOLERANCE) * nominal * args.speed
        low = min(rates.values(), default=0.0)
        if len(rates) < args.vehicles or low < floor:
            short.append(f"{kind} min {low:.3g} Hz < {floor:.3g} over {len(rates)} vehicles")
    return (not short, "every vehicle keeps its telemetry rate (within "
            f"{RATE_TOLERANCE:.0%} of nominal x speed)" + (": " + "; ".join(short) if short else ""))


def recorder_verdict(run: Run) -> tuple[bool, str]:
    figures = run.recording
    dropped = sum(k.dropped for k in figures.kinds.values())
    return (dropped == 0 and run.recorder_exit == 0,
            f"recorder drops nothing: {dropped} seq gaps in {figures.total_samples} samples, "
            f"exit {run.recorder_exit}")


def speed_verdict(run: Run, args) -> tuple[bool, str]:
    factors = list(run.recording.real_time_factor.values())
    low_rtf = min(factors, default=0.0)
    return (len(factors) == args.vehicles and low_rtf >= (1 - RATE_TOLERANCE) * args.speed,
            f"simulators keep --speed {args.speed:g}: slowest {low_rtf:.3f}x over {len(factors)}")


def monitor_verdict(run: Run, args) -> tuple[bool, str]:
    """The monitor keeps up when it sees every vehicle, ingests what the recorder got, redraws
    at the asked rate and its freshest sample stays fresh."""
    if len(run.snapshots) < 2:
        return False, "monitor keeps up: fewer than 2 snapshots"
    last = run.snapshots[-1][1]
    refresh_hz = len(run.snapshots) / run.monitor_wall_s
    ages = [a for a in (newest_age_s(s) for _, s in run.snapshots) if a is not None]
    ingested, recorded = monitor_share(run)
    share = ingested / max(recorded, 1)
    ok = (len(last["vehicles"]) == args.vehicles and share >= MONITOR_SHARE and bool(ages)
          and max(ages) <= MAX_NEWEST_AGE_S and refresh_hz >= MONITOR_REFRESH_SHARE / MONITOR_REFRESH_S)
    return ok, (f"monitor keeps up: {len(last['vehicles'])}/{args.vehicles} vehicles, "
                f"{share * 100:.1f} % of the recorder's samples (>= {MONITOR_SHARE:.0%}), refresh "
                f"{refresh_hz:.2f} Hz (>= {MONITOR_REFRESH_SHARE / MONITOR_REFRESH_S:.1f}), newest sample "
                f"at most {max(ages, default=math.inf) * 1e3:.0f} ms old (<= {MAX_NEWEST_AGE_S * 1e3:.0f})")
