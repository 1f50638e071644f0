"""Mission protocol until missions exist: empty downloads, refused uploads."""
import pytest
from pymavlink.dialects.v20 import common as mavlink

from mavlink_fake_app import of_type, stepped_bench

M = mavlink


bench = pytest.fixture(stepped_bench, name="bench")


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


def test_ftp_requests_get_an_immediate_nak(bench):
    import struct
    request = struct.pack("<HBBBBBBI", 41, 0, 4, 15, 0, 0, 0, 0) + b"@PARAM/param.pck"   # OpenFileRO
    payload = list(request + bytes(251 - len(request)))
    msgs = bench.exchange(lambda mav: mav.file_transfer_protocol_send(0, 1, 1, payload))
    naks = of_type(msgs, "FILE_TRANSFER_PROTOCOL")
    assert len(naks) == 1 and naks[0].target_system == 255, naks
    seq, session, opcode, size, req_opcode = struct.unpack_from("<HBBBB", bytes(naks[0].payload))
    assert (seq, opcode, size, req_opcode, naks[0].payload[12]) == (42, 129, 1, 4, 7), naks[0].payload[:13]
