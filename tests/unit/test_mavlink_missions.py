"""The mission protocol over real loopback UDP (stepped bench): uploads, downloads, re-requests,
timeouts, cancels, every refusal, and that nothing but a completed upload changes a plan."""
import math
import struct

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.mission_protocol import PROTOCOL_TIMEOUT_US, RETRY_TIMEOUT_US
from autopilot.mission.checks import MAX_ITEMS
from mavlink_fake_app import DT_US, stepped_bench
from mission_client import (FENCE, MISSION, RALLY, GcsItem, at, download, extension_fields, float32, gcs_fields,
                            item_fields, no_position, of_type, opaque_id, renumbered, sample_plan, send_item, upload)

M = mavlink
bench = pytest.fixture(stepped_bench, name="bench")
TYPES = [MISSION, FENCE, RALLY]


def stored(bench, mission_type=MISSION):
    plan = bench.app.plans.get(mission_type)
    return plan.opaque_id, plan.items


def statustexts(msgs) -> list[str]:
    return [m.text for m in of_type(msgs, "STATUSTEXT")]


@pytest.mark.parametrize("mission_type", TYPES)
@pytest.mark.parametrize("legacy", [False, True], ids=["int", "float"])
def test_upload_then_download_gives_the_same_items(bench, mission_type, legacy):
    items = sample_plan(mission_type)
    up = upload(bench, items, mission_type, legacy=legacy)
    assert up.ack is not None and up.ack.type == M.MAV_MISSION_ACCEPTED, (up.ack, statustexts(up.received))
    plan_id, kept = stored(bench, mission_type)
    assert len(kept) == len(items) and plan_id != 0 and opaque_id(up.ack) == plan_id, (len(kept), plan_id, up.ack)
    assert [seq for _, _, seq in up.requests] == list(range(len(items))), up.requests
    down = download(bench, mission_type, legacy=legacy)
    assert down.count.count == len(items) and opaque_id(down.count) == plan_id, (down.count, opaque_id(down.count))
    expected_type = "MISSION_ITEM" if legacy else "MISSION_ITEM_INT"
    assert {m.get_type() for m in down.items} == {expected_type}, [m.get_type() for m in down.items]
    got = [item_fields(m) for m in down.items]
    want = [gcs_fields(it, legacy) for it in items]
    for g, w in zip(got, want):
        assert g == w, (g, w)
    assert len(got) == len(want)
    assert bench.iface.stats()["missions"]["downloads_completed"] == 1, bench.iface.stats()["missions"]


def test_the_same_plan_uploaded_again_keeps_its_id_and_the_progress(bench):
    """PX4 replaces the mission only when its checksum changes, so re-sending it keeps the place."""
    items = sample_plan(MISSION)
    first = upload(bench, items)
    progress = bench.app.mission_progress
    progress.advance_to(4)
    changes = []
    bench.app.plans.subscribe(changes.append)
    again = upload(bench, items)
    assert (again.ack.type, opaque_id(again.ack)) == (M.MAV_MISSION_ACCEPTED, opaque_id(first.ack)), again.ack
    assert progress.current_seq == 4 and changes == [], (progress.current_seq, changes)
    other = upload(bench, items[:4])
    assert other.ack.type == M.MAV_MISSION_ACCEPTED and opaque_id(other.ack) not in (0, opaque_id(first.ack))
    assert (progress.current_seq, progress.total, changes) == (0, 4, [MISSION]), (progress.current_seq, changes)


def test_requests_follow_the_int_mode_of_the_link_as_px4(bench):
    """PX4's _int_mode starts false: the first request is MISSION_REQUEST; a MISSION_ITEM_INT
    answer switches the link to MISSION_REQUEST_INT, a legacy MISSION_ITEM back."""
    items = sample_plan(RALLY)
    up = upload(bench, items, RALLY)
    assert [kind for _, kind, _ in up.requests] == ["MISSION_REQUEST", "MISSION_REQUEST_INT"], up.requests
    again = upload(bench, items, RALLY, legacy=True)
    assert [kind for _, kind, _ in again.requests] == ["MISSION_REQUEST_INT", "MISSION_REQUEST"], again.requests


def test_unsupported_ack_switches_to_the_other_request_as_mavsdk_expects(bench):
    """MAVSDK answers a MISSION_REQUEST with MISSION_ACK MAV_MISSION_UNSUPPORTED: ask with _INT."""
    def nack_legacy(mav, request):
        if request.get_type() == "MISSION_REQUEST":
            mav.mission_ack_send(1, 1, M.MAV_MISSION_UNSUPPORTED, MISSION)
            return True
        return False
    up = upload(bench, sample_plan(MISSION), answer=nack_legacy)
    kinds = [kind for _, kind, _ in up.requests]
    assert up.ack.type == M.MAV_MISSION_ACCEPTED and kinds[:2] == ["MISSION_REQUEST", "MISSION_REQUEST_INT"], kinds
    assert set(kinds[1:]) == {"MISSION_REQUEST_INT"}, kinds


def test_count_zero_clears_the_plan(bench):
    assert upload(bench, sample_plan(MISSION)).ack.type == M.MAV_MISSION_ACCEPTED
    up = upload(bench, [], MISSION)
    assert up.ack.type == M.MAV_MISSION_ACCEPTED and opaque_id(up.ack) == 0 and not up.requests, (up.ack, up.requests)
    assert stored(bench) == (0, ()), stored(bench)
    current = of_type(bench.step(260), "MISSION_CURRENT")[-1]
    assert (current.total, current.mission_state) == (0xFFFF, M.MISSION_STATE_NO_MISSION), current


def test_lost_item_is_requested_again_after_the_retry_timeout(bench):
    items = sample_plan(MISSION)
    up = upload(bench, items, skip_once={3})
    assert up.ack.type == M.MAV_MISSION_ACCEPTED and len(stored(bench)[1]) == len(items), up.ack
    times = [t for t, _, seq in up.requests if seq == 3]
    gap_us = times[1] - times[0] if len(times) == 2 else None
    assert gap_us is not None and RETRY_TIMEOUT_US < gap_us <= RETRY_TIMEOUT_US + 2 * DT_US, (times, gap_us)


def test_a_silent_client_is_given_up_after_bounded_retries_and_the_old_plan_stays(bench):
    assert upload(bench, sample_plan(MISSION)).ack.type == M.MAV_MISSION_ACCEPTED
    before = stored(bench)
    start_us = bench.app.t_us
    silent = upload(bench, sample_plan(MISSION)[:3], answer=lambda mav, req: req.seq >= 1,   # answers item 0 only
                    polls=2000)
    assert silent.ack is not None and silent.ack.type == M.MAV_MISSION_OPERATION_CANCELLED, silent.ack
    asked_again = [t for t, _, seq in silent.requests if seq == 1][1:]
    gave_up_after_us = bench.app.t_us - start_us
    assert 19 <= len(asked_again) <= 20, (len(asked_again), silent.requests)
    assert PROTOCOL_TIMEOUT_US < gave_up_after_us <= PROTOCOL_TIMEOUT_US + RETRY_TIMEOUT_US + 2 * DT_US, gave_up_after_us
    assert any("Operation timeout" in t for t in statustexts(silent.received)), statustexts(silent.received)
    assert stored(bench) == before, (stored(bench)[0], before[0])
    stats = bench.iface.stats()["missions"]
    assert stats["timeouts"] == 1 and stats["re_requests"] == len(asked_again), stats
    assert upload(bench, sample_plan(RALLY), RALLY).ack.type == M.MAV_MISSION_ACCEPTED   # not left busy


def test_cancel_from_the_ground_station_ends_the_upload_and_keeps_the_plan(bench):
    assert upload(bench, sample_plan(MISSION)).ack.type == M.MAV_MISSION_ACCEPTED
    before = stored(bench)

    def cancel_at_two(mav, request):
        if request.seq == 2:
            mav.mission_ack_send(1, 1, M.MAV_MISSION_OPERATION_CANCELLED, MISSION)
            return True
        return False
    up = upload(bench, renumbered(sample_plan(MISSION)[:5]), answer=cancel_at_two, polls=300)
    later_requests = [r for r in up.requests if r[2] == 2]
    assert up.ack is None and len(later_requests) == 1, (up.ack, up.requests)
    assert stored(bench) == before and bench.iface.stats()["missions"]["uploads_cancelled"] == 1


NAN = float("nan")
FENCE_VERTEX = M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
REFUSALS = {   # name -> (items, mission type, legacy, expected MISSION_ACK result)
    "frame LOCAL_NED": ([GcsItem(0, M.MAV_FRAME_LOCAL_NED, M.MAV_CMD_NAV_WAYPOINT)], MISSION, False,
                        M.MAV_MISSION_UNSUPPORTED_FRAME),
    "frame GLOBAL_INT in MISSION_ITEM": ([at(0, M.MAV_CMD_NAV_WAYPOINT)], MISSION, True, None),
    "command DO_SET_SERVO": ([no_position(0, M.MAV_CMD_DO_SET_SERVO)], MISSION, False, M.MAV_MISSION_UNSUPPORTED),
    "RTL with a position frame": ([at(0, M.MAV_CMD_NAV_RETURN_TO_LAUNCH)], MISSION, False, M.MAV_MISSION_UNSUPPORTED),
    "fence vertex in a mission": ([at(0, FENCE_VERTEX, param1=3.0)], MISSION, False, M.MAV_MISSION_ERROR),
    "waypoint in a fence": ([at(0, M.MAV_CMD_NAV_WAYPOINT, mission_type=FENCE)], FENCE, False, M.MAV_MISSION_ERROR),
    "NaN latitude": ([GcsItem(0, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_WAYPOINT, x=0, y=0, z=10.0)],
                     MISSION, False, M.MAV_MISSION_INVALID_PARAM5_X),
    "latitude 91": ([at(0, M.MAV_CMD_NAV_WAYPOINT, 910000000 - 473977420)], MISSION, False,
                    M.MAV_MISSION_INVALID_PARAM5_X),
    "longitude -181": ([at(0, M.MAV_CMD_NAV_WAYPOINT, 0, -1810000000 - 85455940)], MISSION, False,
                       M.MAV_MISSION_INVALID_PARAM6_Y),
    "NaN altitude": ([at(0, M.MAV_CMD_NAV_WAYPOINT, z=NAN)], MISSION, False, M.MAV_MISSION_INVALID_PARAM7),
    "altitude 20 km AMSL": ([at(0, M.MAV_CMD_NAV_WAYPOINT, z=20000.0, frame=M.MAV_FRAME_GLOBAL_INT)], MISSION, False,
                            M.MAV_MISSION_INVALID_PARAM7),
    "negative hold time": ([at(0, M.MAV_CMD_NAV_WAYPOINT, param1=-1.0)], MISSION, False,
                           M.MAV_MISSION_INVALID_PARAM1),
    "DO_JUMP past the end": ([at(0, M.MAV_CMD_NAV_WAYPOINT), no_position(1, M.MAV_CMD_DO_JUMP, param1=2.0)], MISSION,
                             False, M.MAV_MISSION_INVALID_PARAM1),
    "DO_JUMP to item 0.5": ([at(0, M.MAV_CMD_NAV_WAYPOINT), no_position(1, M.MAV_CMD_DO_JUMP, param1=0.5)], MISSION,
                            False, M.MAV_MISSION_INVALID_PARAM1),
    "polygon of 2 vertices": ([at(k, FENCE_VERTEX, k * 100, 0, mission_type=FENCE, param1=2.0) for k in range(2)],
                              FENCE, False, M.MAV_MISSION_ERROR),
    "vertices disagree on the count": ([at(0, FENCE_VERTEX, 0, 0, mission_type=FENCE, param1=3.0),
                                        at(1, FENCE_VERTEX, 100, 0, mission_type=FENCE, param1=3.0),
                                        at(2, FENCE_VERTEX, 100, 100, mission_type=FENCE, param1=4.0),
                                        at(3, FENCE_VERTEX, 0, 100, mission_type=FENCE, param1=4.0)],
                                       FENCE, False, M.MAV_MISSION_ERROR),
    "polygon cut short": ([at(0, FENCE_VERTEX, 0, 0, mission_type=FENCE, param1=3.0),
                           at(1, FENCE_VERTEX, 100, 0, mission_type=FENCE, param1=3.0)], FENCE, False,
                          M.MAV_MISSION_ERROR),
    "circle radius 0": ([at(0, M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, mission_type=FENCE, param1=0.0)], FENCE, False,
                        M.MAV_MISSION_INVALID_PARAM1),
    "waypoint as rally point": ([at(0, M.MAV_CMD_NAV_WAYPOINT, mission_type=RALLY)], RALLY, False,
                                M.MAV_MISSION_ERROR),
}


@pytest.mark.parametrize("name", sorted(REFUSALS))
def test_each_refusal_has_its_ack_and_keeps_every_stored_plan(bench, name):
    for t in TYPES:
        assert upload(bench, sample_plan(t), t).ack.type == M.MAV_MISSION_ACCEPTED
    before = {t: stored(bench, t) for t in TYPES}
    items, mission_type, legacy, result = REFUSALS[name]
    if name == "frame GLOBAL_INT in MISSION_ITEM":   # the legacy message with an _INT frame, sent as is
        def as_is(mav, request):
            it = items[0]
            mav.mission_item_send(1, 1, 0, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, it.command, 0, 1, 0, 0, 0, 0,
                                  47.39, 8.54, 10.0, MISSION)
            return True
        up, result = upload(bench, items, mission_type, answer=as_is), M.MAV_MISSION_UNSUPPORTED_FRAME
    elif name == "NaN latitude":
        def nan_lat(mav, request):
            mav.mission_item_send(1, 1, 0, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0,
                                  NAN, 8.54, 10.0, MISSION)
            return True
        up = upload(bench, items, mission_type, answer=nan_lat)
    else:
        up = upload(bench, items, mission_type, legacy=legacy)
    assert up.ack is not None and up.ack.type == result, (name, up.ack, statustexts(up.received))
    assert up.ack.target_system == 255 and up.ack.mission_type == mission_type, up.ack
    assert statustexts(up.received), f"{name}: the refusal has no STATUSTEXT"
    assert {t: stored(bench, t) for t in TYPES} == before, name


@pytest.mark.parametrize("mission_type", TYPES)
def test_more_items_than_px4_keeps_is_no_space(bench, mission_type):
    limit = MAX_ITEMS[mission_type]
    assert (limit, upload(bench, [], mission_type, count=limit + 1).ack.type) == (limit, M.MAV_MISSION_NO_SPACE)
    items = [at(k, M.MAV_CMD_NAV_RALLY_POINT, k, 0, mission_type=RALLY) for k in range(MAX_ITEMS[RALLY])]
    if mission_type == RALLY:
        up = upload(bench, items, RALLY, polls=600)
        assert up.ack.type == M.MAV_MISSION_ACCEPTED and len(stored(bench, RALLY)[1]) == limit, up.ack


def test_out_of_sequence_item_is_ignored_and_the_right_one_requested(bench):
    items = sample_plan(MISSION)
    sent_wrong = []

    def wrong_first(mav, request):
        if request.seq == 2 and not sent_wrong:
            sent_wrong.append(True)
            send_item(mav, items[5])           # seq 5 while 2 is expected
            return True
        return False
    up = upload(bench, items, answer=wrong_first)
    asked_two = [t for t, _, seq in up.requests if seq == 2]
    assert up.ack.type == M.MAV_MISSION_ACCEPTED and len(asked_two) == 2, (up.ack, up.requests)
    assert [it.command for it in stored(bench)[1]] == [it.command for it in items]
    assert bench.iface.stats()["missions"]["ignored"].get("item_out_of_sequence") == 1, bench.iface.stats()


def test_item_outside_a_transfer_is_an_error(bench):
    assert upload(bench, sample_plan(MISSION)).ack.type == M.MAV_MISSION_ACCEPTED
    before = stored(bench)
    msgs = bench.exchange(lambda mav: send_item(mav, sample_plan(MISSION)[3]), n=3)
    acks = of_type(msgs, "MISSION_ACK")
    assert [a.type for a in acks] == [M.MAV_MISSION_ERROR] and stored(bench) == before, acks


def test_repeated_last_item_after_the_ack_is_acknowledged_again(bench):
    items = sample_plan(RALLY)
    up = upload(bench, items, RALLY)
    acks = of_type(bench.exchange(lambda mav: send_item(mav, items[-1]), n=3), "MISSION_ACK")
    assert [(a.type, opaque_id(a)) for a in acks] == [(M.MAV_MISSION_ACCEPTED, opaque_id(up.ack))], acks


def test_unexpected_request_in_a_download_is_an_error(bench):
    assert upload(bench, sample_plan(MISSION)).ack.type == M.MAV_MISSION_ACCEPTED
    got = bench.exchange(lambda mav: mav.mission_request_list_send(1, 1, MISSION), n=2)
    assert of_type(got, "MISSION_COUNT")[0].count == 10
    msgs = bench.exchange(lambda mav: mav.mission_request_int_send(1, 1, 4, MISSION), n=2)
    acks = of_type(msgs, "MISSION_ACK")
    assert [a.type for a in acks] == [M.MAV_MISSION_ERROR] and not of_type(msgs, "MISSION_ITEM_INT"), msgs


def test_second_client_during_an_upload_is_refused_and_the_upload_goes_on(bench):
    from mavlink_fake_app import MavClient
    items = sample_plan(MISSION)
    other = MavClient(system_id=246)                 # another ground station on the same link
    other.target = bench.client.target
    interrupted = []

    def second_client_at_three(mav, request):
        if request.seq == 3 and not interrupted:
            interrupted.append(True)
            other.mav.mission_count_send(1, 1, 2, MISSION)
        return False
    try:
        up = upload(bench, items, answer=second_client_at_three)
        other_acks = [a for a in of_type(other.drain(), "MISSION_ACK") if a.target_system == 246]
    finally:
        other.close()
    assert up.ack.type == M.MAV_MISSION_ACCEPTED and len(stored(bench)[1]) == len(items), up.ack
    assert [a.type for a in other_acks] == [M.MAV_MISSION_ERROR], other_acks
    assert any("busy" in t for t in statustexts(up.received)), statustexts(up.received)


def test_clear_all_empties_every_type_and_is_acknowledged(bench):
    for t in TYPES:
        assert upload(bench, sample_plan(t), t).ack.type == M.MAV_MISSION_ACCEPTED
    acks = of_type(bench.exchange(lambda mav: mav.mission_clear_all_send(1, 1, M.MAV_MISSION_TYPE_ALL), n=2),
                   "MISSION_ACK")
    assert [a.type for a in acks] == [M.MAV_MISSION_ACCEPTED], acks
    assert [stored(bench, t) for t in TYPES] == [(0, ())] * 3


def test_download_of_an_empty_vehicle_is_count_zero(bench):
    for t in TYPES:
        down = download(bench, t)
        assert (down.count.count, down.count.mission_type, opaque_id(down.count)) == (0, t, 0), down.count


def test_mission_current_is_streamed_with_total_state_and_plan_ids(bench):
    for t in TYPES:
        upload(bench, sample_plan(t), t)
    msgs = of_type(bench.step(750), "MISSION_CURRENT")        # 3 s of simulation time
    assert 3 <= len(msgs) <= 4, len(msgs)
    last = msgs[-1]
    ids = extension_fields(last, "<III")
    assert (last.seq, last.total, last.mission_state, last.mission_mode) == (0, 10, M.MISSION_STATE_NOT_STARTED, 2), last
    assert ids == tuple(bench.app.plans.get(t).opaque_id for t in TYPES) and all(ids), ids


def test_set_current_in_range_moves_the_mission_out_of_range_is_refused(bench):
    upload(bench, sample_plan(MISSION))
    heard = []
    bench.app.mission_progress.subscribe_jumps(heard.append)
    msgs = bench.exchange(lambda mav: mav.mission_set_current_send(1, 1, 3), n=2)
    assert {m.seq for m in of_type(msgs, "MISSION_CURRENT")} == {3} and heard == [3], (msgs, heard)
    msgs = bench.exchange(lambda mav: mav.mission_set_current_send(1, 1, 10), n=2)
    assert {m.seq for m in of_type(msgs, "MISSION_CURRENT")} == {3} and heard == [3], msgs
    assert any("not set as current" in t for t in statustexts(msgs)), statustexts(msgs)


@pytest.mark.parametrize("seq, result, current", [(4, M.MAV_RESULT_ACCEPTED, 4), (-1, M.MAV_RESULT_ACCEPTED, 0),
                                                  (10, M.MAV_RESULT_FAILED, 0), (2.5, M.MAV_RESULT_DENIED, 0)])
def test_do_set_mission_current_command(bench, seq, result, current):
    upload(bench, sample_plan(MISSION))
    msgs = bench.exchange(lambda mav: mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MISSION_CURRENT, 0, seq, 0, 0, 0,
                                                            0, 0, 0), n=2)
    acks = of_type(msgs, "COMMAND_ACK")
    assert [a.result for a in acks] == [result] and bench.app.mission_progress.current_seq == current, (acks, seq)


def test_item_reached_is_sent_once_per_note_reached(bench):
    upload(bench, sample_plan(MISSION))
    progress = bench.app.mission_progress
    progress.note_reached(0)
    progress.note_reached(1)
    msgs = bench.step(300)
    assert [m.seq for m in of_type(msgs, "MISSION_ITEM_REACHED")] == [0, 1], of_type(msgs, "MISSION_ITEM_REACHED")
    progress.advance_to(3)
    msgs = bench.step(2)
    assert {m.seq for m in of_type(msgs, "MISSION_CURRENT")} == {3}, msgs


def test_current_flag_of_a_download_marks_the_item_flown_next(bench):
    upload(bench, sample_plan(MISSION))
    bench.app.mission_progress.advance_to(6)
    down = download(bench)
    assert [m.seq for m in down.items if m.current] == [6], [(m.seq, m.current) for m in down.items]


def test_uploaded_plan_persists_across_a_restart(tmp_path):
    from mavlink_fake_app import Bench
    path = tmp_path / "missions_instance0.json"
    first = Bench(plan_path=path)
    try:
        first.step(1)
        for t in TYPES:
            assert upload(first, sample_plan(t), t).ack.type == M.MAV_MISSION_ACCEPTED
        ids = [first.app.plans.get(t).opaque_id for t in TYPES]
    finally:
        first.close()
    second = Bench(plan_path=path)
    try:
        second.step(1)
        assert [second.app.plans.get(t).opaque_id for t in TYPES] == ids and all(ids), ids
        down = download(second, FENCE)
        assert [item_fields(m) for m in down.items] == [gcs_fields(it) for it in sample_plan(FENCE)]
    finally:
        second.close()


def test_qgc_wpl_110_file_loaded_by_mavwp_uploads_and_downloads_unchanged(bench, tmp_path):
    """pymavlink's MAVWPLoader reads a QGC WPL 110 file (what MAVProxy's `wp load` uses); its
    MISSION_ITEMs go up as they are and come back equal."""
    from pymavlink import mavwp
    path = tmp_path / "plan.waypoints"
    path.write_text("QGC WPL 110\n"
                    "0\t1\t0\t16\t0\t0\t0\t0\t47.397742\t8.545594\t488.0\t1\n"
                    "1\t0\t3\t22\t0\t0\t0\t0\t47.397742\t8.545594\t10.0\t1\n"
                    "2\t0\t3\t16\t2.5\t1\t0\t0\t47.398642\t8.545594\t15.0\t1\n"
                    "3\t0\t3\t19\t4\t0\t0\t0\t47.398642\t8.546894\t15.0\t1\n"
                    "4\t0\t2\t178\t1\t3.5\t-1\t0\t0\t0\t0\t1\n"
                    "5\t0\t3\t16\t0\t0\t0\t0\t47.397742\t8.546894\t12.0\t1\n"
                    "6\t0\t2\t20\t0\t0\t0\t0\t0\t0\t0\t1\n")
    loader = mavwp.MAVWPLoader(target_system=1, target_component=1)
    assert loader.load(str(path)) == 7
    wps = [loader.wp(k) for k in range(loader.count())]

    def answer_from_file(mav, request):
        w = wps[request.seq]
        mav.mission_item_send(1, 1, w.seq, w.frame, w.command, w.current, w.autocontinue, w.param1, w.param2,
                              w.param3, w.param4, w.x, w.y, w.z, MISSION)
        return True
    up = upload(bench, wps, answer=answer_from_file)
    assert up.ack.type == M.MAV_MISSION_ACCEPTED, (up.ack, statustexts(up.received))
    down = download(bench, legacy=True)
    fields = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3", "param4", "x",
              "y", "z")
    for w, got in zip(wps, down.items):
        want = tuple(float32(v) if isinstance(v, float) else v for v in (getattr(w, f) for f in fields))
        have = tuple(getattr(got, f) for f in fields)
        assert want == have, (want, have)      # the file's numbers as float32, what MISSION_ITEM carries
    assert len(down.items) == 7


def test_stray_partial_list_messages_are_ignored_and_counted(bench):
    msgs = bench.exchange(lambda mav: mav.mission_write_partial_list_send(1, 1, 0, 3, MISSION), n=2)
    assert not of_type(msgs, "MISSION_ACK")
    assert bench.iface.stats()["missions"]["ignored"] == {"unsupported:MISSION_WRITE_PARTIAL_LIST": 1}


def test_mission_messages_for_the_mission_planner_component_are_handled(bench):
    """PX4 takes mission messages addressed to MAV_COMP_ID_MISSIONPLANNER (190) too."""
    got = bench.exchange(lambda mav: mav.mission_request_list_send(1, M.MAV_COMP_ID_MISSIONPLANNER, MISSION), n=2)
    assert len(of_type(got, "MISSION_COUNT")) == 1, got


def test_ftp_requests_get_an_immediate_nak(bench):
    request = struct.pack("<HBBBBBBI", 41, 0, 4, 15, 0, 0, 0, 0) + b"@PARAM/param.pck"   # OpenFileRO
    payload = list(request + bytes(251 - len(request)))
    msgs = bench.exchange(lambda mav: mav.file_transfer_protocol_send(0, 1, 1, payload))
    naks = of_type(msgs, "FILE_TRANSFER_PROTOCOL")
    assert len(naks) == 1 and naks[0].target_system == 255, naks
    seq, session, opcode, size, req_opcode = struct.unpack_from("<HBBBB", bytes(naks[0].payload))
    assert (seq, opcode, size, req_opcode, naks[0].payload[12]) == (42, 129, 1, 4, 7), naks[0].payload[:13]


def test_nan_yaw_survives_the_round_trip(bench):
    upload(bench, sample_plan(MISSION))
    down = download(bench)
    assert math.isnan(down.items[0].param4) and down.items[1].param4 == 90.0, (down.items[0], down.items[1])
