"""The MAVLink parameter protocol over the ParamStore.

PARAM_REQUEST_LIST: every parameter as PARAM_VALUE with param_index/param_count, paced
(PARAMS_PER_POLL per poll and link) so nothing overflows a socket buffer and the loop never
waits. PARAM_REQUEST_READ by name or by index; unknown ones are counted and get no answer
(the client times out, as with PX4). PARAM_SET: type and range checked; the
PARAM_VALUE echo (sent on every link, so all ground stations stay in sync) carries the value
now held, unchanged if refused, and a refusal also gets a STATUSTEXT.

INT32 values travel bytewise in the float field (PX4's encoding, capability
PARAM_ENCODE_BYTEWISE): the int's 4 bytes reinterpreted as a float32. The incoming value is
read from the frame's raw bytes, so no float conversion can alter the bit pattern.
"""
from __future__ import annotations

import logging
import struct

from pymavlink.dialects.v20 import common as mavlink

from autopilot.events import WARNING
from contract.mavlink_framing import HEADER_LEN, V1_HEADER_LEN, V2_MARKER

PARAMS_PER_POLL = 10
TYPE_INT32 = mavlink.MAV_PARAM_TYPE_INT32
TYPE_REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
_TYPE_NAMES = {TYPE_INT32: "INT32", TYPE_REAL32: "REAL32"}

_log = logging.getLogger(__name__)


def int32_as_float(value: int) -> float:
    """PX4's bytewise encoding: the int32's bytes read as a float32."""
    return struct.unpack("<f", struct.pack("<i", value))[0]


def float_bytes_as_int32(raw4: bytes) -> int:
    return struct.unpack("<i", raw4)[0]


def raw_param_value_bytes(msg) -> bytes:
    """The 4 bytes of param_value (first payload field of PARAM_SET) straight from the frame."""
    frame = msg.get_msgbuf()
    header = HEADER_LEN if frame[0] == V2_MARKER else V1_HEADER_LEN
    payload_len = frame[1]
    raw = bytes(frame[header:header + min(4, payload_len)])
    return raw + bytes(4 - len(raw))      # MAVLink 2 trims trailing zero bytes


def _type_name(t: int) -> str:
    return _TYPE_NAMES.get(t, f"type {t}")


class ParamProtocol:
    def __init__(self, params, events) -> None:
        self._params = params
        self._events = events
        self.refused_sets = 0
        self.unknown_requests = 0

    def param_value(self, enc, index: int):
        d = self._params.definitions()[index]
        value = self._params.value_at(index)
        if d.is_int:
            return enc.param_value_encode(d.name.encode(), int32_as_float(value), TYPE_INT32,
                                          self._params.count, index)
        return enc.param_value_encode(d.name.encode(), value, TYPE_REAL32, self._params.count, index)

    # ----- requests ----------------------------------------------------------------------
    def start_list(self, link) -> None:
        """PARAM_REQUEST_LIST: (re)start sending the whole table on this link."""
        link.param_cursor = 0

    def pump(self, link) -> None:
        """Send the next few PARAM_VALUE of a list in progress on `link`."""
        cursor = link.param_cursor
        if cursor is None:
            return
        end = min(self._params.count, cursor + PARAMS_PER_POLL)
        for index in range(cursor, end):
            link.send(self.param_value(link.encoder, index))
        link.param_cursor = end if end < self._params.count else None

    def read(self, msg, link) -> None:
        """PARAM_REQUEST_READ: by index if param_index >= 0, else by name."""
        if msg.param_index >= 0:
            index = msg.param_index if msg.param_index < self._params.count else None
            what = f"index {msg.param_index}"
        else:
            index = self._params.index_of(msg.param_id)
            what = repr(msg.param_id)
        if index is None:      # clients probe names (QGC's _HASH_CHECK cache key): count, no STATUSTEXT
            self.unknown_requests += 1
            _log.info("param read: no parameter %s", what)
            return
        link.send(self.param_value(link.encoder, index))

    def set(self, msg, links) -> None:
        """PARAM_SET: check, apply (saving is batched by the interface), echo on every link."""
        params = self._params
        index = params.index_of(msg.param_id)
        if index is None:
            self.refused_sets += 1
            self._events.emit(WARNING, f"param set: no parameter {msg.param_id!r}", "refusal")
            return
        d = params.definitions()[index]
        expected = TYPE_INT32 if d.is_int else TYPE_REAL32
        if msg.param_type != expected:
            self._refuse(f"param set {d.name}: it is {_type_name(expected)}, PARAM_SET said "
                         f"{_type_name(msg.param_type)}")
        else:
            raw = raw_param_value_bytes(msg)
            value = float_bytes_as_int32(raw) if d.is_int else struct.unpack("<f", raw)[0]
            result = params.set(d.name, value, persist=False)
            if not result.ok:
                self._refuse(result.reason)
        for link in links:
            link.send(self.param_value(link.encoder, index))

    def _refuse(self, reason: str) -> None:
        self.refused_sets += 1
        self._events.emit(WARNING, reason, "refusal")
