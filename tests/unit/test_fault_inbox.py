"""Fault requests at run time (sitl/faults/inbox.py) and the injector's step: a good payload is
queued and acknowledged, a bad one is answered, counted, logged at a limited rate and changes
nothing; a step with no fault, or steady ones, allocates nothing."""

from __future__ import annotations

import logging
import threading
import tracemalloc

import numpy as np
import pytest

from contract.rate_limited_log import RateLimitedLog
from sitl.airframe import load_airframe
from sitl.dynamics import Vehicle
from sitl.faults.inbox import MAX_FAULTS, MAX_PENDING, FaultInbox
from sitl.faults.injector import FaultInjector
from sitl.faults.spec import parse_fault_spec
from sitl.sensors.gps import GpsInterference

S = 1_000_000


class FakeClock:
    def __init__(self):
        self.now_s = 0.0

    def __call__(self) -> float:
        return self.now_s


def inbox_with_log(caplog) -> tuple[FaultInbox, FakeClock]:
    clock = FakeClock()
    limited = RateLimitedLog(logging.getLogger("sitl.faults"), interval_s=5.0, clock=clock)
    caplog.set_level(logging.WARNING, logger="sitl.faults")
    return FaultInbox(4, limited), clock


def test_a_good_payload_is_queued_and_acknowledged():
    inbox = FaultInbox(4)
    inbox.now_us = 12_004_000
    reply = inbox.submit(b"gps-jam@+15")
    assert reply == {"ok": True, "spec": "gps-jam@+15", "kind": "gps-jam", "start_usec": None,
                     "end_usec": 27_004_000, "sim_time_usec": 12_004_000, "faults": []}, reply
    assert [s.text for s in inbox.take()] == ["gps-jam@+15"] and inbox.take() == ()
    assert (inbox.accepted, inbox.rejected) == (1, 0)


BAD_PAYLOADS = [
    (None, "empty payload"),
    (b"", "empty payload"),
    (b"\xff\xfe\x00", "is not UTF-8 text"),
    (b"motor:4", "rotor 4 does not exist"),
    (b"jam", "unknown fault 'jam'"),
    (b"gps-jam@t=1+2", "would end at 3 s; sim time is 10 s"),
    (b'{"spec":"motor:1"}', "unknown fault"),
    (b"motor:1\nmotor:2", "no spaces or control characters"),
    (b"x" * 5000, "payload of 5000 bytes; a fault spec has at most 200 characters"),
    (b"x" * 300, "fault spec of 300 characters, at most 200"),
]


@pytest.mark.parametrize("payload, message", BAD_PAYLOADS, ids=[repr(p)[:20] for p, _ in BAD_PAYLOADS])
def test_a_bad_payload_is_answered_counted_and_changes_nothing(payload, message, caplog):
    inbox, _ = inbox_with_log(caplog)
    inbox.now_us = 10 * S
    reply = inbox.submit(payload)
    assert reply["ok"] is False and message in reply["error"], reply
    assert reply["sim_time_usec"] == 10 * S
    assert inbox.take() == () and (inbox.accepted, inbox.rejected) == (0, 1)
    assert len(caplog.records) == 1 and message in caplog.records[0].getMessage(), caplog.text


def test_bad_payloads_are_logged_once_per_interval_with_the_count(caplog):
    inbox, clock = inbox_with_log(caplog)
    for _ in range(50):
        inbox.submit(b"bogus")
    clock.now_s = 6.0
    inbox.submit(b"bogus")
    lines = [r.getMessage() for r in caplog.records]
    assert inbox.rejected == 51 and len(lines) == 2, lines
    assert "(+49 more fault_rejected since last report)" in lines[1], lines[1]


def test_the_inbox_is_bounded_but_a_clear_gets_through():
    inbox = FaultInbox(4)
    inbox.scheduled_count = MAX_FAULTS - 1
    assert inbox.submit(b"motor:0")["ok"]
    full = inbox.submit(b"motor:1")
    assert not full["ok"] and f"at most {MAX_FAULTS}" in full["error"], full
    assert inbox.submit(b"clear")["ok"], "a clear must always be accepted"
    inbox.scheduled_count = 0
    inbox.take()
    for _ in range(MAX_PENDING):
        inbox.submit(b"clear")
    queued = inbox.submit(b"clear")
    assert not queued["ok"] and "wait for the next step" in queued["error"], queued
    assert len(inbox.take()) == MAX_PENDING


def test_future_clears_count_against_the_bound_and_a_clear_due_now_gets_through():
    inbox = FaultInbox(4)
    inbox.now_us = 10 * S
    replies = [inbox.submit(b"clear@t=1000") for _ in range(MAX_FAULTS + 1)]
    accepted = sum(r["ok"] for r in replies)
    assert accepted == MAX_FAULTS and f"at most {MAX_FAULTS}" in replies[-1]["error"], \
        f"{accepted} future clears accepted of {len(replies)}, bound {MAX_FAULTS}: {replies[-1]}"
    for due_now in (b"clear", b"clear@t=10", b"clear@t=3"):
        reply = inbox.submit(due_now)
        assert reply["ok"] and reply["start_usec"] is None, (due_now, reply)


def test_the_injector_counts_future_clears_until_they_apply():
    inbox = FaultInbox(4)
    injector = FaultInjector(RecordingVehicle(), GpsInterference(), inbox)
    for text in ("clear@t=2", "motor:1", "clear@t=1"):
        assert inbox.submit(text.encode())["ok"]
    injector.step(S // 2)
    assert inbox.scheduled_count == 3, f"{inbox.scheduled_count} held, {injector.report}"
    injector.step(S)           # clear@t=1 removes the two before it, clear@t=2 among them
    assert inbox.scheduled_count == 0 and injector.report == (), \
        f"{inbox.scheduled_count} held after the clear: {injector.report}"
    assert inbox.submit(b"clear")["ok"]
    injector.step(S + 4000)    # a clear due now is applied at once and never counted
    assert inbox.scheduled_count == 0, inbox.scheduled_count


@pytest.mark.parametrize("text", [
    "gps-jam@t=5+10",      # a start in the past: from the next step, its end kept
    "motor:1@t=20+5",      # a start ahead
    "gust:1,0,0@t=12",     # until a clear
])
def test_the_acknowledged_window_is_the_scheduled_one(text):
    inbox = FaultInbox(4)
    injector = FaultInjector(RecordingVehicle(), GpsInterference(), inbox)
    inbox.now_us = 10 * S
    reply = inbox.submit(text.encode())
    next_step_us = 10 * S + 4000
    injector.step(next_step_us)
    (entry,) = injector.schedule.entries
    acknowledged = (next_step_us if reply["start_usec"] is None else reply["start_usec"],
                    reply["end_usec"])
    assert acknowledged == (entry.start_us, entry.end_us), \
        f"{text}: acknowledged {reply}, scheduled {entry.start_us}..{entry.end_us} us"


def test_submissions_from_many_threads_are_all_counted():
    inbox = FaultInbox(4)
    payloads = [b"gust:1,0,0", b"nonsense"] * 200

    def submit_all(part):
        for payload in part:
            inbox.submit(payload)
            inbox.take()

    threads = [threading.Thread(target=submit_all, args=(payloads[k::4],)) for k in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert (inbox.accepted, inbox.rejected) == (200, 200), (inbox.accepted, inbox.rejected)


class BrokenQuery:
    """A Zenoh query whose reply fails, as when the querier has gone."""
    key_expr = "sitl/0/fault"

    def __init__(self, payload: bytes):
        self.payload = type("Payload", (), {"to_bytes": lambda _self: payload})()

    def reply(self, key_expr, payload):
        raise RuntimeError("the query has timed out")


def test_a_reply_that_fails_is_a_rate_limited_warning_and_the_spec_stays_queued(caplog):
    from sitl.telemetry import ZenohTelemetry

    caplog.set_level(logging.WARNING, logger="sitl.telemetry")
    inbox = FaultInbox(4)
    telemetry = ZenohTelemetry(0, fault_inbox=inbox)      # never started: the handler alone
    for _ in range(3):
        telemetry._on_fault_query(BrokenQuery(b"gps-jam"))
    lines = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(lines) == 1 and "could not answer a query on sitl/0/fault" in lines[0] \
        and "the query has timed out" in lines[0], lines
    assert inbox.accepted == 3 and len(inbox.take()) == 3, inbox.accepted


class RecordingVehicle:
    """Counts the rotor-table writes the injector makes."""
    n_rotors = 4

    def __init__(self):
        self.calls = []

    def set_rotor_faults(self, thrust_scale, stopped):
        self.calls.append((np.array(thrust_scale).tolist(), np.array(stopped).tolist()))


def test_the_injector_writes_the_rotor_table_only_when_it_changes():
    vehicle = RecordingVehicle()
    gps = GpsInterference()
    injector = FaultInjector(vehicle, gps, FaultInbox(4))
    injector.add(parse_fault_spec("prop:1:0.25@t=1+1", 4), now_us=0)
    injector.add(parse_fault_spec("gps-spoof:1,2,3@t=1.5+1", 4), now_us=0)
    for t_us in range(0, 3 * S, 4000):
        injector.step(t_us)
        if t_us == 1_600_000:
            assert (gps.offset_ned_m, gps.jammed) == ([1.0, 2.0, 3.0], False), gps.offset_ned_m
    assert vehicle.calls == [([1.0, 0.75, 1.0, 1.0], [False] * 4), ([1.0] * 4, [False] * 4)], vehicle.calls
    assert gps.offset_ned_m == [0.0, 0.0, 0.0] and injector.report == ()


class NoFaults:
    """The loop's cost without an injector: the same calls, doing nothing."""

    def step(self, t_us):
        pass

    def wind_ned_m_s(self, wind):
        return wind


def step_peak_bytes(injector, start_us: int) -> int:
    wind = np.zeros(3)
    for k in range(10):
        injector.step(start_us + k * 4000)
    tracemalloc.start()
    try:
        for k in range(10, 210):
            injector.step(start_us + k * 4000)
            injector.wind_ned_m_s(wind)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_a_step_without_faults_or_with_steady_ones_allocates_nothing():
    vehicle = Vehicle(load_airframe("quad_x"))
    baseline_b = step_peak_bytes(NoFaults(), 0)
    idle_b = step_peak_bytes(FaultInjector(vehicle, GpsInterference(), FaultInbox(4)), 0)
    steady = FaultInjector(vehicle, GpsInterference(), FaultInbox(4))
    for text in ("motor:2", "gust:3,0,0", "gps-spoof:1,0,0", "prop:0:0.3"):
        steady.add(parse_fault_spec(text, 4), now_us=0)
    steady_b = step_peak_bytes(steady, 0)
    assert idle_b - baseline_b < 64 and steady_b - baseline_b < 64, \
        f"peak {idle_b} B without faults, {steady_b} B with steady ones, {baseline_b} B for the loop alone"
