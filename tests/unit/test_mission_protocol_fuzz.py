"""Random mission messages, from two ground stations on two links, at random times: the protocol
never raises, every stored plan stays valid, and a plan changes only in a step that answered
MISSION_ACK ACCEPTED (a completed upload, MISSION_COUNT 0 or MISSION_CLEAR_ALL)."""

from hypothesis import HealthCheck, event, given, settings, strategies as st   # a test dependency (pyproject [test])
from pymavlink.dialects.v20 import common as mavlink

from autopilot.events import EventBus
from autopilot.mavlink.mission_protocol import MissionProtocol
from autopilot.mission.checks import check_plan
from autopilot.mission.plans import PlanStore
from autopilot.mission.progress import MissionProgress
from mission_client import FENCE, MISSION, RALLY, sample_plan

M = mavlink
TYPES = (MISSION, FENCE, RALLY)
SAMPLES = {t: sample_plan(t) for t in TYPES}


class FakeLink:
    """What the protocol needs of a link: a name, an encoder, send(), the schedule clock."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.encoder = mavlink.MAVLink(None, 1, 1)
        self.schedule_us = 0
        self.sent: list = []

    def send(self, msg) -> None:
        msg.pack(self.encoder)      # every message the protocol sends must pack
        self.sent.append(msg)


class Gcs:
    def __init__(self, system_id: int) -> None:
        self.mav = mavlink.MAVLink(None, system_id, 190)
        self.decoder = mavlink.MAVLink(None, 0, 0)

    def received(self, msg):
        """msg as the vehicle would decode it off the wire."""
        return self.decoder.decode(bytearray(msg.pack(self.mav)))


floats = st.one_of(st.floats(width=32), st.sampled_from([0.0, 1.0, 3.0, 4.0, -1.0, 15.0]))
ints32 = st.one_of(st.integers(-2**31, 2**31 - 1), st.integers(473970000, 473990000))
types = st.sampled_from([0, 1, 2, 3, 255])
seqs = st.integers(0, 12) | st.integers(0, 0xFFFF)
frames = st.sampled_from([0, 1, 2, 3, 5, 6, 10])
commands = st.sampled_from([16, 17, 19, 20, 21, 22, 93, 177, 178, 179, 183, 5000, 5001, 5002, 5003, 5004, 5100]) \
    | st.integers(0, 0xFFFF)


def messages(gcs: Gcs):
    e = gcs.mav
    return st.one_of(
        st.builds(lambda t, n: e.mission_count_encode(1, 1, n, t), types, st.integers(0, 12) | st.integers(0, 0xFFFF)),
        st.builds(lambda s, f, c, p, x, y, z, t: e.mission_item_int_encode(1, 1, s, f, c, 0, 1, *p, x, y, z, t),
                  seqs, frames, commands, st.tuples(floats, floats, floats, floats), ints32, ints32, floats, types),
        st.builds(lambda s, f, c, p, x, y, z, t: e.mission_item_encode(1, 1, s, f, c, 0, 1, *p, x, y, z, t),
                  seqs, frames, commands, st.tuples(floats, floats, floats, floats), floats, floats, floats, types),
        st.builds(lambda s, t: e.mission_request_int_encode(1, 1, s, t), seqs, types),
        st.builds(lambda s, t: e.mission_request_encode(1, 1, s, t), seqs, types),
        st.builds(lambda t: e.mission_request_list_encode(1, 1, t), types),
        st.builds(lambda r, t: e.mission_ack_encode(1, 1, r, t), st.integers(0, 20), types),
        st.builds(lambda t: e.mission_clear_all_encode(1, 1, t), types),
        st.builds(lambda s: e.mission_set_current_encode(1, 1, s), seqs),
        st.builds(lambda: e.mission_write_partial_list_encode(1, 1, 0, 2, 0)),
    )


GCS = (Gcs(255), Gcs(246))
ANSWER = "answer the last request with the right item"
ANSWER_ALL = "answer every request that follows too"
START = [GCS[0].mav.mission_count_encode(1, 1, len(SAMPLES[t]), t) for t in TYPES]   # a sample plan's upload
steps = st.lists(st.tuples(st.integers(0, 1),                                  # which ground station / link
                           st.one_of(messages(GCS[0]), st.sampled_from(START), st.just(ANSWER), st.just(ANSWER),
                                     st.just(ANSWER_ALL)),
                           st.sampled_from([0, 4_000, 4_000, 100_000, 300_000, 6_000_000])),   # time before it, us
                 min_size=1, max_size=80)


def answer(link: FakeLink, gcs: Gcs):
    """The item a well-behaved ground station sends for the vehicle's last request (from the samples)."""
    requests = [m for m in link.sent if m.get_type() in ("MISSION_REQUEST", "MISSION_REQUEST_INT")]
    if not requests:
        return None
    req = requests[-1]
    plan = SAMPLES.get(req.mission_type, ())
    if req.seq >= len(plan):
        return None
    it = plan[req.seq]
    return gcs.mav.mission_item_int_encode(1, 1, it.seq, it.frame, it.command, 0, 1, it.param1, it.param2, it.param3,
                                           it.param4, it.x, it.y, it.z, it.mission_type)


def plan_ids(plans) -> tuple:
    return tuple(plans.get(t).opaque_id for t in TYPES)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(steps)
def test_random_mission_traffic_never_raises_nor_changes_a_plan_unless_acknowledged(script):
    events = EventBus()
    plans = PlanStore(None, events)
    progress = MissionProgress()
    progress.follow(plans)
    links = (FakeLink("gcs"), FakeLink("api"))
    protocol = MissionProtocol(plans, progress, events, lambda: links[0].encoder.mission_current_encode(
        progress.current_seq, progress.total, progress.state, 0))
    now_us = 0
    for who, msg, wait_us in script:
        now_us += wait_us
        link, gcs = links[who], GCS[who]
        for lk in links:
            lk.schedule_us = now_us
        protocol.pump(links, now_us)
        before, sent_before = plan_ids(plans), len(link.sent)
        if msg in (ANSWER, ANSWER_ALL):
            for _ in range(13 if msg is ANSWER_ALL else 1):
                item = answer(link, gcs)
                if item is None:
                    break
                protocol.handle(gcs.received(item), link)
        else:
            protocol.handle(gcs.received(msg), link)
        acks = [m for m in link.sent[sent_before:] if m.get_type() == "MISSION_ACK"]
        if plan_ids(plans) != before:
            assert any(a.msg.type == M.MAV_MISSION_ACCEPTED for a in acks), (msg, acks)
        for t in TYPES:
            assert check_plan(t, plans.get(t).items) is None, plans.get(t)
        assert 0 <= progress.current_seq < max(progress.total, 1), (progress.current_seq, progress.total)
    event(f"uploads completed: {min(protocol.counters['uploads_completed'], 3)}")   # --hypothesis-show-statistics
