"""PARAM_REQUEST_LIST / READ / SET over MAVLink: pacing, bytewise INT32, refusals, persistence."""
import struct

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.param_protocol import PARAMS_PER_POLL, int32_as_float
from mavlink_fake_app import Bench, of_type

M = mavlink


@pytest.fixture
def bench(tmp_path):
    b = Bench(param_path=tmp_path / "params" / "instance_0.json")
    b.step(1)
    yield b
    b.close()


def as_int(pv) -> int:
    return struct.unpack("<i", struct.pack("<f", pv.param_value))[0]


def test_request_list_sends_every_parameter_once_paced(bench):
    count = bench.app.params.count
    bench.client.mav.param_request_list_send(1, 1)
    per_poll, got = [], []
    for _ in range(count // PARAMS_PER_POLL + 3):
        pv = of_type(bench.step(1), "PARAM_VALUE")
        per_poll.append(len(pv))
        got.extend(pv)
    assert max(per_poll) <= PARAMS_PER_POLL, per_poll
    assert sorted(p.param_index for p in got) == list(range(count)), [p.param_index for p in got]
    assert {p.param_count for p in got} == {count}
    names = {p.param_id for p in got}
    assert names == set(bench.app.params.names()), names ^ set(bench.app.params.names())
    by_name = {p.param_id: p for p in got}
    assert by_name["BAT1_N_CELLS"].param_type == M.MAV_PARAM_TYPE_INT32 and as_int(by_name["BAT1_N_CELLS"]) == 3
    assert by_name["NEG_INT"].param_type == M.MAV_PARAM_TYPE_INT32 and as_int(by_name["NEG_INT"]) == -1
    assert by_name["BAT1_CAPACITY"].param_type == M.MAV_PARAM_TYPE_REAL32
    assert by_name["BAT1_CAPACITY"].param_value == 5100.0


def test_read_by_name_and_by_index(bench):
    msgs = bench.exchange(lambda mav: mav.param_request_read_send(1, 1, b"SYS_AUTOSTART", -1))
    pv = of_type(msgs, "PARAM_VALUE")
    assert len(pv) == 1 and pv[0].param_id == "SYS_AUTOSTART" and as_int(pv[0]) == 4001, pv
    idx = bench.app.params.index_of("MIS_TAKEOFF_ALT")
    pv = of_type(bench.exchange(lambda mav: mav.param_request_read_send(1, 1, b"", idx)), "PARAM_VALUE")
    assert len(pv) == 1 and pv[0].param_id == "MIS_TAKEOFF_ALT" and pv[0].param_index == idx, pv


def test_read_unknown_name_or_index_is_counted_and_unanswered(bench):
    for send in (lambda mav: mav.param_request_read_send(1, 1, b"_HASH_CHECK", -1),
                 lambda mav: mav.param_request_read_send(1, 1, b"", 9999)):
        msgs = bench.exchange(send)
        assert not of_type(msgs, "PARAM_VALUE") and not of_type(msgs, "STATUSTEXT"), msgs
    assert bench.iface.stats()["param_reads_unknown"] == 2


def test_set_float_echoes_value_and_persists(bench):
    msgs = bench.exchange(lambda mav: mav.param_set_send(1, 1, b"MIS_TAKEOFF_ALT", 12.5, M.MAV_PARAM_TYPE_REAL32))
    pv = of_type(msgs, "PARAM_VALUE")
    assert len(pv) == 1 and pv[0].param_value == 12.5 and not of_type(msgs, "STATUSTEXT"), msgs
    from autopilot.params.store import ParamStore
    again = ParamStore(bench.app.params.definitions(), bench.app.params.path)
    assert again.get("MIS_TAKEOFF_ALT") == 12.5


def test_set_int_bytewise_including_a_nan_bit_pattern(bench):
    msgs = bench.exchange(lambda mav: mav.param_set_send(1, 1, b"NEG_INT", int32_as_float(-7), M.MAV_PARAM_TYPE_INT32))
    pv = of_type(msgs, "PARAM_VALUE")
    assert len(pv) == 1 and as_int(pv[0]) == -7 and bench.app.params.get("NEG_INT") == -7, pv
    msgs = bench.exchange(lambda mav: mav.param_set_send(1, 1, b"NEG_INT", int32_as_float(-1), M.MAV_PARAM_TYPE_INT32))
    assert bench.app.params.get("NEG_INT") == -1 and as_int(of_type(msgs, "PARAM_VALUE")[0]) == -1


@pytest.mark.parametrize("name, value, ptype, words", [
    (b"MIS_TAKEOFF_ALT", 500.0, M.MAV_PARAM_TYPE_REAL32, "outside"),
    (b"MIS_TAKEOFF_ALT", float("nan"), M.MAV_PARAM_TYPE_REAL32, "not finite"),
    (b"MIS_TAKEOFF_ALT", 5.0, M.MAV_PARAM_TYPE_INT32, "REAL32"),
    (b"BAT1_N_CELLS", 4.0, M.MAV_PARAM_TYPE_REAL32, "INT32"),          # a C-cast value with the wrong type
    (b"BAT1_N_CELLS", int32_as_float(40), M.MAV_PARAM_TYPE_INT32, "outside"),
    (b"BAT1_N_CELLS", int32_as_float(4), M.MAV_PARAM_TYPE_UINT8, "INT32"),
])
def test_refused_set_echoes_unchanged_value_with_reason(bench, name, value, ptype, words):
    before = bench.app.params.get(name.decode())
    msgs = bench.exchange(lambda mav: mav.param_set_send(1, 1, name, value, ptype))
    pv = of_type(msgs, "PARAM_VALUE")
    text = "".join(t.text for t in of_type(msgs, "STATUSTEXT"))
    assert len(pv) == 1 and words in text, (pv, text)
    echoed = as_int(pv[0]) if pv[0].param_type == M.MAV_PARAM_TYPE_INT32 else pv[0].param_value
    assert echoed == before == bench.app.params.get(name.decode()), (echoed, before)
    assert not bench.app.params.dirty and not bench.app.params.path.exists()


def test_set_unknown_param_is_refused_with_statustext(bench):
    msgs = bench.exchange(lambda mav: mav.param_set_send(1, 1, b"NOT_A_PARAM", 1.0, M.MAV_PARAM_TYPE_REAL32))
    assert not of_type(msgs, "PARAM_VALUE") and "NOT_A_PARAM" in of_type(msgs, "STATUSTEXT")[0].text


def test_param_set_for_another_system_is_ignored(bench):
    msgs = bench.exchange(lambda mav: mav.param_set_send(9, 1, b"MIS_TAKEOFF_ALT", 3.0, M.MAV_PARAM_TYPE_REAL32))
    assert not of_type(msgs, "PARAM_VALUE") and bench.app.params.get("MIS_TAKEOFF_ALT") == 2.5


def test_a_new_list_request_restarts_the_list(bench):
    bench.client.mav.param_request_list_send(1, 1)
    first = of_type(bench.step(2), "PARAM_VALUE")
    bench.client.mav.param_request_list_send(1, 1)
    rest = []
    for _ in range(bench.app.params.count // PARAMS_PER_POLL + 3):
        rest.extend(of_type(bench.step(1), "PARAM_VALUE"))
    assert first and sorted(p.param_index for p in rest) == list(range(bench.app.params.count))


def test_unwritable_parameter_file_is_reported_once_and_retried(bench, monkeypatch):
    from autopilot.params import storage as param_storage

    def no_space(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(param_storage.os, "replace", no_space)
    msgs = bench.exchange(lambda mav: mav.param_set_send(1, 1, b"MIS_TAKEOFF_ALT", 9.0, M.MAV_PARAM_TYPE_REAL32),
                          n=500)                                   # two sim seconds
    texts = [t.text for t in of_type(msgs, "STATUSTEXT")]
    assert len([t for t in texts if "not saved" in t]) == 1, texts
    assert bench.app.params.get("MIS_TAKEOFF_ALT") == 9.0 and bench.app.params.dirty
    monkeypatch.undo()
    msgs = bench.step(1500)                                        # past the 5 s retry
    assert "parameters saved again" in [t.text for t in of_type(msgs, "STATUSTEXT")]
    assert not bench.app.params.dirty and bench.app.params.path.exists()
