"""The fault schedule (sitl/faults/schedule.py) and the gust's shape: which faults act at a sim
time, what they add up to, what a clear removes, and MIL-F-8785C's 1 - cosine rise."""

from __future__ import annotations

import math

import pytest

from sitl.environment.gust import gust_factor
from sitl.faults.schedule import FaultSchedule
from sitl.faults.spec import parse_fault_spec

S = 1_000_000   # us per s
STEP_US = 4000  # one sensor step


def schedule_of(*texts: str, now_us: int = 0) -> FaultSchedule:
    schedule = FaultSchedule(4)
    for text in texts:
        schedule.add(parse_fault_spec(text, 4), now_us)
    return schedule


def run(schedule: FaultSchedule, until_us: int, start_us: int = 0) -> dict[int, list[str]]:
    """Advance every sensor step from start_us to until_us; {t_us: transitions} where any."""
    seen = {}
    for t_us in range(start_us, until_us + 1, STEP_US):
        if schedule.due(t_us):
            moves = [f"{what} {entry.spec.text}" for what, entry in schedule.advance(t_us)]
            if moves:
                seen[t_us] = moves
    return seen


def test_a_fault_acts_from_its_start_for_its_duration():
    schedule = schedule_of("gps-jam@t=1+0.5")
    jammed = []
    for t_us in range(0, 2 * S, STEP_US):
        if schedule.due(t_us):
            schedule.advance(t_us)
        jammed.append(schedule.effects.gps_jammed)
    first = jammed.index(True) * STEP_US
    last = (len(jammed) - 1 - jammed[::-1].index(True)) * STEP_US
    assert (first, last) == (S, 1_500_000 - STEP_US), f"jammed from {first} to {last} us"


def test_starts_and_ends_are_reported_once_at_their_step():
    seen = run(schedule_of("motor:2@t=1+1", "gust:3,0,0@t=1.5"), 3 * S)
    assert seen == {S: ["started motor:2@t=1+1"], 1_500_000: ["started gust:3,0,0@t=1.5"],
                    2 * S: ["ended motor:2@t=1+1"]}, seen


def test_a_clear_removes_every_fault_before_it_and_none_after():
    schedule = schedule_of("motor:1@t=1", "gps-jam@t=5", "clear@t=2", "gust:1,0,0@t=3")
    seen = run(schedule, 6 * S)
    assert seen == {S: ["started motor:1@t=1"],
                    2 * S: ["cleared motor:1@t=1", "cleared gps-jam@t=5", "applied clear@t=2"],
                    3 * S: ["started gust:1,0,0@t=3"]}, seen
    assert [e.spec.text for e in schedule.entries] == ["gust:1,0,0@t=3"]
    assert not any(schedule.effects.stopped) and not schedule.effects.gps_jammed


def test_clears_due_together_remove_everything_below_the_last_in_arrival_order():
    schedule = schedule_of("motor:1", "clear@t=5", "gps-jam", "clear", "clear", "gust:1,0,0")
    seen = run(schedule, 0)
    assert seen == {0: ["cleared motor:1", "cleared clear@t=5", "cleared gps-jam", "applied clear",
                        "applied clear", "started gust:1,0,0"]}, seen
    assert [e.spec.text for e in schedule.entries] == ["gust:1,0,0"], schedule.entries


def test_a_start_in_the_past_is_now_and_a_passed_end_never_acts():
    schedule = FaultSchedule(4)
    late = schedule.add(parse_fault_spec("motor:0@t=5+10"), now_us=8 * S)
    over = schedule.add(parse_fault_spec("motor:1@t=1+2"), now_us=8 * S)
    now = schedule.add(parse_fault_spec("motor:2@+3"), now_us=8 * S)
    assert (late.start_us, late.end_us) == (8 * S, 15 * S), (late.start_us, late.end_us)
    assert (now.start_us, now.end_us) == (8 * S, 11 * S), (now.start_us, now.end_us)
    seen = run(schedule, 16 * S, start_us=8 * S)
    assert seen == {8 * S: ["started motor:0@t=5+10", "expired motor:1@t=1+2", "started motor:2@+3"],
                    11 * S: ["ended motor:2@+3"], 15 * S: ["ended motor:0@t=5+10"]}, seen
    assert over.end_us <= over.start_us


def test_rotor_faults_combine_per_rotor():
    schedule = schedule_of("prop:1:0.3", "prop:1:0.5", "prop:2:0.2", "motor:2", "motor:3@t=9")
    schedule.advance(0)
    fx = schedule.effects
    assert fx.thrust_scale == pytest.approx([1.0, 0.35, 0.8, 1.0], abs=1e-15), fx.thrust_scale
    assert fx.stopped == [False, False, True, False], fx.stopped


def test_spoofs_and_gusts_add_up():
    schedule = schedule_of("gps-spoof:5,0,0", "gps-spoof:0,-2,1:vel=0.5,0,0", "gust:3,0,0", "gust:0,1,0")
    schedule.advance(0)
    fx = schedule.effects
    assert fx.gps_offset_ned_m == [5.0, -2.0, 1.0] and fx.gps_vel_offset_ned_m_s == [0.5, 0.0, 0.0], \
        (fx.gps_offset_ned_m, fx.gps_vel_offset_ned_m_s)
    assert fx.gust_ned_m_s.tolist() == [3.0, 1.0, 0.0], fx.gust_ned_m_s


def test_a_ramped_spoof_grows_linearly_with_its_rate_in_the_velocity():
    schedule = schedule_of("gps-spoof:10,0,-4:ramp=5@t=1")
    figures = {}
    for t_us in range(0, 8 * S, STEP_US):
        if schedule.due(t_us):
            schedule.advance(t_us)
        if t_us in (S, 2 * S, 3_500_000, 6 * S, 7 * S):
            fx = schedule.effects
            figures[t_us / S] = (list(fx.gps_offset_ned_m), list(fx.gps_vel_offset_ned_m_s))
    print(figures)
    assert figures[1.0] == ([0.0, 0.0, 0.0], [2.0, 0.0, -0.8])
    assert figures[2.0][0] == pytest.approx([2.0, 0.0, -0.8], abs=1e-12)
    assert figures[3.5][0] == pytest.approx([5.0, 0.0, -2.0], abs=1e-12)
    assert figures[3.5][1] == pytest.approx([2.0, 0.0, -0.8], abs=1e-12)
    assert figures[6.0] == ([10.0, 0.0, -4.0], [0.0, 0.0, 0.0]), figures[6.0]
    assert not schedule.due(7 * S), "a finished ramp left the schedule recomputing every step"


def test_the_gust_rises_and_falls_with_one_minus_cosine():
    assert gust_factor(-0.001, 5.0, 1.0) == 0.0 and gust_factor(1.0, 0.0, 1.0) == 0.0
    assert gust_factor(0.0, 5.0, 1.0) == 0.0
    assert gust_factor(0.5, 5.0, 1.0) == pytest.approx(0.5, abs=1e-15)
    assert gust_factor(0.25, 5.0, 1.0) == pytest.approx((1 - math.cos(math.pi / 4)) / 2, abs=1e-15)
    assert gust_factor(1.0, 5.0, 1.0) == 1.0 and gust_factor(3.0, 2.0, 1.0) == 1.0
    assert gust_factor(4.0, 0.5, 1.0) == pytest.approx(0.5, abs=1e-15), "mirror-wise fall"
    assert gust_factor(0.0, 5.0, 0.0) == 1.0 and gust_factor(10.0, math.inf, 1.0) == 1.0


def test_a_gust_is_zero_outside_its_window_and_full_inside():
    schedule = schedule_of("gust:8,0,-1:rise=1@t=10+3")
    north = {}
    for t_us in range(9 * S, 14 * S, STEP_US):
        if schedule.due(t_us):
            schedule.advance(t_us)
        north[t_us] = float(schedule.effects.gust_ned_m_s[0])
    assert north[9_996_000] == 0.0 and north[10 * S] == 0.0, "before / at its start"
    assert north[10_500_000] == pytest.approx(4.0, abs=1e-12), "half way up"
    assert north[11 * S] == 8.0 and north[12 * S] == 8.0, "full between the edges"
    assert north[12_500_000] == pytest.approx(4.0, abs=1e-12), "half way down"
    assert north[13 * S] == 0.0 and north[13_996_000] == 0.0, "after its end"
    assert schedule.entries == [], "the gust was not dropped at its end"
