"""What QGroundControl sends when it connects to a PX4 vehicle, answered as PX4 answers it,
without STATUSTEXT noise (QGroundControl itself cannot run here: no display)."""
import pytest
from pymavlink.dialects.v20 import common as mavlink

from mavlink_fake_app import of_type, stepped_bench

M = mavlink


bench = pytest.fixture(stepped_bench, name="bench")


def test_qgroundcontrol_like_connect_sequence(bench):
    qgc = bench.client.mav
    qgc.srcComponent = M.MAV_COMP_ID_MISSIONPLANNER            # QGC's component id (190)
    qgc.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, M.MAV_STATE_ACTIVE)
    qgc.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 300, 0, 0, 0, 0, 0, 0)     # PROTOCOL_VERSION
    qgc.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)     # AUTOPILOT_VERSION
    qgc.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 395, 0, 0, 0, 0, 0, 0)     # COMPONENT_INFORMATION
    qgc.param_request_read_send(1, 1, b"_HASH_CHECK", -1)
    qgc.param_request_list_send(1, 0)
    for mission_type in (M.MAV_MISSION_TYPE_MISSION, M.MAV_MISSION_TYPE_FENCE, M.MAV_MISSION_TYPE_RALLY):
        qgc.mission_request_list_send(1, 1, mission_type)
    qgc.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, M.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0, 0, 0)
    qgc.system_time_send(1_700_000_000_000_000, 0)
    msgs = bench.step(bench.app.params.count // 10 + 5)
    acks = {a.command: [] for a in of_type(msgs, "COMMAND_ACK")}
    for a in of_type(msgs, "COMMAND_ACK"):
        acks[a.command].append(a.result)
    assert acks == {M.MAV_CMD_REQUEST_MESSAGE: [M.MAV_RESULT_ACCEPTED, M.MAV_RESULT_ACCEPTED,
                                                M.MAV_RESULT_UNSUPPORTED, M.MAV_RESULT_ACCEPTED]}, acks
    assert len(of_type(msgs, "AUTOPILOT_VERSION")) == 1 and len(of_type(msgs, "HOME_POSITION")) >= 1
    values = of_type(msgs, "PARAM_VALUE")
    assert sorted(v.param_index for v in values) == list(range(bench.app.params.count))
    counts = of_type(msgs, "MISSION_COUNT")
    assert [(c.mission_type, c.count) for c in counts] == [(0, 0), (1, 0), (2, 0)], counts
    assert of_type(msgs, "STATUSTEXT") == [], [t.text for t in of_type(msgs, "STATUSTEXT")]
    stats = bench.iface.stats()
    assert stats["handler_errors"] == 0 and stats["rx"]["bad_frames"] == 0, stats
    assert bench.app.commander.gcs_heartbeats, "the GCS heartbeat reached the commander"
