"""A ground station's side of the mission protocol, for tests over the stepped bench.

upload() sends MISSION_COUNT and answers every MISSION_REQUEST(_INT) with the item asked for
(MISSION_ITEM_INT, or the legacy MISSION_ITEM with legacy=True) until a MISSION_ACK comes;
download() asks for the list and every item. Both record what the vehicle sent, with the
simulation time of the poll it arrived after. Items are GcsItem rows (MISSION_ITEM_INT fields).
"""
from __future__ import annotations

import struct
from dataclasses import dataclass, field, replace

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mission.items import MissionItem

M = mavlink
MISSION, FENCE, RALLY = M.MAV_MISSION_TYPE_MISSION, M.MAV_MISSION_TYPE_FENCE, M.MAV_MISSION_TYPE_RALLY
FLOAT_FRAME = {M.MAV_FRAME_GLOBAL_INT: M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT:
               M.MAV_FRAME_GLOBAL_RELATIVE_ALT}
HOME_LAT_E7, HOME_LON_E7 = 473977420, 85455940     # PX4 SITL's default home, degE7


@dataclass(frozen=True)
class GcsItem:
    seq: int
    frame: int
    command: int
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0              # degE7 for positions
    y: int = 0
    z: float = 0.0
    mission_type: int = MISSION
    current: int = 0
    autocontinue: int = 1


def at(seq: int, command: int, north_e7: int = 0, east_e7: int = 0, z: float = 20.0,
       frame: int = M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mission_type: int = MISSION, **params) -> GcsItem:
    """An item with a position near home (offsets in degE7)."""
    return GcsItem(seq, frame, command, x=HOME_LAT_E7 + north_e7, y=HOME_LON_E7 + east_e7, z=z,
                   mission_type=mission_type, **params)


def no_position(seq: int, command: int, **params) -> GcsItem:
    return GcsItem(seq, M.MAV_FRAME_MISSION, command, **params)


def sample_plan(mission_type: int) -> list[GcsItem]:
    """A plan of each type using every command the vehicle takes for it."""
    if mission_type == MISSION:
        return [at(0, M.MAV_CMD_NAV_TAKEOFF, z=10.0, param4=float("nan")),
                at(1, M.MAV_CMD_NAV_WAYPOINT, 900, 0, param1=2.0, param2=1.5, param4=90.0),
                no_position(2, M.MAV_CMD_DO_CHANGE_SPEED, param1=1.0, param2=4.0, param3=-1.0),
                at(3, M.MAV_CMD_NAV_LOITER_TIME, 900, 900, z=25.0, param1=5.0),
                no_position(4, M.MAV_CMD_DO_JUMP, param1=1.0, param2=2.0),
                no_position(5, M.MAV_CMD_NAV_DELAY, param1=3.0, param2=-1.0, param3=-1.0, param4=-1.0),
                at(6, M.MAV_CMD_NAV_LOITER_UNLIM, 0, 900, z=30.0, frame=M.MAV_FRAME_GLOBAL_INT, param4=float("nan")),
                no_position(7, M.MAV_CMD_DO_SET_HOME, param1=1.0),
                at(8, M.MAV_CMD_NAV_LAND, 0, 0, z=0.0),
                no_position(9, M.MAV_CMD_NAV_RETURN_TO_LAUNCH)]
    if mission_type == FENCE:
        square = [(-2000, -2000), (-2000, 2000), (2000, 2000), (2000, -2000)]
        items = [at(k, M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, n, e, z=0.0, mission_type=FENCE,
                    frame=M.MAV_FRAME_GLOBAL_INT, param1=4.0) for k, (n, e) in enumerate(square)]
        items += [at(4, M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 500, 500, z=0.0, mission_type=FENCE,
                     frame=M.MAV_FRAME_GLOBAL_INT, param1=15.0),
                  at(5, M.MAV_CMD_NAV_FENCE_RETURN_POINT, 0, 0, z=0.0, mission_type=FENCE,
                     frame=M.MAV_FRAME_GLOBAL_INT)]
        return items
    return [at(0, M.MAV_CMD_NAV_RALLY_POINT, 1500, 0, z=15.0, mission_type=RALLY),
            at(1, M.MAV_CMD_NAV_RALLY_POINT, -1500, 300, z=25.0, mission_type=RALLY)]


def kept_items(mission_type: int) -> list[MissionItem]:
    """The sample plan as the vehicle keeps it."""
    return [MissionItem(it.seq, it.frame, it.command, it.current, it.autocontinue, it.param1, it.param2, it.param3,
                        it.param4, it.x, it.y, it.z, it.mission_type) for it in sample_plan(mission_type)]


def renumbered(items: list[GcsItem]) -> list[GcsItem]:
    return [replace(it, seq=k) for k, it in enumerate(items)]


def send_item(mav, item: GcsItem, legacy: bool = False, target=(1, 1)) -> None:
    if legacy:
        positional = item.frame != M.MAV_FRAME_MISSION
        scale = 1e-7 if positional else 1.0
        mav.mission_item_send(*target, item.seq, FLOAT_FRAME.get(item.frame, item.frame), item.command,
                              item.current, item.autocontinue, item.param1, item.param2, item.param3, item.param4,
                              item.x * scale, item.y * scale, item.z, item.mission_type)
    else:
        mav.mission_item_int_send(*target, item.seq, item.frame, item.command, item.current, item.autocontinue,
                                  item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z,
                                  item.mission_type)


@dataclass
class Exchange:
    ack: object = None                                   # the MISSION_ACK that ended it (None: none came)
    requests: list = field(default_factory=list)         # (sim t_us, message type, seq) of each request
    received: list = field(default_factory=list)         # everything the vehicle sent meanwhile
    count: object = None                                 # download: the MISSION_COUNT
    items: list = field(default_factory=list)            # download: the items received


def for_me(msgs, client) -> list:
    """The messages addressed to `client` (or to everyone): a link's ground stations all hear all."""
    me = client.mav.srcSystem
    return [m for m in msgs if getattr(m, "target_system", me) in (0, me)]


def upload(bench, items, mission_type: int = MISSION, legacy: bool = False, count: int | None = None,
           skip_once=(), polls: int = 400, client=None, answer=None) -> Exchange:
    """Upload `items`; requests for the seqs in skip_once are left unanswered the first time.
    answer(mav, request) replaces the normal reply when given (returns True if it answered)."""
    client = client or bench.client
    out = Exchange()
    client.mav.mission_count_send(1, 1, len(items) if count is None else count, mission_type)
    skipped = set()
    for _ in range(polls):
        batch = for_me(bench.step_client(client), client)
        out.received += batch
        for msg in batch:
            kind = msg.get_type()
            if kind in ("MISSION_REQUEST", "MISSION_REQUEST_INT"):
                out.requests.append((bench.app.t_us, kind, msg.seq))
                if answer is not None and answer(client.mav, msg):
                    continue
                if msg.seq in skip_once and msg.seq not in skipped:
                    skipped.add(msg.seq)
                    continue
                if msg.seq < len(items):
                    send_item(client.mav, items[msg.seq], legacy)
            elif kind == "MISSION_ACK":
                out.ack = msg
                return out
    return out


def download(bench, mission_type: int = MISSION, legacy: bool = False, polls: int = 400, ack: bool = True,
             client=None) -> Exchange:
    client = client or bench.client
    out = Exchange()
    client.mav.mission_request_list_send(1, 1, mission_type)
    for _ in range(polls):
        batch = for_me(bench.step_client(client), client)
        out.received += batch
        for msg in batch:
            kind = msg.get_type()
            if kind == "MISSION_COUNT" and out.count is None:
                out.count = msg
                if msg.count == 0:
                    return out
                request(client.mav, 0, mission_type, legacy)
            elif kind in ("MISSION_ITEM", "MISSION_ITEM_INT"):
                out.items.append(msg)
                if msg.seq + 1 < out.count.count:
                    request(client.mav, msg.seq + 1, mission_type, legacy)
                else:
                    if ack:
                        client.mav.mission_ack_send(1, 1, M.MAV_MISSION_ACCEPTED, mission_type)
                        out.received += bench.step_client(client)     # the vehicle takes the ACK
                    return out
            elif kind == "MISSION_ACK":
                out.ack = msg
                return out
    return out


def request(mav, seq: int, mission_type: int, legacy: bool) -> None:
    if legacy:
        mav.mission_request_send(1, 1, seq, mission_type)
    else:
        mav.mission_request_int_send(1, 1, seq, mission_type)


def extension_fields(msg, fmt: str) -> tuple:
    """The MAVLink 2 extension fields after pymavlink's own (which pymavlink 2.4.50 drops)."""
    buf = bytes(msg.get_msgbuf())
    payload = buf[10:10 + buf[1]]
    base = type(msg).unpacker.size
    payload += bytes(base + struct.calcsize(fmt) - len(payload))
    return struct.unpack_from(fmt, payload, base)


def opaque_id(msg) -> int:
    """MISSION_COUNT / MISSION_ACK opaque_id."""
    return extension_fields(msg, "<I")[0]


def item_fields(msg) -> tuple:
    """A received MISSION_ITEM(_INT) as comparable numbers (NaN as a string)."""
    return tuple("nan" if v != v else v for v in (
        msg.seq, msg.frame, msg.command, msg.autocontinue, msg.param1, msg.param2, msg.param3, msg.param4,
        msg.x, msg.y, msg.z, msg.mission_type))


def gcs_fields(item: GcsItem, legacy: bool = False) -> tuple:
    """What item_fields gives for `item` sent back (legacy: float frames and degrees, float32)."""
    x, y, frame = item.x, item.y, item.frame
    if legacy:
        frame = FLOAT_FRAME.get(frame, frame)
        if item.frame != M.MAV_FRAME_MISSION:
            x, y = float32(x * 1e-7), float32(y * 1e-7)
        else:
            x, y = float(x), float(y)
    return tuple("nan" if v != v else v for v in (
        item.seq, frame, item.command, item.autocontinue, float32(item.param1), float32(item.param2),
        float32(item.param3), float32(item.param4), x, y, float32(item.z), item.mission_type))


def float32(value: float) -> float:
    return struct.unpack("<f", struct.pack("<f", value))[0]


def of_type(msgs, name: str) -> list:
    return [m for m in msgs if m.get_type() == name]
