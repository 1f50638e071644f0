"""Missions flown by outside clients on a real stack at --speed 0, judged by ground truth:
MAVSDK's mission plugin (upload, start, pause, resume, progress, set current item, download,
clear), MAVSDK's mission_raw with a QGroundControl .plan the test writes (mission, fence and rally
points round-trip), MAVSDK's geofence plugin, and MAVProxy (`wp load` of a waypoint file, AUTO.MISSION
by DO_SET_MODE: MAVProxy's own `mode` command cannot switch any PX4 vehicle, see the test)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from contract.map_projection import reproject
from fleet.stack import Stack
from fleet.truth_recorder import TruthRecorder
from mavproxy_console import MavproxyConsole
from sitl.geo import DEFAULT_HOME
import client_waits
from mavsdk_client import mavsdk_system
from stack_support import fast_stack_config

CLIENT_WALL_S = 90.0          # wall bound on each waiting step at --speed 0
ALT_M = 10.0                  # mission altitude above home
SQUARE_M = ((20.0, 0.0), (20.0, 20.0), (0.0, 20.0), (0.0, 0.0))   # north, east of home, m
REACH_TOLERANCE_M = 1.5       # truth track passes each waypoint this close (acceptance radius 1 m + path)


def lat_lon(north_m: float, east_m: float) -> tuple[float, float]:
    return reproject(DEFAULT_HOME.lat_deg, DEFAULT_HOME.lon_deg, north_m, east_m)


def wait_for(what: str, condition, timeout_s: float = CLIENT_WALL_S, status=lambda: ""):
    return client_waits.wait_for(what, condition, timeout_s, status)


def closest_approach_m(truth: TruthRecorder, north_m: float, east_m: float, up_m: float,
                       since_s: float = -math.inf) -> float:
    """Closest ground-truth distance to the point (m) at or after simulation time since_s (NaN: all)."""
    t, pos, _ = truth.arrays()
    if math.isfinite(since_s):
        pos = pos[t >= since_s]
    if len(pos) == 0:
        return math.inf
    return float(np.min(np.linalg.norm(pos - np.array([north_m, east_m, -up_m]), axis=1)))


def sim_time_s(truth: TruthRecorder) -> float:
    latest = truth.latest()
    return math.nan if latest is None else latest[0] / 1e6


def speed_m_s(truth: TruthRecorder, window_s: float = 0.5) -> float:
    t, pos, _ = truth.arrays()
    recent = t >= t[-1] - window_s
    if recent.sum() < 2:
        return math.nan
    p, tt = pos[recent], t[recent]
    return float(np.linalg.norm(p[-1] - p[0]) / (tt[-1] - tt[0]))


@pytest.fixture(scope="module")
def stack(slot_pool, tmp_path_factory):
    """One stack for the module's flights (each judges only the ground truth of its own flight)."""
    with slot_pool.lease() as slot, Stack(fast_stack_config(slot, tmp_path_factory.mktemp("mission_clients"),
                                                            airframe="quad_x"), progress=print) as running:
        truth = TruthRecorder(running.session, 0)
        try:
            yield running, truth
        finally:
            truth.close()


@pytest.fixture
def sdk_system(stack):
    running, truth = stack
    with mavsdk_system(running.config.ports.api_base) as system:
        yield system, truth


def test_mavsdk_mission_upload_fly_pause_resume_jump_download_clear(sdk_system):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.mission import Mission, MissionItem, MissionPlan
    from mavsdk.plugins.telemetry import Telemetry

    system, truth = sdk_system
    start_s = sim_time_s(truth)
    telemetry, action, mission = Telemetry(system), Action(system), Mission(system)
    items = []
    for north, east in SQUARE_M:
        lat, lon = lat_lon(north, east)
        items.append(MissionItem(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=ALT_M, speed_m_s=5.0,
                                 is_fly_through=True, acceptance_radius_m=1.0,
                                 vehicle_action=MissionItem.VehicleAction.NONE))
    mission.upload_mission(MissionPlan(items))
    downloaded = mission.download_mission()
    assert len(downloaded.mission_items) == len(items), downloaded.mission_items
    for sent, got in zip(items, downloaded.mission_items):
        assert abs(sent.latitude_deg - got.latitude_deg) < 1e-6 and abs(sent.longitude_deg - got.longitude_deg) < 1e-6
        assert abs(sent.relative_altitude_m - got.relative_altitude_m) < 0.01, (sent, got)

    wait_for("MAVSDK health all ok", telemetry.health_all_ok, status=lambda: str(telemetry.health()))
    action.arm()
    wait_for("armed", telemetry.armed)
    mission.start_mission()
    progress = lambda: mission.mission_progress()   # noqa: E731
    wait_for("item 2 current", lambda: progress().current >= 1, status=lambda: str(vars(progress())))

    mission.pause_mission()
    paused_at_s = sim_time_s(truth)
    wait_for("3 s of simulation in Hold", lambda: sim_time_s(truth) >= paused_at_s + 3.0)
    held = speed_m_s(truth)
    assert held < 0.3, f"paused mission still moving at {held:.2f} m/s"
    current_when_paused = progress().current

    mission.set_current_mission_item(3)       # jump to the last corner when resumed
    mission.start_mission()
    wait_for("mission finished", mission.is_mission_finished,
             status=lambda: f"{vars(progress())}, sim {sim_time_s(truth):.1f} s")
    first = closest_approach_m(truth, SQUARE_M[0][0], SQUARE_M[0][1], ALT_M, start_s)
    last = closest_approach_m(truth, SQUARE_M[3][0], SQUARE_M[3][1], ALT_M, start_s)
    print(f"closest approach: item 1 {first:.2f} m, item 4 {last:.2f} m; paused at item {current_when_paused + 1}, "
          f"speed in Hold {held:.2f} m/s")
    assert first < REACH_TOLERANCE_M and last < REACH_TOLERANCE_M, (first, last)

    mission.clear_mission()
    assert len(mission.download_mission().mission_items) == 0
    action.land()
    wait_for("disarm after landing", lambda: not telemetry.armed())


def write_qgc_plan(path) -> dict:
    """A QGroundControl plan: takeoff, two waypoints, RTL; an inclusion polygon and an exclusion circle; a rally point."""
    def simple(command, north, east, alt, frame=3, params=(0, 0, 0, None)):
        lat, lon = lat_lon(north, east) if frame != 2 else (0, 0)
        return {"type": "SimpleItem", "autoContinue": True, "command": command, "frame": frame,
                "params": [*params, lat, lon, alt]}
    corners = [lat_lon(-50, -50), lat_lon(80, -50), lat_lon(80, 80), lat_lon(-50, 80)]
    doc = {"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
           "mission": {"version": 2, "firmwareType": 12, "vehicleType": 2, "cruiseSpeed": 15, "hoverSpeed": 5,
                       "plannedHomePosition": [DEFAULT_HOME.lat_deg, DEFAULT_HOME.lon_deg, DEFAULT_HOME.alt_m],
                       "items": [simple(22, 0, 0, ALT_M), simple(16, 10, 0, ALT_M), simple(16, 10, 10, ALT_M),
                                 simple(20, 0, 0, 0, frame=2, params=(0, 0, 0, 0))]},
           "geoFence": {"version": 2, "circles": [{"inclusion": False, "version": 1,
                                                   "circle": {"center": list(lat_lon(40, 40)), "radius": 5.0}}],
                        "polygons": [{"inclusion": True, "version": 1, "polygon": [list(c) for c in corners]}]},
           "rallyPoints": {"version": 2, "points": [[*lat_lon(-10, 0), 15.0]]}}
    path.write_text(json.dumps(doc))
    return doc


def test_mavsdk_mission_raw_qgc_plan_and_geofence_round_trip(sdk_system, tmp_path):
    from mavsdk.plugins.geofence import Circle, FenceType, Geofence, GeofenceData, Point, Polygon
    from mavsdk.plugins.mission_raw import MissionRaw

    system, truth = sdk_system
    raw = MissionRaw(system)
    plan = tmp_path / "flight.plan"
    write_qgc_plan(plan)
    imported = raw.import_qgroundcontrol_mission(str(plan))
    assert len(imported.mission_items) == 4 and len(imported.geofence_items) == 5 and \
        len(imported.rally_items) == 1, vars(imported)
    raw.upload_geofence(imported.geofence_items)
    raw.upload_rally_points(imported.rally_items)
    raw.upload_mission(imported.mission_items)
    for sent, got in ((imported.mission_items, raw.download_mission()),
                      (imported.geofence_items, raw.download_geofence()),
                      (imported.rally_items, raw.download_rallypoints())):
        assert [(i.command, i.x, i.y) for i in sent] == [(i.command, i.x, i.y) for i in got], (sent, got)

    fence = Geofence(system)
    square = Polygon([Point(*lat_lon(n, e)) for n, e in ((-30, -30), (30, -30), (30, 30), (-30, 30))],
                     FenceType.INCLUSION)
    fence.upload_geofence(GeofenceData([square], [Circle(Point(*lat_lon(10, 10)), 3.0, FenceType.EXCLUSION)]))
    got = fence.download_geofence()
    assert len(got.polygons) == 1 and len(got.polygons[0].points) == 4 and len(got.circles) == 1, vars(got)
    assert abs(got.circles[0].radius - 3.0) < 1e-3
    fence.clear_geofence()
    assert not raw.download_geofence()


def test_mavproxy_wp_load_and_mode_auto_fly_the_waypoints(stack, tmp_path):
    running, truth = stack
    start_s = sim_time_s(truth)
    wps = tmp_path / "corner.waypoints"
    rows = ["QGC WPL 110"]
    for seq, (north, east) in enumerate(((0.0, 0.0), (15.0, 0.0), (15.0, 10.0))):
        lat, lon = lat_lon(north, east)
        command = 22 if seq == 0 else 16      # takeoff here, then two waypoints
        rows.append(f"{seq}\t0\t3\t{command}\t0\t0\t0\t0\t{lat:.8f}\t{lon:.8f}\t{ALT_M}\t1")
    wps.write_text("\n".join(rows) + "\n")
    console = MavproxyConsole(f"udpin:127.0.0.1:{running.config.ports.gcs}", modules="wp,mode,cmdlong,arm",
                              cwd=tmp_path)
    try:
        wait_for("MAVProxy to see the vehicle", lambda: console.saw("online system 1"), status=lambda: console.lines[-5:])
        console.type(f"wp load {wps}")
        wait_for("the upload", lambda: console.saw("Sent all 3 waypoints") or console.saw("Loaded 3 waypoints"),
                 status=lambda: console.lines[-5:])
        # MAVProxy's `mode` cannot switch a PX4 vehicle: for MAV_AUTOPILOT_PX4 its mode table is
        # pymavlink's px4_map, which has no AUTO ("Unknown mode AUTO") and whose MISSION entry is a
        # tuple its set_mode() cannot send. PX4 users of MAVProxy send DO_SET_MODE instead: base 1
        # (custom), main 4 (AUTO), sub 4 (MISSION); armed in AUTO.MISSION the mission starts (PX4).
        console.type("long DO_SET_MODE 1 4 4")
        wait_for("DO_SET_MODE accepted", lambda: console.saw("DO_SET_MODE: ACCEPTED"), status=lambda: console.lines[-5:])
        console.type("arm throttle")
        wait_for("arming accepted", lambda: console.saw("COMPONENT_ARM_DISARM: ACCEPTED"), status=lambda: console.lines[-5:])
        wait_for("the last waypoint in ground truth", lambda: closest_approach_m(truth, 15.0, 10.0, ALT_M, start_s) < REACH_TOLERANCE_M,
                 status=lambda: f"closest {closest_approach_m(truth, 15.0, 10.0, ALT_M, start_s):.2f} m; "
                                f"{console.lines[-3:]}")
        print(f"MAVProxy mission: closest approach to the last waypoint "
              f"{closest_approach_m(truth, 15.0, 10.0, ALT_M, start_s):.2f} m")
    finally:
        print(console.close()[-3000:])
