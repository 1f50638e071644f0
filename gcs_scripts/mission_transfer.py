"""The ground side of the MAVLink mission protocol: upload and download a plan of one type
(mission, fence, rally) with a Vehicle (common.py).

Upload: MISSION_COUNT, then each MISSION_REQUEST_INT (or legacy MISSION_REQUEST) answered with
that item as MISSION_ITEM_INT, until the vehicle's MISSION_ACK; MISSION_COUNT is re-sent while the
vehicle asks nothing. Download: MISSION_REQUEST_LIST, then MISSION_REQUEST_INT per item, then our
MISSION_ACK. Bounded in vehicle time like every wait of the scripts (ScriptError on a timeout or
a refusal, naming the MAV_MISSION_RESULT).
"""
from __future__ import annotations

from gcs_scripts.common import MAV, ScriptError, Vehicle
from gcs_scripts.plan_files import PlanItem

TRANSFER_TIMEOUT_S = 30.0       # vehicle seconds for a whole transfer
RESEND_VEHICLE_MS = 1000        # re-send the opening message after this long without an answer
TYPE_NAMES = {MAV.MAV_MISSION_TYPE_MISSION: "mission", MAV.MAV_MISSION_TYPE_FENCE: "fence",
              MAV.MAV_MISSION_TYPE_RALLY: "rally points"}


def mission_result_name(result: int) -> str:
    entry = MAV.enums["MAV_MISSION_RESULT"].get(result)
    return entry.name if entry is not None else f"MAV_MISSION_RESULT {result}"


def upload(vehicle: Vehicle, items: list[PlanItem], mission_type: int = MAV.MAV_MISSION_TYPE_MISSION) -> None:
    """Store items on the vehicle as its plan of mission_type (an empty list clears it)."""
    name = TYPE_NAMES.get(mission_type, str(mission_type))
    vehicle.step(f"uploading {len(items)} {name} items")
    got: list = []
    vehicle.listeners.append(got.append)
    try:
        _run_upload(vehicle, items, mission_type, got, name)
    finally:
        vehicle.listeners.remove(got.append)
    vehicle.step(f"{name} uploaded")


def _run_upload(vehicle: Vehicle, items: list[PlanItem], mission_type: int, got: list, name: str) -> None:
    def send_count() -> None:
        vehicle.conn.mav.mission_count_send(vehicle.sysid, vehicle.compid, len(items), mission_type)

    vehicle.mark_request()
    send_count()
    last_ms = [vehicle.time_boot_ms]
    requested = [False]

    def answer() -> int | None:
        while got:
            msg = got.pop(0)
            kind = msg.get_type()
            if getattr(msg, "mission_type", mission_type) != mission_type:
                continue
            if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
                requested[0] = True
                last_ms[0] = vehicle.time_boot_ms
                if not 0 <= msg.seq < len(items):
                    raise ScriptError(f"vehicle asked for {name} item {msg.seq} of {len(items)}")
                _send_item(vehicle, items[msg.seq], msg.seq, mission_type)
            elif kind == "MISSION_ACK":
                return int(msg.type)
        if not requested[0] and vehicle.time_boot_ms is not None and last_ms[0] is not None \
                and vehicle.time_boot_ms - last_ms[0] >= RESEND_VEHICLE_MS:
            send_count()
            last_ms[0] = vehicle.time_boot_ms
        return None

    result = _wait_result(vehicle, answer, name)
    if result != MAV.MAV_MISSION_ACCEPTED:
        raise ScriptError(f"{name} upload refused: {mission_result_name(result)}{vehicle.refusal_reason()}")


def _wait_result(vehicle: Vehicle, answer, name: str) -> int:
    """Pump until answer() gives the vehicle's MISSION_ACK result."""
    box: list[int] = []

    def done() -> bool:
        if not box:
            value = answer()
            if value is not None:
                box.append(value)
        return bool(box)

    vehicle.wait(f"the vehicle to take the {name}", done, TRANSFER_TIMEOUT_S)
    return box[0]


def _send_item(vehicle: Vehicle, item: PlanItem, seq: int, mission_type: int) -> None:
    """Always MISSION_ITEM_INT, as QGroundControl answers a vehicle that has MISSION_INT: PX4
    asks with the legacy MISSION_REQUEST until it sees an _INT item, and the float MISSION_ITEM
    would cost positions about 0.2 m (float32 degrees)."""
    vehicle.conn.mav.mission_item_int_send(
        vehicle.sysid, vehicle.compid, seq, item.frame, item.command, 0, item.autocontinue,
        item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z, mission_type)


def download(vehicle: Vehicle, mission_type: int = MAV.MAV_MISSION_TYPE_MISSION) -> list[PlanItem]:
    """The vehicle's plan of mission_type."""
    name = TYPE_NAMES.get(mission_type, str(mission_type))
    got: list = []
    vehicle.listeners.append(got.append)
    try:
        return _run_download(vehicle, mission_type, got, name)
    finally:
        vehicle.listeners.remove(got.append)


def _run_download(vehicle: Vehicle, mission_type: int, got: list, name: str) -> list[PlanItem]:
    mav = vehicle.conn.mav
    mav.mission_request_list_send(vehicle.sysid, vehicle.compid, mission_type)
    state = {"count": None, "items": {}, "asked_ms": vehicle.time_boot_ms}

    def ask_next() -> None:
        seq = len(state["items"])
        mav.mission_request_int_send(vehicle.sysid, vehicle.compid, seq, mission_type)
        state["asked_ms"] = vehicle.time_boot_ms

    def done() -> bool:
        while got:
            msg = got.pop(0)
            if getattr(msg, "mission_type", mission_type) != mission_type:
                continue
            kind = msg.get_type()
            if kind == "MISSION_COUNT" and state["count"] is None:
                state["count"] = int(msg.count)
                if state["count"] > 0:
                    ask_next()
            elif kind == "MISSION_ITEM_INT" and state["count"] is not None and msg.seq == len(state["items"]):
                state["items"][msg.seq] = PlanItem(msg.frame, msg.command, msg.param1, msg.param2, msg.param3,
                                                   msg.param4, msg.x, msg.y, msg.z, msg.autocontinue)
                if len(state["items"]) < state["count"]:
                    ask_next()
            elif kind == "MISSION_ACK" and msg.type != MAV.MAV_MISSION_ACCEPTED:
                raise ScriptError(f"{name} download refused: {mission_result_name(msg.type)}")
        if state["count"] is not None and len(state["items"]) >= state["count"]:
            return True
        if vehicle.time_boot_ms is not None and state["asked_ms"] is not None \
                and vehicle.time_boot_ms - state["asked_ms"] >= RESEND_VEHICLE_MS:
            if state["count"] is None:
                mav.mission_request_list_send(vehicle.sysid, vehicle.compid, mission_type)
                state["asked_ms"] = vehicle.time_boot_ms
            else:
                ask_next()
        return False

    vehicle.wait(f"the vehicle's {name}", done, TRANSFER_TIMEOUT_S)
    mav.mission_ack_send(vehicle.sysid, vehicle.compid, MAV.MAV_MISSION_ACCEPTED, mission_type)
    return [state["items"][i] for i in range(state["count"])]
