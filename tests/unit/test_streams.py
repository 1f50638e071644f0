"""Stream scheduler: sim-time rates, SET_MESSAGE_INTERVAL semantics, cheap idle polls."""
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.streams import DEFAULT_RATES_HZ, NEVER_US, StreamScheduler

HB = mavlink.MAVLINK_MSG_ID_HEARTBEAT
ATT = mavlink.MAVLINK_MSG_ID_ATTITUDE
GPI = mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
DT_US = 4000


def run(sched: StreamScheduler, seconds: float, t0_us: int = 0) -> dict[int, int]:
    counts: dict[int, int] = {}
    t = t0_us
    for _ in range(int(seconds * 1e6 / DT_US)):
        t += DT_US
        if t >= sched.next_due_us:
            for mid in sched.due(t):
                counts[mid] = counts.get(mid, 0) + 1
    return counts


def test_default_rates_are_met_in_sim_time():
    counts = run(StreamScheduler(), 20.0)
    for mid, rate in DEFAULT_RATES_HZ.items():
        expected = rate * 20.0
        assert abs(counts.get(mid, 0) - expected) <= 1, (mid, counts.get(mid), expected)


def test_set_interval_changes_rate_and_minus_one_stops_zero_restores():
    s = StreamScheduler()
    run(s, 1.0)
    s.set_interval(ATT, 20_000, now_us=1_000_000)         # 50 Hz
    c = run(s, 10.0, t0_us=1_000_000)
    assert abs(c[ATT] - 500) <= 1, c[ATT]
    s.set_interval(ATT, -1, now_us=11_000_000)
    assert s.interval_us(ATT) == 0
    c = run(s, 5.0, t0_us=11_000_000)
    assert ATT not in c, c.get(ATT)
    s.set_interval(ATT, 0, now_us=16_000_000)
    c = run(s, 10.0, t0_us=16_000_000)
    assert abs(c[ATT] - 150) <= 1, c[ATT]


def test_rate_above_poll_rate_is_capped_at_one_per_poll():
    s = StreamScheduler()
    s.set_interval(GPI, 1000, now_us=0)                   # 1 kHz asked, 250 Hz polls
    c = run(s, 2.0)
    polls = 2_000_000 // DT_US
    assert polls - 5 <= c[GPI] <= polls, (c[GPI], polls)    # every poll after its staggered start


def test_idle_polls_are_one_comparison():
    s = StreamScheduler()
    s.due(4000)
    nxt = s.next_due_us
    assert 4000 < nxt < NEVER_US
    assert all(t < nxt for t in range(4001, nxt, 1000)), "next_due_us is the earliest due time"


def test_time_restart_reschedules_instead_of_stalling():
    s = StreamScheduler()
    run(s, 5.0, t0_us=100_000_000)
    s.restart(4000)                                        # simulation restarted at 0
    c = run(s, 3.0, t0_us=0)
    assert abs(c[HB] - 3) <= 1, c


def test_first_sends_are_staggered_not_a_burst():
    s = StreamScheduler()
    first = s.due(4000)
    assert first == [HB], first


def test_onboard_profile_has_px4_offboard_link_rates():
    from autopilot.mavlink.streams import ONBOARD_RATES_HZ
    counts = run(StreamScheduler(ONBOARD_RATES_HZ), 10.0)
    assert abs(counts[ATT] - 1000) <= 1 and abs(counts[GPI] - 500) <= 1, (counts[ATT], counts[GPI])
    assert set(ONBOARD_RATES_HZ) == set(DEFAULT_RATES_HZ)


def test_unknown_profile_is_refused():
    from autopilot.events import EventBus
    from autopilot.mavlink.endpoints import EndpointConfig
    from autopilot.mavlink.interface import MavlinkInterface
    import pytest

    class App:
        events = EventBus()
    with pytest.raises(ValueError, match="stream profile"):
        MavlinkInterface(App(), (EndpointConfig("api", "127.0.0.1", 0, "127.0.0.1", 9, "turbo"),), system_id=1)
