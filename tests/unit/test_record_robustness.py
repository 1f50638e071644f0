"""`sitl record`'s robustness pieces: malformed payloads kept or counted by kind, the recorder's
own lines (link events, closing summary), the router link watch."""

import json

import pytest

from fleet.recording.reader import read_recording
from fleet.recording.sequence import AS_TEXT, NOT_OBJECT, OVERSIZE, UNREADABLE, SequenceTracker
from fleet.recording.session import RouterLink
from fleet.recording.writer import (
    LINK_KEY, MAX_NESTING_DEPTH, MAX_PAYLOAD_BYTES, SUMMARY_KEY, RecordingWriter, encode_payload,
)

DEEP_OK = b"[" * MAX_NESTING_DEPTH + b"]" * MAX_NESTING_DEPTH
DEEP_PARSEABLE = b"[" * (MAX_NESTING_DEPTH + 1) + b"]" * (MAX_NESTING_DEPTH + 1)
DEEP_PAST_RECURSION = b'{"a":' * 50_000 + b"1" + b"}" * 50_000


@pytest.mark.parametrize("payload, kind, kept", [
    (b'{"seq": 3}', None, {"seq": 3}),
    (b'  {"seq":\n 4}\r\n', None, {"seq": 4}),                  # newlines between tokens
    (b'{"x": NaN}', None, None),                                # Python's json reads NaN
    (b"[1, 2]", NOT_OBJECT, [1, 2]),
    (b"42", NOT_OBJECT, 42),
    (b'"text"', NOT_OBJECT, "text"),
    (b"null", NOT_OBJECT, None),
    (b"", AS_TEXT, ""),
    (b'{"armed": tru', AS_TEXT, '{"armed": tru'),
    (b"\xff\xfe bytes", AS_TEXT, "\ufffd\ufffd bytes"),
    (b"\xef\xbb\xbf{}", AS_TEXT, "\ufeff{}"),                   # a BOM is not JSON
    (b"9" * 5000, AS_TEXT, "9" * 5000),                         # past int's digit limit
    (DEEP_OK, NOT_OBJECT, None),
    (DEEP_PARSEABLE, AS_TEXT, DEEP_PARSEABLE.decode()),
    (DEEP_PAST_RECURSION, AS_TEXT, DEEP_PAST_RECURSION.decode()),
    (b"x" * (MAX_PAYLOAD_BYTES + 1), OVERSIZE, None),
    (None, UNREADABLE, None),
])
def test_every_payload_gives_one_readable_line_and_its_kind(tmp_path, payload, kind, kept):
    path = tmp_path / "rec.jsonl"
    with RecordingWriter(path, ["a/**"]) as writer:
        writer.write("a/0/x", 12.5, payload)
        writer.write("a/0/x", 12.6, b'{"seq": 9}')          # the next sample is unaffected
    counts = writer.sequences.keys["a/0/x"]
    assert counts.samples == 2 and counts.malformed == ({kind: 1} if kind else {}), counts
    recording = read_recording(path)
    assert len(recording.samples) == 2 and not recording.truncated_last_line
    first = recording.samples[0]
    if kept is not None:
        assert first["payload"] == kept, str(first)[:200]
    if kind == OVERSIZE:
        assert first["payload"] is None and first["oversize_bytes"] == MAX_PAYLOAD_BYTES + 1, first
    if kind == UNREADABLE:
        assert first["payload"] is None and first["unreadable"] is True, first
    assert recording.samples[1]["payload"] == {"seq": 9}
    assert path.read_text().count("\n") == 3, "header + 2 sample lines, one line each"


def test_encode_keeps_a_json_object_verbatim():
    text = b'{"seq":1, "q_wxyz":[1.0,0.0,0.0,0.0]}'
    payload_json, payload, kind = encode_payload(text)
    assert payload_json == text.decode() and kind is None and payload["seq"] == 1, payload_json


def test_summary_lines_name_the_malformed_kinds():
    tracker = SequenceTracker()
    tracker.add("autopilot/0/estimate", None, AS_TEXT)
    tracker.add("autopilot/0/estimate", None, AS_TEXT)
    tracker.add("autopilot/0/estimate", None, OVERSIZE)
    tracker.add("autopilot/0/status", 0)
    lines = tracker.summary_lines(elapsed_s=1.0)
    assert lines[0].endswith("no seq; malformed: kept as text 2, oversize 1"), lines
    assert "malformed" not in lines[1], lines
    assert tracker.total_malformed() == 3 and tracker.total_malformed(AS_TEXT) == 2


def test_link_events_and_summary_are_lines_any_reader_accepts(tmp_path):
    path = tmp_path / "rec.jsonl"
    clock = iter([100.0, 101.0, 102.0, 103.0]).__next__
    with RecordingWriter(path, ["a/**"], clock=clock) as writer:
        writer.write("a/0/s", 100.5, b'{"seq": 0}')
        writer.write_event(LINK_KEY, {"state": "lost", "router": "r1", "reconnects": 0})
        writer.write("a/0/s", 101.5, b'{"seq": 5}')
        writer.write("a/0/s", 101.6, b"[]")
        writer.write_summary(elapsed_s=2.5, reconnects=1, stopped_by="SIGINT received")
    recording = read_recording(path)
    assert [s["key"] for s in recording.samples] == ["a/0/s", LINK_KEY, "a/0/s", "a/0/s", SUMMARY_KEY]
    assert recording.samples[1]["recv_wall_s"] == 101.0, recording.samples[1]
    summary = recording.samples[-1]["payload"]
    assert (summary["samples"], summary["dropped"], summary["malformed"], summary["reconnects"]) == (3, 4, 1, 1), summary
    assert summary["keys"]["a/0/s"]["malformed"] == {NOT_OBJECT: 1}, summary
    assert summary["stopped_by"] == "SIGINT received" and summary["elapsed_s"] == 2.5, summary
    reread = recording.sequences().keys["a/0/s"]
    assert reread.dropped == summary["keys"]["a/0/s"]["dropped"] == 4, reread
    assert json.loads(path.read_text().splitlines()[-1])["key"] == SUMMARY_KEY


class ScriptedRouters:
    """router_of for RouterLink: the router ids of successive polls, and a settable clock."""

    def __init__(self, routers):
        self.routers = list(routers)
        self.now_s = 0.0

    def router_of(self, _session):
        return self.routers.pop(0)

    def clock(self):
        return self.now_s


def poll_at(link, script, t_s):
    script.now_s = t_s
    return link.poll()


def test_router_link_reports_loss_return_and_a_restart_between_polls():
    script = ScriptedRouters(["r1", "r1", None, None, "r2", "r3", "r3"])
    link = RouterLink(session=None, clock=script.clock, router_of=script.router_of)
    assert link.up and link.reconnects == 0
    assert poll_at(link, script, 1.0) is None
    lost = poll_at(link, script, 2.0)
    assert (lost.up, lost.router, lost.reconnects) == (False, "r1", 0), lost
    assert poll_at(link, script, 3.0) is None and not link.up
    back = poll_at(link, script, 6.5)
    assert (back.up, back.router, back.reconnects, back.down_s) == (True, "r2", 1, 4.5), back
    assert back.as_payload() == {"state": "back", "router": "r2", "reconnects": 1, "down_s": 4.5}
    switched = poll_at(link, script, 7.0)    # r2 went and r3 came between two polls
    assert (switched.up, switched.router, switched.reconnects, switched.down_s) == (True, "r3", 2, None), switched
    assert poll_at(link, script, 8.0) is None and link.reconnects == 2


def test_router_link_first_join_is_not_a_reconnect():
    script = ScriptedRouters([None, "r1"])
    link = RouterLink(session=None, clock=script.clock, router_of=script.router_of)
    assert not link.up
    joined = poll_at(link, script, 1.5)
    assert joined.up and joined.reconnects == 0 and link.reconnects == 0, joined


def test_sample_queue_hands_over_samples_in_order_and_survives_its_session_closing():
    import time

    from contract.zenoh_session import close_session
    from fleet.recording.session import SampleQueue
    from fleet.zenoh_router import open_client
    from fleet.zenoh_router import free_tcp_endpoint, open_router
    from zenoh_waits import wait_for_remote_subscriber

    endpoint = free_tcp_endpoint()
    router = open_router(endpoint)
    session = open_client(endpoint)
    samples = SampleQueue()
    try:
        samples.subscribe(session, ["t/**", "u/*"])
        for key in ("t/0/x", "u/1"):                      # both subscriptions reached the router
            wait_for_remote_subscriber(router, key)
        for seq in range(200):
            router.put("t/0/x", json.dumps({"seq": seq}))
        router.put("u/1", b"\xff")
        got, deadline_s = [], time.monotonic() + 10.0
        while len(got) < 201 and time.monotonic() < deadline_s:
            item = samples.get(0.1)
            if item is not None:
                got.append(item)
        seqs = [json.loads(p)["seq"] for k, _t, p in got if k == "t/0/x"]
        assert seqs == list(range(200)), f"{len(seqs)} of 200, first {seqs[:5]}"
        assert [(k, p) for k, _t, p in got if k == "u/1"] == [("u/1", b"\xff")], got[-3:]
        assert all(abs(t - time.time()) < 10.0 for _k, t, _p in got)
        assert samples.get(0.05) is None and list(samples.drain()) == []
    finally:
        close_session(session)
        close_session(router)
    assert samples.get(0.05) is None and list(samples.drain()) == []   # closed: empty, no error
    samples.close()
