"""MAVLink FTP, which this autopilot does not implement: every request gets a NAK at once.

Ground stations try FTP first for some transfers (MAVProxy fetches parameters over FTP) and
fall back to the ordinary protocol on failure; an immediate NAK with ERR_UNKNOWN_COMMAND saves
them a timeout. Payload layout (MAVLink FTP spec): uint16 seq_number, uint8 session, opcode,
size, req_opcode, burst_complete, padding, uint32 offset, data[239].
"""
from __future__ import annotations

import struct

OPCODE_NAK = 129            # MAVLink FTP response NAK
ERR_UNKNOWN_COMMAND = 7     # MAVLink FTP error: unknown command / opcode
_HEADER = struct.Struct("<HBBBBBBI")


def nak_payload(request_payload) -> list[int] | None:
    """The 251-byte NAK answering a request, or None if the request is too short to answer."""
    raw = bytes(request_payload)
    if len(raw) < _HEADER.size:
        return None
    seq, session, opcode, _size, _req, _burst, _pad, _offset = _HEADER.unpack_from(raw)
    header = _HEADER.pack((seq + 1) & 0xFFFF, session, OPCODE_NAK, 1, opcode, 0, 0, 0)
    payload = header + bytes([ERR_UNKNOWN_COMMAND])
    return list(payload + bytes(251 - len(payload)))
