"""The records of a MAVLink telemetry log (.tlog): 8-byte big-endian epoch microseconds, then
one raw MAVLink 1 or 2 frame, repeated, no file header.

Frames are decoded by pymavlink (its ardupilotmega dialect, a superset of common.xml, the one
mavutil reads logs with). The walk over the records is done here rather than by mavutil's log
reader because that one loses its alignment after a few stray bytes (7 bytes inserted after
the 10th of 600 records cost it 200 records, misread as frames of unknown message ids, in a
test), where a walk that resumes at the next "8 bytes + start marker + frame with a good CRC"
loses only the stray bytes.
"""

from __future__ import annotations

from contract.mavlink_framing import IFLAG_SIGNED, frame_length
from contract.mavlink_framing import V1_MARKER as STX_V1
from contract.mavlink_framing import V2_MARKER as STX_V2

RECORD_TIMESTAMP_BYTES = 8            # each record's epoch microseconds (uint64 big-endian)
STX_BYTES = (STX_V1, STX_V2)


def _next_candidate(data: bytes, after: int) -> int:
    """The first record start > after whose frame byte is a start marker; len(data) if none."""
    hits = [k for k in (data.find(b"\xfd", after + RECORD_TIMESTAMP_BYTES + 1),
                        data.find(b"\xfe", after + RECORD_TIMESTAMP_BYTES + 1)) if k >= 0]
    return min(hits) - RECORD_TIMESTAMP_BYTES if hits else len(data)


def _decode_record(decoder, data: bytes, offset: int):
    """(message, record length) of the record at offset, or (None, 0): a start marker after
    the 8 timestamp bytes, a whole frame, no incompatibility flag but signing, a good CRC (not
    checkable for an unknown message id: MAVLink_unknown)."""
    j = offset + RECORD_TIMESTAMP_BYTES
    if j >= len(data) or data[j] not in STX_BYTES:
        return None, 0
    length = frame_length(data, j)
    if length is None or j + length > len(data):
        return None, 0
    if data[j] == STX_V2 and data[j + 2] & ~IFLAG_SIGNED:
        return None, 0
    try:
        msg = decoder.decode(bytearray(data[j:j + length]))
    except Exception:     # pymavlink raises MAVError (and struct errors) on bad frames
        return None, 0
    return msg, RECORD_TIMESTAMP_BYTES + length


def tlog_messages(data: bytes):
    """(record offset, record length, message) of each record that decodes. A frame of an
    unknown message id counts only when the end of the file or a known record follows it.
    After a bad record the walk resumes at the next 8 bytes + start marker whose frame
    decodes."""
    from pymavlink.dialects.v20 import ardupilotmega as dialect   # common.xml and more

    decoder = dialect.MAVLink(None)
    offset, n = 0, len(data)
    while offset + RECORD_TIMESTAMP_BYTES < n:
        msg, length = _decode_record(decoder, data, offset)
        if isinstance(msg, dialect.MAVLink_unknown) and offset + length < n:
            following, _ = _decode_record(decoder, data, offset + length)
            if following is None or isinstance(following, dialect.MAVLink_unknown):
                msg = None
        if msg is None:
            offset = _next_candidate(data, offset)
            continue
        yield offset, length, msg
        offset += length
