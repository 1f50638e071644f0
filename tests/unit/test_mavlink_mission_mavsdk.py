"""MAVSDK's MissionRaw (native core, unchanged) uploads and downloads a mission, a geofence and
rally points, and a QGroundControl .plan it imports, through the interface with a fake app."""
import json

from pymavlink.dialects.v20 import common as mavlink
from mavsdk.plugins.mission_raw.mission_raw import MissionItem as RawItem, MissionRaw

from mission_client import FENCE, MISSION, RALLY, HOME_LAT_E7, HOME_LON_E7, sample_plan
from test_mavlink_mavsdk import vehicle  # noqa: F401  (the fixture: MAVSDK connected to a FakeApp)

M = mavlink
FIELDS = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3", "param4", "x", "y",
          "z", "mission_type")


def raw_items(mission_type):
    items = []
    for it in sample_plan(mission_type):
        params = [0.0 if p != p else p for p in (it.param1, it.param2, it.param3, it.param4)]  # MAVSDK: no NaN
        items.append(RawItem(it.seq, it.frame, it.command, 1 if it.seq == 0 else 0, it.autocontinue, *params,
                             it.x, it.y, it.z, mission_type))
    return items


def fields(item) -> tuple:
    return tuple(getattr(item, f) for f in FIELDS if f != "current")


def test_mavsdk_mission_raw_round_trip_of_every_plan_type(vehicle):
    app, iface, system = vehicle
    raw = MissionRaw(system)
    uploads = {MISSION: raw.upload_mission, FENCE: raw.upload_geofence, RALLY: raw.upload_rally_points}
    downloads = {MISSION: raw.download_mission, FENCE: raw.download_geofence, RALLY: raw.download_rallypoints}
    for mission_type in (MISSION, FENCE, RALLY):
        items = raw_items(mission_type)
        uploads[mission_type](items)
        kept = app.plans.get(mission_type)
        assert [(it.seq, it.command, it.x, it.y) for it in kept.items] == \
            [(it.seq, it.command, it.x, it.y) for it in items], (mission_type, kept.items)
        back = downloads[mission_type]()
        assert [fields(it) for it in back] == [fields(it) for it in items], (mission_type, back)
    stats = iface.stats()
    assert stats["missions"]["uploads_completed"] == 3 and stats["handler_errors"] == 0, stats


QGC_PLAN = {
    "fileType": "Plan", "groundStation": "QGroundControl", "version": 1,
    "mission": {"version": 2, "firmwareType": 12, "vehicleType": 2, "cruiseSpeed": 15, "hoverSpeed": 5,
                "plannedHomePosition": [HOME_LAT_E7 * 1e-7, HOME_LON_E7 * 1e-7, 488],
                "items": [
                    {"type": "SimpleItem", "autoContinue": True, "command": 22, "doJumpId": 1, "frame": 3,
                     "params": [0, 0, 0, None, HOME_LAT_E7 * 1e-7, HOME_LON_E7 * 1e-7, 15]},
                    {"type": "SimpleItem", "autoContinue": True, "command": 16, "doJumpId": 2, "frame": 3,
                     "params": [0, 0, 0, None, 47.3986, 8.5456, 20]},
                    {"type": "SimpleItem", "autoContinue": True, "command": 20, "doJumpId": 3, "frame": 2,
                     "params": [0, 0, 0, 0, 0, 0, 0]}]},
    "geoFence": {"version": 2, "circles": [{"circle": {"center": [47.3978, 8.5456], "radius": 300},
                                            "inclusion": True, "version": 1}],
                 "polygons": [{"inclusion": False, "version": 1,
                               "polygon": [[47.3990, 8.5460], [47.3990, 8.5470], [47.3995, 8.5465]]}]},
    "rallyPoints": {"version": 2, "points": [[47.3970, 8.5440, 30]]},
}


def test_qgroundcontrol_plan_imported_by_mavsdk_uploads_whole(vehicle):
    app, iface, system = vehicle
    raw = MissionRaw(system)
    imported = raw.import_qgroundcontrol_mission_from_string(json.dumps(QGC_PLAN))
    raw.upload_mission(imported.mission_items)
    raw.upload_geofence(imported.geofence_items)
    raw.upload_rally_points(imported.rally_items)
    counts = [len(app.plans.get(t)) for t in (MISSION, FENCE, RALLY)]
    assert counts == [len(imported.mission_items), len(imported.geofence_items), len(imported.rally_items)], counts
    assert counts[0] >= 3 and counts[1] == 4 and counts[2] == 1, counts     # circle + 3 vertices, one rally point
    fence_commands = sorted(it.command for it in app.plans.get(FENCE).items)
    assert fence_commands == [M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION] * 3 + \
        [M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION], fence_commands
