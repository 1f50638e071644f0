"""Datagram -> MAVLink messages, robust to garbage and truncated frames.

Each UDP datagram is decoded on its own (a frame never spans datagrams), with pymavlink's
stateless MAVLink.decode() on exactly one candidate frame at a time, so a broken datagram
cannot leave half a frame in a parser buffer to spoil the next one. Bytes before a start
marker, truncated frames, bad CRCs and unknown message ids are counted, never raised.
"""
from __future__ import annotations

from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from contract.mavlink_framing import IFLAG_SIGNED as _IFLAG_SIGNED
from contract.mavlink_framing import V2_MARKER as STX_V2
from contract.mavlink_framing import frame_length

MAX_DECODE_ATTEMPTS = 32   # per datagram: bounds the work a garbage datagram can cost


@dataclass
class RxCounters:
    frames: int = 0              # decoded messages
    garbage_bytes: int = 0       # bytes outside any frame
    truncated_frames: int = 0    # a start marker whose frame runs past the datagram end
    bad_frames: int = 0          # CRC, length or flag errors
    unknown_messages: int = 0    # valid frame, message id not in the dialect

    def as_dict(self) -> dict[str, int]:
        return dict(self.__dict__)


def _next_start(data: bytes, start: int) -> int:
    a = data.find(b"\xfd", start)
    b = data.find(b"\xfe", start)
    if a < 0:
        return b
    if b < 0:
        return a
    return a if a < b else b


def decode_datagram(decoder: mavlink.MAVLink, data: bytes, counters: RxCounters) -> list:
    """All valid messages in one datagram, in order; problems go to `counters`."""
    out: list = []
    n = len(data)
    i = 0
    attempts = 0
    while i < n:
        j = _next_start(data, i)
        if j < 0:
            counters.garbage_bytes += n - i
            break
        counters.garbage_bytes += j - i
        length = frame_length(data, j)
        if length is None or j + length > n:
            counters.truncated_frames += 1
            i = j + 1
            continue
        attempts += 1
        if attempts > MAX_DECODE_ATTEMPTS:
            counters.garbage_bytes += n - j
            break
        try:
            msg = decoder.decode(bytearray(data[j:j + length]))
        except Exception:  # pymavlink raises MAVError (and struct errors) on bad frames
            counters.bad_frames += 1
            i = j + 1
            continue
        if data[j] == STX_V2 and data[j + 2] & ~_IFLAG_SIGNED:
            counters.bad_frames += 1     # incompatibility flags we do not understand
            i = j + length
            continue
        if isinstance(msg, mavlink.MAVLink_unknown):
            counters.unknown_messages += 1
        else:
            counters.frames += 1
            out.append(msg)
        i = j + length
    return out
