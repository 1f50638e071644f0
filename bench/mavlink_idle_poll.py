"""What an idle MavlinkInterface.poll costs (nothing due, nothing received), beside a floor
measured in the same run (not a test: printed figures).

    python bench/mavlink_idle_poll.py [--polls 5000] [--repeats 5]

The interface is the unit tests' one (tests/unit/mavlink_fake_app.py: a FakeApp, one GCS link on
loopback UDP with a pymavlink client). Time advances 100 us per poll; polls at which a stream is
due are run but not timed, so what is timed is a poll that finds nothing to receive and nothing
to send. The floor is what such a poll cannot avoid: one non-blocking receive that finds nothing
on every link's socket. Best of --repeats for both. The lockstep loop polls 250 times per sim
second, 6250 times a second at 25x real time: BOUND_US per poll is 12.5 % of a core, and the
bench exits 1 above it (the bound the unit suite asserted before this measurement moved here).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests" / "unit"))

from floor_verdict import print_verdict  # noqa: E402  (bench/, the script's folder)
from mavlink_fake_app import Bench  # noqa: E402

POLL_STEP_US = 100
BOUND_US = 20.0


def idle_poll_us(bench: Bench, polls: int) -> float:
    """Mean wall time of the idle polls among `polls` polls (the due ones run untimed)."""
    iface, t = bench.iface, bench.app.t_us
    n, spent = 0, 0.0
    for _ in range(polls):
        t += POLL_STEP_US
        if t >= min(link.scheduler.next_due_us for link in iface.links):
            iface.poll(t)
            bench.client.drain()
            continue
        t0 = time.perf_counter()
        iface.poll(t)
        spent += time.perf_counter() - t0
        n += 1
    bench.app.t_us = t
    return spent / max(n, 1) * 1e6


def empty_receive_us(bench: Bench, polls: int) -> float:
    """Mean wall time of one empty non-blocking receive on every link: the floor of a poll."""
    receivers = [link.endpoint.recv for link in bench.iface.links]
    start = time.perf_counter()
    for _ in range(polls):
        for recv in receivers:
            recv()
    return (time.perf_counter() - start) / polls * 1e6


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--polls", type=int, default=5000, help="polls per run")
    parser.add_argument("--repeats", type=int, default=5, help="runs; the best one is printed")
    args = parser.parse_args()
    bench = Bench()
    try:
        bench.step(1)
        poll_us, floor_us = [], []
        for _ in range(args.repeats):
            poll_us.append(idle_poll_us(bench, args.polls))
            floor_us.append(empty_receive_us(bench, args.polls))
        links = len(bench.iface.links)
    finally:
        bench.close()
    best, floor = min(poll_us), min(floor_us)
    print(f"idle MavlinkInterface.poll, {links} link(s): {best:.2f} us per poll, best of {args.repeats} "
          f"(all: {', '.join(f'{u:.2f}' for u in poll_us)})")
    print(f"floor, one empty non-blocking receive per link: {floor:.2f} us")
    return print_verdict(best, floor, BOUND_US, "idle poll", digits=2)


if __name__ == "__main__":
    sys.exit(main())
