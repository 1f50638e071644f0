"""The mission demo on a running stack: a small survey uploaded and flown in AUTO.MISSION, measured.

The plan (takeoff to 10 m, DO_CHANGE_SPEED 5 m/s, a lawnmower of three 30 m passes 10 m apart with
fly-through waypoints of 2 m acceptance radius, land at the last one) is built around the
simulator's home and flown with gcs_scripts.mission.fly_plan over the stack's GCS port. The figures
(fleet/path_metrics.py) are computed on the simulator's ground truth, whose NED origin is that home.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from contract import ports
from contract.map_projection import reproject
from fleet.path_metrics import PathMetrics, path_metrics
from fleet.stack import Stack
from fleet.truth_recorder import TruthRecorder
from gcs_scripts.common import ScriptError, connect
from gcs_scripts.mission import MissionRun, fly_plan
from gcs_scripts.plan_files import Plan, PlanItem
from sitl.geo import DEFAULT_HOME, GeoPoint, parse_home

M = mavlink
SURVEY_ALT_M = 10.0          # above home
SURVEY_SPEED_M_S = 5.0
ACCEPTANCE_RADIUS_M = 2.0
SURVEY_NE_M = ((30.0, 0.0), (30.0, 10.0), (0.0, 10.0), (0.0, 20.0), (30.0, 20.0))   # north, east of home
PATH_ACC_M_S2 = 3.0          # the acceleration phases of the expected time (PX4 MPC_ACC_HOR default)
TRUTH_TAIL_WAIT_S = 3.0


@dataclass
class MissionDemoResult:
    run: MissionRun
    metrics: PathMetrics
    flight_wall_s: float

    def summary_lines(self) -> list[str]:
        flown = self.run.disarmed_s - self.run.started_s
        return ([f"{len(self.run.reached_s)} items reached, {flown:.1f} s of flight from start to disarm, "
                 f"{flown / self.flight_wall_s:.1f}x real time"] + self.metrics.summary_lines())


def sim_home(stack: Stack) -> GeoPoint:
    """The simulator's home: --home among its extra arguments, else the default."""
    args = list(stack.config.sim_args)
    if "--home" in args and args.index("--home") + 1 < len(args):
        return parse_home(args[args.index("--home") + 1])
    return DEFAULT_HOME


def survey_plan(home: GeoPoint) -> Plan:
    def at(north_m: float, east_m: float, command: int, p1: float = 0.0, p2: float = 0.0) -> PlanItem:
        lat, lon = reproject(home.lat_deg, home.lon_deg, north_m, east_m)
        return PlanItem(M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, command, p1, p2, 0.0, float("nan"),
                        int(round(lat * 1e7)), int(round(lon * 1e7)), SURVEY_ALT_M)
    items = [PlanItem(M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_TAKEOFF, 0.0, 0.0, 0.0, float("nan"),
                      0, 0, SURVEY_ALT_M),
             PlanItem(M.MAV_FRAME_MISSION, M.MAV_CMD_DO_CHANGE_SPEED, 1.0, SURVEY_SPEED_M_S, -1.0, 0.0, 0, 0, 0.0)]
    items += [at(n, e, M.MAV_CMD_NAV_WAYPOINT, 0.0, ACCEPTANCE_RADIUS_M) for n, e in SURVEY_NE_M]
    items.append(at(*SURVEY_NE_M[-1], M.MAV_CMD_NAV_LAND))
    return Plan(mission=items)


def fly_mission_measured(stack: Stack, instance: int = 0) -> MissionDemoResult:
    """Upload and fly the survey on vehicle `instance`; ScriptError on any failure."""
    if stack.session is None:
        raise ScriptError("the mission demo needs the stack's Zenoh session for ground truth")
    truth = TruthRecorder(stack.session, instance)
    try:
        vehicle = connect(f"udpin:127.0.0.1:{stack.config.ports.gcs}", sysid=ports.system_id(instance))
        try:
            wall_start_s = time.monotonic()
            run = fly_plan(vehicle, survey_plan(sim_home(stack)))
            flight_wall_s = time.monotonic() - wall_start_s
        finally:
            vehicle.conn.close()
        _wait_truth_until(truth, run.disarmed_s)
        t_s, pos, _ = truth.arrays()
        metrics = path_metrics(t_s, pos, (0.0, 0.0), SURVEY_NE_M, ACCEPTANCE_RADIUS_M, SURVEY_SPEED_M_S,
                               PATH_ACC_M_S2)
    finally:
        truth.close()
    return MissionDemoResult(run, metrics, flight_wall_s)


def _wait_truth_until(truth: TruthRecorder, t_s: float) -> None:
    deadline = time.monotonic() + TRUTH_TAIL_WAIT_S
    while time.monotonic() < deadline:
        latest = truth.latest()
        if latest is not None and latest[0] >= t_s * 1e6:
            return
        time.sleep(0.02)
