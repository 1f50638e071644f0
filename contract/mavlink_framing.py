"""MAVLink framing every side shares: the frame layouts of MAVLink 1 and 2 and the length of a
frame from its header, the HIL messages' wire layouts and CRC extras, the CRC itself, and the
checks of a frame before a direct unpack.

Each end packs and unpacks its hot-path messages with these precompiled structs instead of
pymavlink's generic codec (a few microseconds instead of tens); anything that fails a check here
goes through pymavlink, which counts it. Wire layouts are MAVLink common.xml's (fields sorted by
size, extensions last, trailing zero bytes of the payload trimmed); tests/unit/test_hil_frames.py
checks every layout and CRC extra against pymavlink's own.
"""
from __future__ import annotations

import struct

from pymavlink.dialects.v20 import common as mavlink

V1_MARKER = 0xFE                # MAVLink 1 start byte
V2_MARKER = 0xFD                # MAVLink 2 start byte
V1_HEADER_LEN = 6               # marker, len, seq, sysid, compid, msgid
HEADER_LEN = 10                 # MAVLink 2: marker, len, incompat, compat, seq, sysid, compid, msgid (3)
CHECKSUM_LEN = 2
SIGNATURE_LEN = 13              # MAVLink 2 signature: link id, 6-byte timestamp, 6-byte signature
IFLAG_SIGNED = 0x01             # MAVLink 2 incompat_flags: the only flag defined (signing)
FRAME_OVERHEAD = HEADER_LEN + CHECKSUM_LEN   # an unsigned MAVLink 2 frame is this plus its payload
SYSTEM_ID_OFFSET = {V1_MARKER: 3, V2_MARKER: 5}   # byte of the sender's system id in each header

ID_HIL_ACTUATOR_CONTROLS = 93   # MAVLink common.xml message ids
ID_HIL_SENSOR = 107
ID_HIL_GPS = 113
ID_HIL_STATE_QUATERNION = 115
ID_PROTOCOL_VERSION = 300
CRC_EXTRA = {ID_HIL_SENSOR: 108, ID_HIL_GPS: 124, ID_HIL_STATE_QUATERNION: 4,
             ID_HIL_ACTUATOR_CONTROLS: 47, ID_PROTOCOL_VERSION: 217}   # common.xml CRC_EXTRA seeds
CRC_EXTRA_BYTES = {k: bytes([v]) for k, v in CRC_EXTRA.items()}

# wire order (size-sorted fields, extensions last):
HIL_SENSOR_WIRE = struct.Struct("<Q13fIB")          # time_usec, x/y/zacc, x/y/zgyro, x/y/zmag,
                                                    # abs_pressure, diff_pressure, pressure_alt,
                                                    # temperature, fields_updated, id
HIL_GPS_WIRE = struct.Struct("<QiiiHHHhhhHBBBH")    # time_usec, lat, lon, alt, eph, epv, vel, vn,
                                                    # ve, vd, cog, fix_type, satellites, id, yaw
HIL_STATE_WIRE = struct.Struct("<Q4f3f3i3h2H3h")    # time_usec, q[4], roll/pitch/yawspeed, lat, lon,
                                                    # alt, vx, vy, vz, ind/true_airspeed, x/y/zacc
HIL_ACTUATOR_WIRE = struct.Struct("<QQ16fB")        # time_usec, flags, controls[16], mode

_mcrf4xx = getattr(mavlink, "mcrf4xx", None)   # pymavlink's C CRC (its fastcrc dependency)


def crc16(data, crc_extra: bytes) -> int:
    """MAVLink's CRC-16/MCRF4XX over `data` (header after the start byte, then the payload)
    followed by the message's CRC extra byte."""
    if _mcrf4xx is not None:
        return _mcrf4xx(crc_extra, _mcrf4xx(data, 0xFFFF))
    crc = mavlink.x25crc(bytes(data))
    crc.accumulate(crc_extra)
    return crc.crc


def pack_frame(seq: int, system_id: int, component_id: int, message_id: int, payload: bytes,
               crc_extra: bytes) -> bytes:
    """One unsigned MAVLink 2 frame of an already packed payload, its trailing zero bytes trimmed
    (at least one byte kept), byte for byte as pymavlink frames it."""
    payload = payload.rstrip(b"\0") or b"\0"
    body = bytes((len(payload), 0, 0, seq & 0xFF, system_id, component_id)) \
        + message_id.to_bytes(3, "little") + payload
    return bytes((V2_MARKER,)) + body + struct.pack("<H", crc16(body, crc_extra))


def frame_length(data, j: int) -> int | None:
    """Total length (header, payload, checksum, signature) of the MAVLink 1 or 2 frame whose
    start marker is data[j]; None if even the bytes that give the length are cut off."""
    if data[j] == V2_MARKER:
        if j + 3 > len(data):
            return None
        signature = SIGNATURE_LEN if data[j + 2] & IFLAG_SIGNED else 0
        return HEADER_LEN + data[j + 1] + CHECKSUM_LEN + signature
    if j + 2 > len(data):
        return None
    return V1_HEADER_LEN + data[j + 1] + CHECKSUM_LEN


def frame_message_id(data) -> int:
    """The message id of `data` if it is exactly one unsigned MAVLink 2 frame, else -1."""
    size = len(data)
    if size < FRAME_OVERHEAD or data[0] != V2_MARKER or data[2] != 0 or size != data[1] + FRAME_OVERHEAD:
        return -1
    return data[7] | (data[8] << 8) | (data[9] << 16)


def crc_ok(data, crc_extra: bytes) -> bool:
    """True if the checksum at the end of the one frame `data` matches its header and payload."""
    size = len(data)
    return crc16(memoryview(data)[1:size - CHECKSUM_LEN], crc_extra) == data[size - 2] | (data[size - 1] << 8)


def full_payload(data, wire: struct.Struct):
    """The frame's payload zero-extended to the full layout (MAVLink 2 trims trailing zeros)."""
    n = data[1]
    if n >= wire.size:
        return memoryview(data)[HEADER_LEN:HEADER_LEN + wire.size]
    return bytes(data[HEADER_LEN:HEADER_LEN + n]) + bytes(wire.size - n)
