"""Mission protocol until missions exist: empty downloads, refused uploads."""
import pytest
from pymavlink.dialects.v20 import common as mavlink

from mavlink_fake_app import Bench, of_type

M = mavlink


@pytest.fixture
def bench():
    b = Bench()
    b.step(1)
    yield b
    b.close()


@pytest.mark.parametrize("mission_type", [M.MAV_MISSION_TYPE_MISSION, M.MAV_MISSION_TYPE_FENCE,
                                          M.MAV_MISSION_TYPE_RALLY])
def test_download_is_an_empty_list(bench, mission_type):
    msgs = bench.exchange(lambda mav: mav.mission_request_list_send(1, 1, mission_type))
    counts = of_type(msgs, "MISSION_COUNT")
    assert len(counts) == 1 and counts[0].count == 0 and counts[0].mission_type == mission_type, counts
    assert counts[0].target_system == 255 and counts[0].target_component == 190


def test_upload_is_refused_with_ack_and_statustext(bench):
    msgs = bench.exchange(lambda mav: mav.mission_count_send(1, 1, 3, M.MAV_MISSION_TYPE_MISSION))
    acks = of_type(msgs, "MISSION_ACK")
    assert len(acks) == 1 and acks[0].type == M.MAV_MISSION_UNSUPPORTED, acks
    assert "not supported" in of_type(msgs, "STATUSTEXT")[0].text


def test_clear_all_is_accepted_and_stray_items_are_counted(bench):
    acks = of_type(bench.exchange(lambda mav: mav.mission_clear_all_send(1, 1, 0)), "MISSION_ACK")
    assert len(acks) == 1 and acks[0].type == M.MAV_MISSION_ACCEPTED
    msgs = bench.exchange(lambda mav: mav.mission_item_int_send(1, 1, 0, 6, 16, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0))
    stats = bench.iface.stats()
    assert not of_type(msgs, "MISSION_ACK") and stats["mission_messages_ignored"] == 1, stats
