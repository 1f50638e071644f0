"""The commander's geofence failsafe with the point-mass vehicle (commander_fakes) and a fake
plan source: GF_ACTION responses once per breach with PX4's words, the hold inside the fence,
arming refused outside the fence or beyond the maximum distances, bad fence data refused."""
from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.geofence.breach import FENCE_TEXT, MAX_ALTITUDE_TEXT, MAX_DISTANCE_TEXT
from autopilot.mavlink.vehicle_messages import system_status
from commander_fakes import HOME, Rig
from plan_fakes import FakePlanSource, circle_item, square_items

EDGE_M = 40.0                   # the square fence's north edge, m north of home
SPEED_M_S = 5.0


def fenced_rig(overrides=None, items=None) -> Rig:
    plans = FakePlanSource()
    plans.upload_fence(items if items is not None else square_items(HOME, EDGE_M))
    return Rig(overrides, plans=plans).ready()


def fly_up(rig: Rig, height_m: float = 5.0) -> Rig:
    res = rig.cmd.request_arm()
    assert res.ok, res
    rig.cmd.request_takeoff_above_home(height_m)
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 20.0)
    return rig


def reposition_north(rig: Rig, north_m: float) -> None:
    lat, lon, _ = HOME.to_geodetic((north_m, 0.0, 0.0))
    assert rig.cmd.request_reposition(lat, lon, math.nan, SPEED_M_S).ok


def geofence_texts(rig: Rig) -> list[str]:
    """The geofence failsafe's announcements."""
    return [t for t in rig.recorder.texts("failsafe") if t.startswith("Geofence")]


def fly_across_the_edge(rig: Rig, seconds: float = 25.0) -> tuple[float | None, float]:
    """Reposition 40 m past the north edge; north of the vehicle when the action started, and
    the farthest north it went."""
    reposition_north(rig, EDGE_M + 40.0)
    acted_at, farthest = None, -math.inf
    for _ in range(int(seconds * 250)):
        rig.step()
        north = float(rig.core.vehicle.pos_ned_m[0])
        farthest = max(farthest, north)
        if acted_at is None and geofence_texts(rig):
            acted_at = north
    return acted_at, farthest


@pytest.mark.parametrize("predict", [0, 1])
def test_hold_before_1_m_past_the_fence_and_stops_inside(predict):
    rig = fly_up(fenced_rig({"GF_PREDICT": predict}))
    acted_at, farthest = fly_across_the_edge(rig)
    report = f"GF_PREDICT {predict}: acted at {acted_at} m, farthest {farthest:.2f} m, events {rig.recorder.texts()[-4:]}"
    assert acted_at is not None and acted_at < EDGE_M + 1.0, report
    assert geofence_texts(rig) == [f"{FENCE_TEXT}, holding"], report
    assert rig.cmd.mode_name == "AUTO.LOITER" and rig.nav.phase == "hold", report
    assert "Mode AUTO.LOITER restarted (geofence)" in rig.recorder.texts("mode"), report
    final = rig.core.vehicle.pos_ned_m
    keep_m = rig.cmd._geofence.config.min_hor_fence_dist_m
    assert final[0] == pytest.approx(EDGE_M - keep_m, abs=0.3), f"held {final} (PX4 keeps {keep_m:.2f} m); {report}"
    assert rig.cmd.status.failsafe is None, "the breach is over once the vehicle stands inside"
    if predict:
        assert acted_at < EDGE_M - 10.0, f"the prediction acts well before the edge: {report}"


@pytest.mark.parametrize("action, mode", [(3, "AUTO.RTL"), (5, "AUTO.LAND")])
def test_return_and_land_actions(action, mode):
    rig = fly_up(fenced_rig({"GF_ACTION": action}))
    acted_at, _ = fly_across_the_edge(rig, seconds=12.0)
    words = {3: "returning", 5: "landing"}[action]
    assert geofence_texts(rig) == [f"{FENCE_TEXT}, {words}"], rig.recorder.texts()
    assert rig.recorder.texts("mode")[-1].startswith(f"Mode {mode}"), rig.recorder.texts("mode")
    assert acted_at < EDGE_M + 1.0, acted_at
    assert rig.cmd.status.failsafe is not None and system_status(rig.cmd.status) == mavlink.MAV_STATE_CRITICAL, \
        f"HEARTBEAT during the geofence action: {rig.cmd.status.failsafe}"


def test_warning_only_keeps_flying_and_warns_once():
    rig = fly_up(fenced_rig({"GF_ACTION": 1}))
    _, farthest = fly_across_the_edge(rig)
    assert geofence_texts(rig) == [FENCE_TEXT], rig.recorder.texts()
    assert farthest > EDGE_M + 30.0, f"the reposition went on ({farthest:.1f} m)"
    assert rig.nav.phase == "hold" and rig.cmd.mode_name == "AUTO.LOITER"


def test_terminate_stops_the_motors():
    rig = fly_up(fenced_rig({"GF_ACTION": 4}))
    fly_across_the_edge(rig, seconds=12.0)
    assert geofence_texts(rig) == [f"{FENCE_TEXT}, stopping motors"], rig.recorder.texts()
    assert not rig.cmd.armed and "Disarmed (failsafe: geofence)" in rig.recorder.texts("arming")


def test_action_none_checks_nothing():
    rig = fly_up(fenced_rig({"GF_ACTION": 0}))
    _, farthest = fly_across_the_edge(rig)
    assert geofence_texts(rig) == [] and farthest > EDGE_M + 30.0


def test_a_second_breach_acts_again_after_the_first_one_ended():
    rig = fly_up(fenced_rig())
    fly_across_the_edge(rig)
    assert len(geofence_texts(rig)) == 1
    fly_across_the_edge(rig)
    assert len(geofence_texts(rig)) == 2, rig.recorder.texts()


def test_max_horizontal_distance_holds_inside_the_circle_around_home():
    rig = fly_up(Rig({"GF_MAX_HOR_DIST": 30.0}).ready())
    reposition_north(rig, 60.0)
    rig.run_s(25.0)
    assert geofence_texts(rig) == [f"{MAX_DISTANCE_TEXT}, holding"], rig.recorder.texts()
    north = rig.core.vehicle.pos_ned_m[0]
    keep_m = rig.cmd._geofence.config.min_hor_fence_dist_m
    assert north == pytest.approx(30.0 - keep_m, abs=0.3), north


def test_max_vertical_distance_holds_below_the_ceiling():
    rig = fly_up(Rig({"GF_MAX_VER_DIST": 15.0}).ready())
    assert rig.cmd.request_takeoff_above_home(25.0).ok
    rig.run_s(20.0)
    assert geofence_texts(rig) == [f"{MAX_ALTITUDE_TEXT}, holding"], rig.recorder.texts()
    assert rig.altitude_m < 15.0 - 5.0, f"held at {rig.altitude_m:.2f} m, below the 15 m ceiling by PX4's margin"


def test_arming_refused_outside_an_inclusion_fence():
    rig = fenced_rig(items=square_items(HOME, 20.0, centre_ne=(100.0, 0.0)))
    res = rig.cmd.request_arm()
    assert not res.ok and res.reason == "Arming denied: geofence: approaching or outside geofence", res
    assert not rig.cmd.armed
    assert fenced_rig().cmd.request_arm().ok, "inside the fence arming is allowed"
    assert fenced_rig({"GF_ACTION": 0}, items=square_items(HOME, 20.0, centre_ne=(100.0, 0.0))).cmd.request_arm().ok


def test_arming_refused_inside_an_exclusion_circle_and_beyond_max_distance():
    rig = fenced_rig(items=[circle_item(HOME, (3.0, 0.0), 10.0, inclusion=False)])
    assert rig.cmd.request_arm().reason == "Arming denied: geofence: approaching or outside geofence"
    far = Rig({"GF_MAX_HOR_DIST": 50.0}).ready()
    lat, lon, alt = HOME.to_geodetic((80.0, 0.0, 0.0))
    assert far.cmd.set_home(lat, lon, alt).ok
    far.run_s(0.2)
    assert far.cmd.request_arm().reason == "Arming denied: geofence: exceeding maximum distance to Home"


@pytest.mark.parametrize("field, value, words", [
    ("x", math.nan, "x is nan"), ("param1", 2.0, "vertex count 2"), ("frame", 2, "frame 2"),
])
def test_bad_fence_data_is_refused_with_the_reason_and_blocks_arming(field, value, words):
    import dataclasses
    items = [dataclasses.replace(i, **{field: value}) for i in square_items(HOME, EDGE_M)]
    rig = fenced_rig(items=items)
    refusals = [t for t in rig.recorder.texts("refusal") if t.startswith("Geofence refused")]
    assert len(refusals) == 1 and words in refusals[0], rig.recorder.texts()
    res = rig.cmd.request_arm()
    assert not res.ok and "fence not usable" in res.reason and words in res.reason, res


def test_zero_radius_circle_refused():
    rig = fenced_rig(items=[circle_item(HOME, (0.0, 0.0), 0.0)])
    assert any("radius 0 m must be above 0" in t for t in rig.recorder.texts("refusal")), rig.recorder.texts()


def test_a_fence_uploaded_in_flight_without_the_vehicle_in_it_is_dropped():
    plans = FakePlanSource()
    rig = fly_up(Rig(plans=plans).ready())
    plans.upload_fence(square_items(HOME, 10.0, centre_ne=(100.0, 0.0)) + square_items(HOME, 60.0))
    rig.run_s(1.0)
    assert "Geofence invalid, doesn't contain current vehicle position" in rig.recorder.texts("refusal")
    assert geofence_texts(rig) == [], "the dropped area starts no failsafe"
    assert len(rig.cmd._geofence.fence.areas) == 1, "the area around the vehicle is kept"


def test_geofence_check_is_cheap_and_prepared_once_per_plan():
    plans = FakePlanSource()
    plans.upload_fence(square_items(HOME, EDGE_M))
    rig = fly_up(Rig(plans=plans).ready())
    gets = plans.gets
    rig.run_s(5.0)
    assert plans.gets == gets, "the plan is read once, not per step"
