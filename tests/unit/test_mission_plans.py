"""PlanStore: plans persist per instance, atomically; a bad file is an ERROR event and no plans;
a failed write keeps the old plan whole. Plan ids are PX4's CRC-32 of the items."""
import json
import math

import pytest

from autopilot import state_file
from autopilot.events import ERROR, EventBus
from autopilot.mission.plans import Plan, PlanStore, plan_checksum
from mission_client import FENCE, MISSION, RALLY, kept_items

TYPES = (MISSION, FENCE, RALLY)


def events_of(bus):
    got = []
    bus.subscribe(got.append)
    return got


def filled_store(path):
    bus = EventBus()
    store = PlanStore(path, bus)
    for t in TYPES:
        assert store.replace(t, kept_items(t)) is None
    return store


def same(a: Plan, b: Plan) -> bool:
    """Equal plans (NaN parameters compare equal here)."""
    def key(p):
        return p.opaque_id, [tuple("nan" if v != v else v for v in vars(it).values()) for it in p.items]
    return key(a) == key(b)


def test_a_new_store_on_the_same_file_has_the_plans_and_their_ids(tmp_path):
    path = tmp_path / "missions_instance0.json"
    first = filled_store(path)
    bus = EventBus()
    got = events_of(bus)
    second = PlanStore(path, bus)
    for t in TYPES:
        assert same(second.get(t), first.get(t)) and second.get(t).opaque_id != 0, t
    assert math.isnan(second.get(MISSION).items[0].param4)      # NaN yaw kept (as "nan" in the file)
    assert got == [] and second.load_problem is None
    doc = json.loads(path.read_text())
    assert (doc["format"], doc["version"], sorted(doc["plans"])) == ("mavsitl-plans", 1, ["fence", "mission", "rally"])


@pytest.mark.parametrize("damage", ["truncated", "garbage", "other format", "newer version", "bad field",
                                    "wrong opaque id", "invalid item"])
def test_a_bad_file_is_an_error_event_and_no_plans(tmp_path, damage):
    path = tmp_path / "missions_instance0.json"
    filled_store(path)
    text = path.read_text()
    doc = json.loads(text)
    if damage == "truncated":
        path.write_text(text[: len(text) // 2])
    elif damage == "garbage":
        path.write_bytes(b"\x00\xff garbage \x80" * 10)
    elif damage == "other format":
        path.write_text(json.dumps({**doc, "format": "mavsitl-params"}))
    elif damage == "newer version":
        path.write_text(json.dumps({**doc, "version": 2}))
    elif damage == "bad field":
        doc["plans"]["mission"]["items"][1]["x"] = "47.3"
        path.write_text(json.dumps(doc))
    elif damage == "wrong opaque id":
        doc["plans"]["fence"]["opaque_id"] += 1
        path.write_text(json.dumps(doc))
    else:
        doc["plans"]["mission"]["items"][1]["x"] = 910000000      # latitude 91 deg
        doc["plans"]["mission"]["opaque_id"] = 0
        path.write_text(json.dumps(doc))
    bus = EventBus()
    got = events_of(bus)
    store = PlanStore(path, bus)      # never raises
    assert [(len(store.get(t)), store.get(t).opaque_id) for t in TYPES] == [(0, 0)] * 3, damage
    assert len(got) == 1 and got[0].severity == ERROR and "starting with no plans" in got[0].text, got
    assert (tmp_path / "missions_instance0.json.broken").exists() and not path.exists()
    assert store.replace(RALLY, kept_items(RALLY)) is None and PlanStore(path, EventBus()).get(RALLY).opaque_id != 0


def test_a_failed_write_keeps_the_old_plan_whole(tmp_path, monkeypatch):
    path = tmp_path / "missions_instance0.json"
    store = filled_store(path)
    before = store.get(MISSION)
    on_disk = path.read_bytes()
    notified = []
    store.subscribe(notified.append)

    def no_space(src, dst):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(state_file.os, "replace", no_space)
    problem = store.replace(MISSION, kept_items(MISSION)[:3])
    assert problem is not None and "No space left" in problem, problem
    assert store.get(MISSION) is before and path.read_bytes() == on_disk and notified == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["missions_instance0.json"]


def test_replace_refuses_an_invalid_plan_and_keeps_the_old(tmp_path):
    store = filled_store(None)
    before = store.get(FENCE)
    items = kept_items(FENCE)[:2]              # a polygon of 4 vertices cut after 2
    assert "2 of 4 vertices" in store.replace(FENCE, items) and store.get(FENCE) is before
    assert "not kept" in store.replace(7, []), "an unknown plan type"


def test_killed_temp_files_are_removed_on_start(tmp_path):
    path = tmp_path / "missions_instance0.json"
    filled_store(path)
    stale = tmp_path / ".missions_instance0.json.x1y2.tmp"
    stale.write_text('{"format": "mavsi')
    store = PlanStore(path, EventBus())
    assert not stale.exists() and len(store.get(MISSION)) == 10


def reference_crc32_part(data: bytes, crc: int) -> int:
    """NuttX crc32part written out bit by bit (reflected 0xEDB88320, no inversion)."""
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ (0xEDB88320 if crc & 1 else 0)
    return crc


def test_plan_checksum_is_px4s_crc32_over_the_items():
    import struct
    items = kept_items(MISSION)
    crc = 0
    for it in items:
        crc = reference_crc32_part(struct.pack("<BHB4fiif", it.frame, it.command, it.autocontinue, it.param1,
                                               it.param2, it.param3, it.param4, it.x, it.y, it.z), crc)
    assert plan_checksum(items) == crc and crc != 0, (plan_checksum(items), crc)
    assert plan_checksum(()) == 0
    moved = [items[0].__class__(**{**vars(items[0]), "x": items[0].x + 1})] + items[1:]
    assert plan_checksum(moved) != crc      # a 1e-7 deg move changes the id
