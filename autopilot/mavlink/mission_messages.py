"""The mission protocol's messages, with the MAVLink 2 extension fields pymavlink 2.4.50 lacks.

pymavlink 2.4.50 (the newest on PyPI) predates MISSION_COUNT.opaque_id, MISSION_ACK.opaque_id and
MISSION_CURRENT.mission_id / fence_id / rally_points_id (MAVLink common.xml, all uint32
extensions). A MAVLink 2 extension is bytes appended to the payload in declaration order, and
the CRC extra covers only the base fields, so WithExtensions packs pymavlink's message, appends
the extension fields and frames it with contract/mavlink_framing.pack_frame (trailing zero bytes
trimmed, as every MAVLink 2 sender does). Receivers that know the fields read them; older ones
(pymavlink itself) ignore the extra bytes.
"""
from __future__ import annotations

import struct

from pymavlink.dialects.v20 import common as mavlink

from contract.mavlink_framing import pack_frame

UINT16_MAX = 0xFFFF
MISSION_MODE_UNKNOWN = 0     # MISSION_CURRENT.mission_mode (MAVLink common.xml): 0 unknown,
MISSION_MODE_MISSION = 1     # 1 in a mode that executes mission items,
MISSION_MODE_SUSPENDED = 2   # 2 suspended (not in mission mode)
_OPAQUE_ID = struct.Struct("<I")            # MISSION_COUNT / MISSION_ACK: uint32 opaque_id
_PLAN_IDS = struct.Struct("<III")           # MISSION_CURRENT: mission_id, fence_id, rally_points_id


class WithExtensions:
    """A pymavlink message plus extension fields appended to its payload (sent like any message)."""

    def __init__(self, msg, extension: struct.Struct, *values: int) -> None:
        self.msg = msg
        self._extension = extension.pack(*values)

    def get_type(self) -> str:
        return self.msg.get_type()

    def get_msgId(self) -> int:
        return self.msg.id

    def pack(self, mav, force_mavlink1: bool = False) -> bytes:
        msg = self.msg
        payload = msg.unpacker.pack(*(getattr(msg, name) for name in msg.ordered_fieldnames))
        return pack_frame(mav.seq, mav.srcSystem, mav.srcComponent, msg.id, payload + self._extension,
                          bytes((msg.crc_extra,)))


def mission_count(enc, target_system: int, target_component: int, count: int, mission_type: int,
                  opaque_id: int) -> WithExtensions:
    return WithExtensions(enc.mission_count_encode(target_system, target_component, count, mission_type),
                          _OPAQUE_ID, opaque_id)


def mission_ack(enc, target_system: int, target_component: int, result: int, mission_type: int,
                opaque_id: int = 0) -> WithExtensions:
    """MISSION_ACK; opaque_id is the new plan's for an accepted upload, else 0 (PX4)."""
    return WithExtensions(enc.mission_ack_encode(target_system, target_component, result, mission_type),
                          _OPAQUE_ID, opaque_id)


def mission_current(enc, seq: int, total: int, state: int, mode: int, mission_id: int, fence_id: int,
                    rally_points_id: int) -> WithExtensions:
    """MISSION_CURRENT; total UINT16_MAX when there is no mission (MAVLink common.xml, PX4)."""
    base = enc.mission_current_encode(seq, total if total > 0 else UINT16_MAX, state, mode)
    return WithExtensions(base, _PLAN_IDS, mission_id, fence_id, rally_points_id)


def mission_request(enc, target_system: int, target_component: int, seq: int, mission_type: int, int_mode: bool):
    """MISSION_REQUEST_INT in int mode, the legacy MISSION_REQUEST otherwise (PX4 send_mission_request)."""
    if int_mode:
        return enc.mission_request_int_encode(target_system, target_component, seq, mission_type)
    return enc.mission_request_encode(target_system, target_component, seq, mission_type)


def mission_item_reached(enc, seq: int):
    return enc.mission_item_reached_encode(seq)
