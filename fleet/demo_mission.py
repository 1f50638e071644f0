"""The mission demo on a running stack: a small survey uploaded and flown in AUTO.MISSION, measured.

The plan (takeoff to 10 m, DO_CHANGE_SPEED 5 m/s, a lawnmower of three 30 m passes 10 m apart with
fly-through waypoints of 2 m acceptance radius, land at the last one) is built around the
simulator's home and flown with gcs_scripts.mission.fly_plan over the stack's GCS port. The figures
(fleet/path_metrics.py) are computed on the simulator's ground truth, whose NED origin is that home,
from the takeoff item's MISSION_ITEM_REACHED (the start of the first pass) on, with each waypoint's
MISSION_ITEM_REACHED as the time it was reached; the expected time uses the trajectory limits the
vehicle reports (MPC_ACC_HOR, MPC_JERK_AUTO, MPC_XY_TRAJ_P, read over MAVLink before the flight).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from contract import ports
from contract.map_projection import reproject
from fleet.path_metrics import PathMetrics, PathMetricsError, SpeedProfile, path_metrics
from fleet.stack import Stack
from fleet.truth_recorder import TruthRecorder
from gcs_scripts.common import ScriptError, Vehicle, connect
from gcs_scripts.mission import MissionRun, fly_plan
from gcs_scripts.param import decoded_value, read_param
from gcs_scripts.plan_files import Plan, PlanItem
from sitl.geo import DEFAULT_HOME, GeoPoint, parse_home

M = mavlink
SURVEY_ALT_M = 10.0          # above home
SURVEY_SPEED_M_S = 5.0
ACCEPTANCE_RADIUS_M = 2.0
SURVEY_NE_M = ((30.0, 0.0), (30.0, 10.0), (0.0, 10.0), (0.0, 20.0), (30.0, 20.0))   # north, east of home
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
            profile = vehicle_speed_profile(vehicle, SURVEY_SPEED_M_S)
            plan = survey_plan(sim_home(stack))
            wall_start_s = time.monotonic()
            run = fly_plan(vehicle, plan)
            flight_wall_s = time.monotonic() - wall_start_s
        finally:
            vehicle.conn.close()
        _wait_truth_until(truth, run.disarmed_s)
        metrics = survey_metrics(truth.arrays(), run, plan, profile)
    finally:
        truth.close()
    return MissionDemoResult(run, metrics, flight_wall_s)


def vehicle_speed_profile(vehicle: Vehicle, cruise_m_s: float) -> SpeedProfile:
    """The vehicle's own trajectory limits, read over MAVLink."""
    acc, jerk, traj_p = (float(decoded_value(read_param(vehicle, name)))
                         for name in ("MPC_ACC_HOR", "MPC_JERK_AUTO", "MPC_XY_TRAJ_P"))
    return SpeedProfile(cruise_m_s, acc, jerk, traj_p * acc)


def survey_metrics(truth_arrays, run: MissionRun, plan: Plan, profile: SpeedProfile) -> PathMetrics:
    """The figures of the survey's passes on the truth (t_s, pos_ned_m, on_ground), from the
    takeoff item reached on, each waypoint at its MISSION_ITEM_REACHED."""
    t_s, pos, _ = truth_arrays
    commands = [item.command for item in plan.mission]
    takeoff_seq = commands.index(M.MAV_CMD_NAV_TAKEOFF)
    seqs = [takeoff_seq] + [seq for seq, command in enumerate(commands) if command == M.MAV_CMD_NAV_WAYPOINT]
    missing = [seq for seq in seqs if seq not in run.reached_s]
    if missing:
        raise PathMetricsError(f"no MISSION_ITEM_REACHED for item(s) {', '.join(str(s + 1) for s in missing)}; "
                               f"reached: {sorted(s + 1 for s in run.reached_s)}")
    first = int(t_s.searchsorted(run.reached_s[takeoff_seq]))
    return path_metrics(t_s[first:], pos[first:], ((0.0, 0.0),) + SURVEY_NE_M, ACCEPTANCE_RADIUS_M, profile,
                        reached_s=[run.reached_s[seq] for seq in seqs[1:]])


def _wait_truth_until(truth: TruthRecorder, t_s: float) -> None:
    deadline = time.monotonic() + TRUTH_TAIL_WAIT_S
    while time.monotonic() < deadline:
        latest = truth.latest()
        if latest is not None and latest[0] >= t_s * 1e6:
            return
        time.sleep(0.02)
