"""Plans in a real `autopilot run` (with `sitl run`), uploaded with pymavlink: a mission, a geofence
and rally points come back equal, with the same opaque ids, from the next process on the same
--state-dir; an uploaded geofence reaches the commander (its arming check), a cleared one leaves it."""
from __future__ import annotations

import struct
import time

from pymavlink import mavutil

from test_gcs_mavlink import SYSTEM_ID, command, recv, stack, wait_prearm  # noqa: F401  (stack: the fixture)

M = mavutil.mavlink
HOME_LAT_E7, HOME_LON_E7 = 473977420, 85455940
PLANS = {
    M.MAV_MISSION_TYPE_MISSION: [
        (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, 0), 0, 0, 10.0),
        (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_WAYPOINT, (0, 1, 0, 0), 900, 0, 15.0),
        (M.MAV_FRAME_MISSION, M.MAV_CMD_NAV_RETURN_TO_LAUNCH, (0, 0, 0, 0), None, None, 0.0)],
    M.MAV_MISSION_TYPE_FENCE: [
        (M.MAV_FRAME_GLOBAL_INT, M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, (300, 0, 0, 0), 0, 0, 0.0)],
    M.MAV_MISSION_TYPE_RALLY: [
        (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_RALLY_POINT, (0, 0, 0, 0), -900, 300, 30.0)],
}
TIMEOUT_S = 10.0


def row(seq, frame, command, params, north_e7, east_e7, z):
    x = 0 if north_e7 is None else HOME_LAT_E7 + north_e7
    y = 0 if east_e7 is None else HOME_LON_E7 + east_e7
    return seq, frame, command, *[float(p) for p in params], x, y, z


def opaque_id(msg) -> int:
    """The uint32 extension after pymavlink's fields (pymavlink 2.4.50 does not decode it)."""
    buf = bytes(msg.get_msgbuf())
    payload = buf[10:10 + buf[1]] + bytes(16)
    return struct.unpack_from("<I", payload, type(msg).unpacker.size)[0]


def upload(gcs, mission_type, items) -> int:
    gcs.mav.mission_count_send(SYSTEM_ID, 1, len(items), mission_type)
    deadline = time.monotonic() + TIMEOUT_S
    while time.monotonic() < deadline:
        m = recv(gcs, ["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"], TIMEOUT_S)
        if m.get_type() == "MISSION_ACK":
            assert m.type == M.MAV_MISSION_ACCEPTED, m
            return opaque_id(m)
        seq, frame, command, p1, p2, p3, p4, x, y, z = row(m.seq, *items[m.seq])
        gcs.mav.mission_item_int_send(SYSTEM_ID, 1, seq, frame, command, 0, 1, p1, p2, p3, p4, x, y, z, mission_type)
    raise AssertionError(f"upload of type {mission_type} not acknowledged within {TIMEOUT_S} s")


def download(gcs, mission_type):
    gcs.mav.mission_request_list_send(SYSTEM_ID, 1, mission_type)
    count = recv(gcs, "MISSION_COUNT", TIMEOUT_S, lambda m: m.mission_type == mission_type)
    rows = []
    for seq in range(count.count):
        gcs.mav.mission_request_int_send(SYSTEM_ID, 1, seq, mission_type)
        m = recv(gcs, "MISSION_ITEM_INT", TIMEOUT_S, lambda m: m.seq == seq)
        rows.append((m.seq, m.frame, m.command, m.param1, m.param2, m.param3, m.param4, m.x, m.y, m.z))
    gcs.mav.mission_ack_send(SYSTEM_ID, 1, M.MAV_MISSION_ACCEPTED, mission_type)
    return opaque_id(count), rows


def test_plans_are_there_after_an_autopilot_restart(stack):
    gcs = stack.gcs
    gcs.wait_heartbeat(timeout=20)
    ids = {t: upload(gcs, t, items) for t, items in PLANS.items()}
    assert all(ids.values()), ids
    stack.autopilot.stop()
    stored = stack.state_dir / "missions_instance3.json"
    assert stored.exists(), sorted(p.name for p in stack.state_dir.iterdir())
    stack.start_autopilot()
    gcs.wait_heartbeat(timeout=20)
    for mission_type, items in PLANS.items():
        plan_id, rows = download(gcs, mission_type)
        want = [row(k, *it) for k, it in enumerate(items)]
        assert (plan_id, rows) == (ids[mission_type], want), (mission_type, plan_id, ids[mission_type], rows, want)
    current = recv(gcs, "MISSION_CURRENT", 5.0)
    assert (current.total, current.mission_state) == (3, M.MISSION_STATE_NOT_STARTED), current


def test_an_uploaded_fence_reaches_the_commander_and_a_cleared_one_leaves_it(stack):
    gcs = stack.gcs
    gcs.wait_heartbeat(timeout=20)
    wait_prearm(gcs)                                     # armable: no fence yet
    far_away = [(M.MAV_FRAME_GLOBAL_INT, M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, (100, 0, 0, 0), 180000, 0, 0.0)]
    assert upload(gcs, M.MAV_MISSION_TYPE_FENCE, far_away) != 0     # a 100 m circle 2 km north of home
    bit = M.MAV_SYS_STATUS_PREARM_CHECK
    recv(gcs, "SYS_STATUS", 10.0, lambda m: not m.onboard_control_sensors_health & bit)
    ack = command(gcs, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    text = recv(gcs, "STATUSTEXT", 5.0, lambda m: "fence" in m.text.lower())
    assert ack.result == M.MAV_RESULT_DENIED, (ack, text)
    gcs.mav.mission_clear_all_send(SYSTEM_ID, 1, M.MAV_MISSION_TYPE_FENCE)
    assert recv(gcs, "MISSION_ACK", TIMEOUT_S).type == M.MAV_MISSION_ACCEPTED
    wait_prearm(gcs)                                     # armable again
