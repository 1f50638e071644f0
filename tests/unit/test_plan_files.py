"""Plan files for the mission script (gcs_scripts/plan_files.py): QGroundControl .plan and
QGC WPL 110 waypoint files, read into MISSION_ITEM_INT rows; broken files are refused by name."""
from __future__ import annotations

import json
import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from gcs_scripts.plan_files import PlanFileError, load_plan, parse_qgc_plan, parse_waypoint_file

M = mavlink
LAT, LON = 47.397742, 8.545594


def simple(command, lat=0.0, lon=0.0, alt=10.0, frame=3, jump_id=None, params=None):
    entry = {"type": "SimpleItem", "autoContinue": True, "command": command, "frame": frame,
             "params": params if params is not None else [0, 0, 0, None, lat, lon, alt]}
    if jump_id is not None:
        entry["doJumpId"] = jump_id
    return entry


def qgc_plan(items, fence=None, rally=None):
    return json.dumps({"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
                       "mission": {"version": 2, "firmwareType": 12, "items": items,
                                   "plannedHomePosition": [LAT, LON, 488]},
                       "geoFence": fence or {"version": 2, "polygons": [], "circles": []},
                       "rallyPoints": rally or {"version": 2, "points": []}})


def test_qgc_plan_mission_with_survey_jump_fence_and_rally(tmp_path):
    survey = {"type": "ComplexItem", "complexItemType": "survey",
              "TransectStyleComplexItem": {"Items": [simple(16, LAT + 1e-4, LON, 15), simple(16, LAT + 2e-4, LON, 15)]}}
    items = [simple(22, alt=10, jump_id=1), simple(16, LAT + 1e-4, LON + 1e-4, 12, jump_id=2), survey,
             simple(177, frame=2, jump_id=5, params=[2, 3, 0, 0, 0, 0, 0]), simple(20, frame=2, params=[0] * 7)]
    fence = {"version": 2, "polygons": [{"inclusion": True, "version": 1,
                                         "polygon": [[LAT, LON], [LAT + 1e-3, LON], [LAT + 1e-3, LON + 1e-3]]}],
             "circles": [{"inclusion": False, "version": 1, "circle": {"center": [LAT, LON + 5e-4], "radius": 7.5}}]}
    rally = {"version": 2, "points": [[LAT + 3e-4, LON, 20.0]]}
    path = tmp_path / "survey.plan"
    path.write_text(qgc_plan(items, fence, rally))
    plan = load_plan(path)

    assert [i.command for i in plan.mission] == [22, 16, 16, 16, 177, 20]
    wp = plan.mission[1]
    assert (wp.x, wp.y, wp.z, wp.frame) == (round((LAT + 1e-4) * 1e7), round((LON + 1e-4) * 1e7), 12.0, 3), wp
    assert math.isnan(plan.mission[0].param4), "null parameters are NaN"
    assert plan.mission[4].param1 == 1.0 and plan.mission[4].param2 == 3.0, "DO_JUMP to doJumpId 2 is item index 1"
    assert [i.command for i in plan.fence] == [M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION] * 3 + \
        [M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION]
    assert all(i.param1 == 3.0 for i in plan.fence[:3]) and plan.fence[3].param1 == 7.5
    assert len(plan.rally) == 1 and plan.rally[0].command == M.MAV_CMD_NAV_RALLY_POINT and plan.rally[0].z == 20.0


@pytest.mark.parametrize("text,words", [
    ("{not json", "not JSON"),
    (json.dumps({"fileType": "Mission"}), "fileType"),
    (qgc_plan([simple(16, params=[0, 0, 0])]), "params has 3 values"),
    (qgc_plan([simple(16, LAT + 100, LON)]), "not a valid coordinate"),
    (qgc_plan([simple(16, params=[0, 0, 0, 0, "north", 8.5, 10])]), "is not a number"),
    (qgc_plan([simple(177, frame=2, params=[9, 1, 0, 0, 0, 0, 0])]), "doJumpId 9"),
    (qgc_plan([{"type": "ComplexItem", "complexItemType": "StructureScan"}]), "StructureScan"),
])
def test_broken_qgc_plans_are_refused_by_name(text, words):
    with pytest.raises(PlanFileError) as info:
        parse_qgc_plan(text, "test.plan")
    assert words in str(info.value), str(info.value)


def test_waypoint_file_items_are_read_as_written(tmp_path):
    text = ("QGC WPL 110\n"
            f"0\t1\t0\t16\t0\t0\t0\t0\t{LAT}\t{LON}\t488.0\t1\n"
            f"1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t10.0\t1\n"
            f"2\t0\t3\t16\t2.5\t1.0\t0\t90\t{LAT + 1e-4}\t{LON}\t10.0\t1\n")
    path = tmp_path / "square.waypoints"
    path.write_text(text)
    items = load_plan(path).mission
    assert [i.command for i in items] == [16, 22, 16]
    assert items[2].param1 == 2.5 and items[2].param4 == 90.0 and items[2].x == round((LAT + 1e-4) * 1e7)


@pytest.mark.parametrize("text,words", [
    ("QGC WPL 100\n", "QGC WPL 110"),
    ("QGC WPL 110\n0\t1\t0\t16\n", "4 fields"),
    ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\tx\t8.5\t10\t1\n", "line 2"),
])
def test_broken_waypoint_files_are_refused_by_name(text, words):
    with pytest.raises(PlanFileError) as info:
        parse_waypoint_file(text, "test.waypoints")
    assert words in str(info.value), str(info.value)


def test_an_unreadable_file_is_a_plan_file_error(tmp_path):
    with pytest.raises(PlanFileError, match="cannot read"):
        load_plan(tmp_path / "missing.plan")
    binary = tmp_path / "binary.plan"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(PlanFileError):
        load_plan(binary)
