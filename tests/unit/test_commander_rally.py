"""Return with rally points (point-mass vehicle, fake plan source): to the closest rally point
when it is nearer than home, landing there at the rally point's altitude reference; home
otherwise; bad rally items refused with the reason, the Return then going home."""
from __future__ import annotations

import dataclasses
import math

import pytest

from commander_fakes import HOME, Rig
from plan_fakes import FakePlanSource, rally_item

LAND_ERROR_M = 0.5


def flying_at(plans, north_m: float, east_m: float = 0.0, overrides=None) -> Rig:
    rig = Rig({"RTL_RETURN_ALT": 15.0, "RTL_DESCEND_ALT": 8.0, **(overrides or {})}, plans=plans).ready()
    assert rig.cmd.request_arm().ok
    rig.cmd.request_takeoff_above_home(5.0)
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 20.0)
    lat, lon, _ = HOME.to_geodetic((north_m, east_m, 0.0))
    assert rig.cmd.request_reposition(lat, lon, math.nan, 5.0).ok
    rig.run_until(lambda: rig.nav.phase == "hold", 40.0)
    return rig


def return_and_land(rig: Rig) -> tuple[float, float]:
    res = rig.cmd.request_rtl()
    assert res.ok, res
    rig.run_until(lambda: not rig.cmd.armed, 120.0)
    n, e, _ = rig.core.vehicle.pos_ned_m
    return float(n), float(e)


def test_return_lands_at_the_rally_point_nearer_than_home():
    plans = FakePlanSource()
    plans.upload_rally([rally_item(HOME, 300.0, 0.0), rally_item(HOME, 60.0, 20.0)])
    rig = flying_at(plans, 50.0)
    n, e = return_and_land(rig)
    assert math.hypot(n - 60.0, e - 20.0) <= LAND_ERROR_M, (n, e, rig.recorder.texts()[-6:])
    assert "Mode AUTO.RTL to rally point 1" in rig.recorder.texts("mode"), rig.recorder.texts("mode")
    assert "Disarmed (auto: landed)" in rig.recorder.texts("arming")


def test_return_goes_home_when_home_is_nearer():
    plans = FakePlanSource()
    plans.upload_rally([rally_item(HOME, 100.0, 0.0)])
    rig = flying_at(plans, 30.0)
    n, e = return_and_land(rig)
    assert math.hypot(n, e) <= LAND_ERROR_M, (n, e)
    assert "Mode AUTO.RTL" in rig.recorder.texts("mode")


def test_return_altitudes_are_above_the_rally_point():
    """RTL_RETURN_ALT and RTL_DESCEND_ALT count above the destination (PX4 rtl.cpp,
    rtl_direct.cpp): a rally point 10 m above home (relative frame) puts the return at 25 m."""
    plans = FakePlanSource()
    plans.upload_rally([rally_item(HOME, 60.0, 0.0, alt_m=10.0, relative=True)])
    rig = flying_at(plans, 40.0)
    rig.cmd.request_rtl()
    highest = 0.0
    while rig.nav.phase in ("rtl_climb", "rtl_return"):
        rig.step()
        highest = max(highest, rig.altitude_m)
    assert highest == pytest.approx(25.0, abs=1.0), highest
    rig.run_until(lambda: rig.nav.phase == "rtl_land", 60.0)
    assert rig.altitude_m == pytest.approx(18.0, abs=1.0), "RTL_DESCEND_ALT 8 m above the rally point"


def test_rally_points_uploaded_in_flight_are_used_by_the_next_return():
    plans = FakePlanSource()
    rig = flying_at(plans, 50.0)
    plans.upload_rally([rally_item(HOME, 55.0, 0.0)])
    rig.run_s(0.1)
    n, e = return_and_land(rig)
    assert math.hypot(n - 55.0, e) <= LAND_ERROR_M, (n, e)


@pytest.mark.parametrize("field, value, words", [("x", math.nan, "x is nan"), ("frame", 1, "frame 1"),
                                                 ("z", math.inf, "z is inf")])
def test_bad_rally_items_are_refused_and_the_return_goes_home(field, value, words):
    plans = FakePlanSource()
    plans.upload_rally([dataclasses.replace(rally_item(HOME, 55.0, 0.0), **{field: value})])
    rig = flying_at(plans, 50.0)
    refusals = [t for t in rig.recorder.texts("refusal") if t.startswith("Rally points refused")]
    assert len(refusals) == 1 and words in refusals[0], rig.recorder.texts()
    n, e = return_and_land(rig)
    assert math.hypot(n, e) <= LAND_ERROR_M, (n, e)
