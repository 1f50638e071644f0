"""Upload a plan, fly it in AUTO.MISSION, print progress per item, land.

    python -m gcs_scripts.mission --url udpin:127.0.0.1:14550 --plan survey.plan

--plan takes a QGroundControl .plan (its mission, geofence and rally points are uploaded) or a
waypoint file ("QGC WPL 110", the mission only). The vehicle is armed and the mission started
(MAV_CMD_MISSION_START); each MISSION_ITEM_REACHED is printed with the vehicle time. When the
mission is complete (MISSION_CURRENT mission_state COMPLETE) the vehicle lands where it is,
unless the mission itself ended on the ground or in Return mode; the script ends at disarm.
`fly_plan()` is the same flight as a function (used by `sitl demo --mission`).
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field

from gcs_scripts import actions
from gcs_scripts.common import MAV, ScriptError, Vehicle, add_connection_arguments, connect, result_name, run_script
from gcs_scripts.mission_transfer import upload
from gcs_scripts.plan_files import Plan, PlanFileError, load_plan

MISSION_TIMEOUT_S = 1800.0     # vehicle seconds for the whole mission
LAND_TIMEOUT_S = 120.0         # vehicle seconds from the land command to touchdown


@dataclass
class MissionRun:
    """What the flight saw: the vehicle time (s) each item was reached, and of the end."""
    reached_s: dict[int, float] = field(default_factory=dict)
    started_s: float = 0.0
    completed_s: float = 0.0
    disarmed_s: float = 0.0


def upload_plan(vehicle: Vehicle, plan: Plan) -> None:
    """Fence and rally points first (the mission's feasibility check reads the fence), then the mission."""
    if plan.fence:
        upload(vehicle, plan.fence, MAV.MAV_MISSION_TYPE_FENCE)
    if plan.rally:
        upload(vehicle, plan.rally, MAV.MAV_MISSION_TYPE_RALLY)
    if not plan.mission:
        raise ScriptError("the plan has no mission items")
    upload(vehicle, plan.mission, MAV.MAV_MISSION_TYPE_MISSION)


def fly_plan(vehicle: Vehicle, plan: Plan) -> MissionRun:
    """Upload, arm, start, follow to the end, land if still flying, wait for the disarm."""
    if vehicle.armed:
        raise ScriptError("vehicle is already armed; land and disarm it first")
    upload_plan(vehicle, plan)
    actions.wait_position_estimate(vehicle)
    run = MissionRun()
    total = len(plan.mission)

    def on_message(msg) -> None:
        if msg.get_type() == "MISSION_ITEM_REACHED" and msg.seq not in run.reached_s:
            run.reached_s[msg.seq] = vehicle.time_s or 0.0
            vehicle.step(f"reached item {msg.seq + 1} of {total}")

    vehicle.listeners.append(on_message)
    try:
        actions.arm(vehicle)
        _start_mission(vehicle)
        run.started_s = vehicle.time_s or 0.0
        vehicle.wait("the end of the mission (MISSION_CURRENT state COMPLETE)", lambda: _mission_complete(vehicle),
                     MISSION_TIMEOUT_S, lambda: _progress_text(vehicle, total))
        run.completed_s = vehicle.time_s or 0.0
        vehicle.step("mission complete")
        if vehicle.armed and vehicle.landed_state != MAV.MAV_LANDED_STATE_ON_GROUND and vehicle.mode_name != "RTL":
            actions.land(vehicle)
        if vehicle.armed:
            actions.wait_landed(vehicle, LAND_TIMEOUT_S + MISSION_TIMEOUT_S * (vehicle.mode_name == "RTL"))
            actions.wait_auto_disarm(vehicle)
    finally:
        vehicle.listeners.remove(on_message)
    run.disarmed_s = vehicle.time_s or 0.0
    return run


def _start_mission(vehicle: Vehicle) -> None:
    vehicle.step("starting the mission")
    result = vehicle.command_long(MAV.MAV_CMD_MISSION_START,
                                  (0,     # param1: first item
                                   0,     # param2: last item (0: to the end)
                                   0, 0, 0, 0, 0), "mission start")
    if result != MAV.MAV_RESULT_ACCEPTED:
        raise ScriptError(f"mission start refused: {result_name(result)}{vehicle.refusal_reason()}")


def _mission_complete(vehicle: Vehicle) -> bool:
    current = vehicle.last.get("MISSION_CURRENT")
    return current is not None and current.mission_state == MAV.MISSION_STATE_COMPLETE


def _progress_text(vehicle: Vehicle, total: int) -> str:
    current = vehicle.last.get("MISSION_CURRENT")
    item = "?" if current is None else current.seq + 1
    return f"item {item} of {total}, mode {vehicle.mode_name}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_connection_arguments(parser)
    parser.add_argument("--plan", required=True, help="a QGroundControl .plan or a QGC WPL 110 waypoint file")
    args = parser.parse_args()
    try:
        plan = load_plan(args.plan)
    except PlanFileError as exc:
        raise ScriptError(str(exc)) from None
    vehicle = connect(args.url, args.sysid, args.connect_timeout)
    run = fly_plan(vehicle, plan)
    vehicle.step(f"done: {len(run.reached_s)} of {len(plan.mission)} items reached, "
                 f"{run.completed_s - run.started_s:.1f} s from start to completion")


if __name__ == "__main__":
    run_script(main)
