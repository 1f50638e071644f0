"""ParamStore: one table, type and range checks, float32 storage, overrides, persistence."""
import math
import struct

import pytest

from autopilot.params.definitions import INT_PARAM_MIN, ParamDef, all_param_defs, float32, gather_param_defs
from autopilot.params.markdown import markdown_table
from autopilot.params.store import ParamStore

DEFS = (
    ParamDef("MIS_TAKEOFF_ALT", 2.5, "m", 0.0, 80.0, "takeoff altitude above home"),
    ParamDef("NAV_DLL_ACT", 0, "enum", 0, 6, "data link loss action", is_int=True),
    ParamDef("MPC_LAND_SPEED", 0.7, "m/s", 0.6, 3.0, "landing speed"),
    ParamDef("COM_DL_LOSS_T", 10, "s", 5, 300, "link loss timeout", is_int=True),
)


def test_table_is_sorted_and_indexed():
    store = ParamStore(DEFS)
    assert store.names() == ("COM_DL_LOSS_T", "MIS_TAKEOFF_ALT", "MPC_LAND_SPEED", "NAV_DLL_ACT")
    assert store.count == 4 and store.index_of("MPC_LAND_SPEED") == 2 and store.index_of("NOPE") is None


def test_real32_values_are_stored_as_float32():
    store = ParamStore(DEFS)
    assert store.get("MPC_LAND_SPEED") == float32(0.7) != 0.7
    r = store.set("MIS_TAKEOFF_ALT", 10.1, persist=False)
    assert r.ok and r.value == float32(10.1), r
    # the value equals what a float32 field carries, bit for bit
    assert struct.pack("<f", store.get("MIS_TAKEOFF_ALT")) == struct.pack("<f", 10.1)


def test_range_limits_compare_in_float32():
    store = ParamStore(DEFS)
    r = store.set("MPC_LAND_SPEED", float32(0.6), persist=False)   # exactly the float32 minimum
    assert r.ok, r
    r = store.set("MPC_LAND_SPEED", 0.59, persist=False)
    assert not r.ok and "outside [0.6, 3]" in r.reason and r.value == float32(0.6), r


def test_refusals_leave_value_unchanged_and_say_why():
    store = ParamStore(DEFS)
    cases = [
        ("MIS_TAKEOFF_ALT", 81.0, "outside"),
        ("MIS_TAKEOFF_ALT", math.nan, "not finite"),
        ("MIS_TAKEOFF_ALT", math.inf, "not finite"),
        ("MIS_TAKEOFF_ALT", "5", "not a number"),
        ("MIS_TAKEOFF_ALT", True, "not a number"),
        ("MIS_TAKEOFF_ALT", 1e39, "32-bit float"),
        ("NAV_DLL_ACT", 2.5, "not an integer"),
        ("NAV_DLL_ACT", 7, "outside"),
        ("NOT_A_PARAM", 1.0, "unknown parameter"),
    ]
    for name, value, words in cases:
        before = store.get(name) if name in store else None
        r = store.set(name, value, persist=False)
        assert not r.ok and words in r.reason, (name, value, r)
        if before is not None:
            assert store.get(name) == before, (name, value)
    assert not store.dirty


def test_int_params_are_python_ints():
    store = ParamStore(DEFS)
    r = store.set("NAV_DLL_ACT", 3.0, persist=False)
    assert r.ok and store.get("NAV_DLL_ACT") == 3 and isinstance(store.get("NAV_DLL_ACT"), int), r


def test_overrides_replace_defaults_and_are_checked():
    store = ParamStore(DEFS, overrides={"MIS_TAKEOFF_ALT": 5.0})
    assert store.get("MIS_TAKEOFF_ALT") == 5.0 and store.default("MIS_TAKEOFF_ALT") == 5.0
    assert store.non_default_values() == {}
    with pytest.raises(ValueError, match="unknown parameter"):
        ParamStore(DEFS, overrides={"BOGUS": 1.0})
    with pytest.raises(ValueError, match="outside"):
        ParamStore(DEFS, overrides={"MIS_TAKEOFF_ALT": 500.0})


def test_duplicate_definitions_are_an_error():
    with pytest.raises(ValueError, match="defined twice"):
        gather_param_defs([DEFS, (ParamDef("NAV_DLL_ACT", 0, "", 0, 1, "again", is_int=True),)])


def test_int_param_range_must_survive_bytewise_encoding():
    with pytest.raises(ValueError, match="bytewise"):
        ParamStore([ParamDef("BIG_NEG", 0, "", INT_PARAM_MIN - 1, 0, "x", is_int=True)])


def test_subscribers_see_changes_once_and_a_faulty_one_does_no_harm():
    store = ParamStore(DEFS)
    seen = []
    store.subscribe(lambda n, v: 1 / 0)
    store.subscribe(lambda n, v: seen.append((n, v)))
    store.set("NAV_DLL_ACT", 2, persist=False)
    store.set("NAV_DLL_ACT", 2, persist=False)      # no change, no notification
    assert seen == [("NAV_DLL_ACT", 2)], seen
    assert store.get("NAV_DLL_ACT") == 2


def test_set_persists_and_reload_restores(tmp_path):
    path = tmp_path / "params" / "instance_0.json"
    store = ParamStore(DEFS, path)
    assert store.set("MIS_TAKEOFF_ALT", 12.5).ok
    assert store.set("NAV_DLL_ACT", 2).ok
    again = ParamStore(DEFS, path)
    assert again.get("MIS_TAKEOFF_ALT") == 12.5 and again.get("NAV_DLL_ACT") == 2, again.as_dict()
    assert again.load_problems == []


def test_file_values_out_of_range_or_unknown_are_reported_and_defaults_kept(tmp_path):
    path = tmp_path / "p.json"
    path.write_text('{"format": "mavsitl-params", "version": 1, '
                    '"params": {"MIS_TAKEOFF_ALT": 900.0, "GONE_PARAM": 1, "NAV_DLL_ACT": 1.5, "COM_DL_LOSS_T": 20}}')
    store = ParamStore(DEFS, path)
    assert store.get("MIS_TAKEOFF_ALT") == 2.5 and store.get("NAV_DLL_ACT") == 0, store.as_dict()
    assert store.get("COM_DL_LOSS_T") == 20
    text = " | ".join(store.load_problems)
    assert "GONE_PARAM" in text and "MIS_TAKEOFF_ALT" in text and "NAV_DLL_ACT" in text, text


def test_broken_file_is_reported_set_aside_and_defaults_used(tmp_path):
    path = tmp_path / "p.json"
    path.write_bytes(b'{"format": "mavsitl-params", "version": 1, "params": {"MIS_TAK')
    store = ParamStore(DEFS, path)
    assert store.as_dict()["MIS_TAKEOFF_ALT"] == 2.5
    assert any("not valid JSON" in p for p in store.load_problems), store.load_problems
    assert (tmp_path / "p.json.broken").exists() and not path.exists()
    assert store.set("MIS_TAKEOFF_ALT", 4.0).ok and ParamStore(DEFS, path).get("MIS_TAKEOFF_ALT") == 4.0


def test_unknown_format_is_reported(tmp_path):
    path = tmp_path / "p.json"
    path.write_text('{"something": "else"}')
    store = ParamStore(DEFS, path)
    assert any("not a mavsitl-params file" in p for p in store.load_problems), store.load_problems


def test_markdown_lists_every_parameter_with_range():
    text = markdown_table(DEFS)
    for d in DEFS:
        assert f"| {d.name} |" in text, d.name
    assert "| NAV_DLL_ACT | INT32 | 0 | 0 | 6 | enum |" in text


def test_project_table_builds():
    store = ParamStore(all_param_defs())
    assert "BAT1_CAPACITY" in store and "SYS_AUTOSTART" in store, store.names()


def test_set_that_cannot_be_saved_is_applied_and_says_so(tmp_path, monkeypatch):
    from autopilot.params import storage as param_storage
    store = ParamStore(DEFS, tmp_path / "p.json")
    monkeypatch.setattr(param_storage.os, "replace", lambda a, b: (_ for _ in ()).throw(OSError(30, "Read-only")))
    r = store.set("MIS_TAKEOFF_ALT", 3.0)
    assert r.ok and r.value == 3.0 and "not saved" in r.reason and store.dirty, r
