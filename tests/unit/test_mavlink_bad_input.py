"""Garbage, truncated, corrupted and flooding input: counted or refused, never a crash."""
import random

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.framing import RxCounters, decode_datagram
from autopilot.mavlink.interface import MAX_DATAGRAMS_PER_POLL
from mavlink_fake_app import Bench, of_type, stepped_bench

M = mavlink


bench = pytest.fixture(stepped_bench, name="bench")


def arm_frame(mav1: bool = False) -> bytes:
    enc = M.MAVLink(None, 255, 190)
    return enc.command_long_encode(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0).pack(
        enc, force_mavlink1=mav1)


def acks_after(bench, data: bytes) -> list:
    bench.client.send_raw(data)
    return of_type(bench.step(1), "COMMAND_ACK")


def test_garbage_bytes_are_counted_and_a_following_frame_still_works(bench):
    assert acks_after(bench, b"\x00\x01hello garbage\xff" * 5) == []
    assert bench.iface.rx.garbage_bytes > 0
    assert len(acks_after(bench, arm_frame())) == 1


def test_garbage_before_a_frame_in_the_same_datagram(bench):
    acks = acks_after(bench, b"noise\x00\x13" + arm_frame())
    assert len(acks) == 1 and bench.iface.rx.garbage_bytes == 7, bench.iface.rx


def test_truncated_frame_is_counted_and_does_not_poison_the_next(bench):
    frame = arm_frame()
    for cut in (1, 2, 5, 11, len(frame) - 1):
        assert acks_after(bench, frame[:cut]) == [], cut
    assert bench.iface.rx.truncated_frames == 5, bench.iface.rx
    assert len(acks_after(bench, frame)) == 1


def test_bad_crc_is_counted(bench):
    frame = bytearray(arm_frame())
    frame[-1] ^= 0xFF
    assert acks_after(bench, bytes(frame)) == []
    assert bench.iface.rx.bad_frames == 1, bench.iface.rx


def test_unknown_message_id_is_counted(bench):
    frame = bytearray(arm_frame())
    frame[7:10] = (60000).to_bytes(3, "little")           # a message id no dialect here knows
    assert acks_after(bench, bytes(frame)) == []
    assert bench.iface.rx.unknown_messages == 1, bench.iface.rx


def test_mavlink1_frames_are_understood(bench):
    assert len(acks_after(bench, arm_frame(mav1=True))) == 1


def test_unknown_incompatibility_flags_are_refused(bench):
    frame = bytearray(arm_frame())
    frame[2] = 0x02                                        # not the signing flag: we cannot parse it
    assert acks_after(bench, bytes(frame)) == []
    assert bench.iface.rx.bad_frames >= 1


def test_several_frames_in_one_datagram(bench):
    enc = M.MAVLink(None, 255, 190)
    two = (enc.command_long_encode(1, 1, M.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0, 0).pack(enc)
           + enc.command_long_encode(1, 1, M.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0, 0, 0, 0, 0).pack(enc))
    acks = acks_after(bench, two)
    assert [a.command for a in acks] == [M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_RETURN_TO_LAUNCH]


def test_empty_and_oversized_datagrams(bench):
    assert acks_after(bench, b"") == []
    assert acks_after(bench, b"\xfd" * 4000) == []        # bounded work, nothing decoded
    assert len(acks_after(bench, arm_frame())) == 1


def test_random_fuzz_never_crashes_and_valid_traffic_continues():
    rng = random.Random(1234)
    b = Bench()
    try:
        valid = arm_frame()
        for i in range(400):
            kind = i % 4
            if kind == 0:
                data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300)))
            elif kind == 1:
                data = bytearray(valid)
                data[rng.randrange(len(data))] = rng.randrange(256)
                data = bytes(data)
            elif kind == 2:
                data = valid[: rng.randrange(len(valid))]
            else:
                data = bytes([0xFD, rng.randrange(256)]) + bytes(rng.randrange(256) for _ in range(rng.randrange(40)))
            b.client.send_raw(data)
            if i % 10 == 0:
                b.step(1)
        b.step(2)
        assert b.iface.handler_errors == 0, b.iface.stats()
        rx = b.iface.rx
        assert rx.garbage_bytes + rx.truncated_frames + rx.bad_frames > 100, rx
        assert len(acks_after(b, valid)) == 1
    finally:
        b.close()


def test_a_flood_is_read_at_a_bounded_rate_per_poll(bench):
    frame = arm_frame()
    for _ in range(3 * MAX_DATAGRAMS_PER_POLL):
        bench.client.send_raw(frame)
    first = of_type(bench.step(1), "COMMAND_ACK")
    assert len(first) == MAX_DATAGRAMS_PER_POLL, len(first)
    rest = of_type(bench.step(3), "COMMAND_ACK")
    assert len(first) + len(rest) == 3 * MAX_DATAGRAMS_PER_POLL, len(rest)


def test_own_echo_is_ignored(bench):
    enc = M.MAVLink(None, 1, 1)     # our own ids
    frame = enc.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_PX4, 0, 0, 0).pack(enc)
    bench.client.send_raw(frame)
    bench.step(1)
    assert bench.iface.ignored.get("own_echo") == 1 and bench.app.commander.gcs_heartbeats == []


def test_decode_datagram_counts_exactly():
    enc = M.MAVLink(None, 255, 190)
    good = enc.heartbeat_encode(6, 0, 0, 0, 0).pack(enc)
    c = RxCounters()
    msgs = decode_datagram(M.MAVLink(None, 0, 0), b"xx" + good + good[:5], c)
    assert [m.get_type() for m in msgs] == ["HEARTBEAT"]
    # 2 leading bytes, then the 4 bytes after the cut frame's start marker (scanned for a resync)
    assert (c.frames, c.garbage_bytes, c.truncated_frames) == (1, 2 + 4, 1), c


def test_an_idle_poll_sends_nothing_and_counts_nothing():
    """Polls where no stream is due and nothing arrives do nothing (their cost: bench/mavlink_idle_poll.py)."""
    b = Bench()
    try:
        b.step(1)
        b.client.drain()
        iface, t = b.iface, b.app.t_us
        rx_before, ignored_before = str(iface.rx), dict(iface.ignored)
        idle = 0
        for _ in range(5000):
            t += 100
            if t >= min(l.scheduler.next_due_us for l in iface.links):
                iface.poll(t)
                b.client.drain()
                continue
            iface.poll(t)
            idle += 1
            assert b.client.drain() == [], f"an idle poll at t={t} us sent something"
        assert idle > 1000, f"only {idle} idle polls among 5000"
        assert str(iface.rx) == rx_before and iface.ignored == ignored_before, (iface.rx, iface.ignored)
    finally:
        b.close()
