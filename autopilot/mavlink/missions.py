"""Mission protocol, until missions are implemented: an honest empty vehicle.

Downloads (MISSION_REQUEST_LIST, what QGroundControl and MAVProxy do on connect) get
MISSION_COUNT 0 for every mission type: the vehicle holds no mission, fence or rally points.
Uploads (MISSION_COUNT from the ground) get MISSION_ACK MAV_MISSION_UNSUPPORTED and a
STATUSTEXT. MISSION_CLEAR_ALL is accepted (there is nothing to clear). Stray items and
requests outside a transfer are ignored and counted.
"""
from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from autopilot.events import WARNING

_STRAY = {
    "MISSION_ITEM", "MISSION_ITEM_INT", "MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_SET_CURRENT",
    "MISSION_ACK", "MISSION_WRITE_PARTIAL_LIST", "MISSION_REQUEST_PARTIAL_LIST",
}
HANDLED = frozenset({"MISSION_REQUEST_LIST", "MISSION_COUNT", "MISSION_CLEAR_ALL"} | _STRAY)


class MissionProtocol:
    def __init__(self, events) -> None:
        self._events = events
        self.refused_uploads = 0
        self.ignored = 0

    def handle(self, msg, link) -> None:
        kind = msg.get_type()
        src_sys, src_comp = msg.get_srcSystem(), msg.get_srcComponent()
        mission_type = getattr(msg, "mission_type", mavlink.MAV_MISSION_TYPE_MISSION)
        if kind == "MISSION_REQUEST_LIST":
            link.send(link.encoder.mission_count_encode(src_sys, src_comp, 0, mission_type))
        elif kind == "MISSION_COUNT":
            self.refused_uploads += 1
            self._events.emit(WARNING, "mission upload refused: missions are not supported yet", "refusal")
            link.send(link.encoder.mission_ack_encode(src_sys, src_comp, mavlink.MAV_MISSION_UNSUPPORTED,
                                                      mission_type))
        elif kind == "MISSION_CLEAR_ALL":
            link.send(link.encoder.mission_ack_encode(src_sys, src_comp, mavlink.MAV_MISSION_ACCEPTED,
                                                      mission_type))
        else:
            self.ignored += 1
