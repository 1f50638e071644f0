"""Geofence and rally points, closed loop (commander + navigator + real flight core on the
simulator's physics and sensors, default noise, in process).

(a) A square inclusion fence 80 m on a side around home, its north edge 40 m north; a
reposition 80 m north at 5 m/s crosses it. GF_ACTION 2 (Hold): the action must start before the
vehicle is 1 m past the edge (issue 9), with and without GF_PREDICT; where it stopped is printed.
(b) Return with a rally point nearer than home (and one farther): lands within 0.5 m of the
rally point (issue 9), in ground truth.

The fence and the rally points are given in latitude/longitude around the simulator's home, so
their ground-truth positions are the offsets written here (the simulator and the autopilot use
the same map projection); the autopilot places them in its own local frame from its estimate.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pytest

from autopilot.estimator.local_frame import LocalOrigin
from commander_flight import Flight
from fleet.flight_metrics import CALM_AIR_BOUNDS
from plan_fakes import FakePlanSource, rally_item, square_items
from sitl.geo import DEFAULT_HOME

TRUTH_HOME = LocalOrigin(DEFAULT_HOME.lat_deg, DEFAULT_HOME.lon_deg, DEFAULT_HOME.alt_m)
EDGE_NORTH_M = 40.0                # the fence's north edge, truth m north of home
PAST_FENCE_LIMIT_M = 1.0           # issue 9: the breach action starts before 1 m past the fence
SPEED_M_S = 5.0
TAKEOFF_M = 5.0
RALLY_NE_M = (40.0, 10.0)          # truth, the nearer rally point
FAR_RALLY_NE_M = (200.0, 0.0)      # farther than home: not chosen
RALLY_LAND_LIMIT_M = CALM_AIR_BOUNDS.landing_distance_m     # 0.5 m (issue 9)


def _flying(overrides: dict, plans: FakePlanSource) -> Flight:
    f = Flight(overrides, plans=plans)
    f.take_off(TAKEOFF_M)
    f.run(2.0)
    return f


def _reposition_truth(f: Flight, north_m: float, east_m: float) -> None:
    lat, lon, _ = TRUTH_HOME.to_geodetic((north_m, east_m, 0.0))
    assert f.cmd.request_reposition(lat, lon, math.nan, SPEED_M_S).ok, f.log[-3:]


@dataclass(frozen=True)
class FenceFigures:
    predict: int
    acted_past_m: float            # truth north at the action minus the edge (negative: short of it)
    speed_at_action_m_s: float     # truth horizontal speed then
    farthest_past_m: float         # the farthest north it went, minus the edge
    held_past_m: float             # where it stood 10 s after the action, minus the edge
    texts: tuple[str, ...]         # the geofence failsafe's STATUSTEXTs

    def report(self) -> str:
        def where(x: float) -> str:
            return f"{x:.2f} m past the fence" if x >= 0 else f"{-x:.2f} m short of the fence"
        return (f"GF_PREDICT {self.predict}: hold started {where(self.acted_past_m)} at "
                f"{self.speed_at_action_m_s:.2f} m/s; the vehicle stopped {where(self.farthest_past_m)} "
                f"and held {where(self.held_past_m)}; {list(self.texts)}")


@lru_cache(maxsize=None)
def fence_flight(predict: int) -> FenceFigures:
    plans = FakePlanSource()
    plans.upload_fence(square_items(TRUTH_HOME, EDGE_NORTH_M))
    f = _flying({"GF_ACTION": 2, "GF_PREDICT": predict}, plans)
    _reposition_truth(f, 2 * EDGE_NORTH_M, 0.0)
    acted_t = None
    farthest = -math.inf
    acted_north = speed = math.nan
    t_end = f.t_s + 40.0
    while f.t_s < t_end:
        f.step()
        truth = f.loop.truth()
        farthest = max(farthest, float(truth.pos_ned_m[0]))
        if acted_t is None and f.event_time("Geofence: ") is not None:
            acted_t = f.t_s
            acted_north = float(truth.pos_ned_m[0])
            speed = float(np.hypot(*truth.vel_ned_m_s[:2]))
            t_end = acted_t + 10.0
    assert acted_t is not None, f"no geofence action; events {f.log[-6:]}"
    texts = tuple(text for _, text in f.log if text.startswith("Geofence: "))
    figures = FenceFigures(predict, acted_north - EDGE_NORTH_M, speed, farthest - EDGE_NORTH_M,
                           float(f.loop.truth().pos_ned_m[0]) - EDGE_NORTH_M, texts)
    print(f"\n{figures.report()}")
    return figures


@pytest.mark.parametrize("predict", [0, 1])
def test_hold_starts_before_1_m_past_the_polygon_fence(predict):
    fig = fence_flight(predict)
    assert fig.acted_past_m < PAST_FENCE_LIMIT_M, fig.report()
    assert fig.texts == ("Geofence: approaching or outside geofence, holding",), fig.report()
    assert fig.held_past_m < 0.0, f"Hold stands inside the fence: {fig.report()}"


def test_without_prediction_the_hold_starts_at_the_fence_at_cruise_speed():
    fig = fence_flight(0)
    assert fig.speed_at_action_m_s >= 0.9 * SPEED_M_S, fig.report()
    assert fig.acted_past_m > -PAST_FENCE_LIMIT_M, f"a position check acts at the fence: {fig.report()}"


def test_with_prediction_the_hold_starts_before_the_fence_and_stops_short_of_it():
    fig = fence_flight(1)
    assert fig.acted_past_m < -10.0, f"PX4's braking prediction is about 23 m at 5 m/s: {fig.report()}"
    assert fig.farthest_past_m < 0.0, fig.report()


@dataclass(frozen=True)
class RallyFigures:
    landed_from_rally_m: float     # truth, horizontal
    landed_from_home_m: float
    mode_texts: tuple[str, ...]

    def report(self) -> str:
        return (f"Return landed {self.landed_from_rally_m:.2f} m from the rally point "
                f"({self.landed_from_home_m:.1f} m from home); {list(self.mode_texts)}")


@lru_cache(maxsize=None)
def rally_flight() -> RallyFigures:
    plans = FakePlanSource()
    plans.upload_rally([rally_item(TRUTH_HOME, *FAR_RALLY_NE_M), rally_item(TRUTH_HOME, *RALLY_NE_M)])
    f = _flying({}, plans)
    _reposition_truth(f, 30.0, 0.0)
    f.until(lambda: f.cmd.status.nav_phase == "hold", 20.0, "reposition reached")
    f.run(2.0)
    assert f.cmd.request_rtl().ok, f.log[-3:]
    f.until(lambda: not f.cmd.armed, 150.0, "landed and disarmed")
    p = f.loop.truth().pos_ned_m
    figures = RallyFigures(float(math.hypot(p[0] - RALLY_NE_M[0], p[1] - RALLY_NE_M[1])),
                           float(math.hypot(p[0], p[1])),
                           tuple(text for _, text in f.log if text.startswith("Mode AUTO.RTL")))
    print(f"\n{figures.report()}")
    return figures


def test_return_lands_within_half_a_metre_of_the_nearer_rally_point():
    fig = rally_flight()
    assert fig.mode_texts == ("Mode AUTO.RTL to rally point 1",), fig.report()
    assert fig.landed_from_rally_m <= RALLY_LAND_LIMIT_M, fig.report()
