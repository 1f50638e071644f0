"""Fast MAVLink 2 framing of the HIL hot path: HIL_SENSOR / HIL_GPS / HIL_STATE_QUATERNION in,
HIL_ACTUATOR_CONTROLS out, with a direct struct unpack / pack after (or with) the CRC.

pymavlink's generic parser costs tens of microseconds per message in pure Python; the lockstep
loop decodes one HIL_SENSOR and packs one HIL_ACTUATOR_CONTROLS per 4 ms of simulated time, so
at 10x real time that alone is a large share of the autopilot's budget. Here a datagram holding
exactly one well-formed, unsigned MAVLink 2 frame of one of the three messages is checked
(length, message id, CRC with the message's CRC_EXTRA, via pymavlink's C CRC) and unpacked in
one call; anything else (v1 frames, signed frames, several frames, unknown ids, a bad CRC) is
left to pymavlink, which counts and reports it as before. Wire layouts are MAVLink common.xml's
(fields sorted by size, MAVLink 2 trailing-zero truncation of the payload); the unit test checks
every layout against pymavlink's own.

    frame = SensorFrame()                     # reused: one per link
    if decode_hil_sensor(datagram, frame): ...    # True: frame holds the message
    n = packer.pack_into(...)                 # see ActuatorPacker
"""
from __future__ import annotations

import struct

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

V2_MARKER = 0xFD
HEADER_LEN = 10                 # marker, len, incompat, compat, seq, sysid, compid, msgid (3)
CHECKSUM_LEN = 2
ID_HIL_SENSOR = 107             # MAVLink common.xml message ids
ID_HIL_GPS = 113
ID_HIL_STATE_QUATERNION = 115
ID_HIL_ACTUATOR_CONTROLS = 93
CRC_EXTRA = {ID_HIL_SENSOR: 108, ID_HIL_GPS: 124, ID_HIL_STATE_QUATERNION: 4,
             ID_HIL_ACTUATOR_CONTROLS: 47}          # MAVLink common.xml CRC_EXTRA seeds
# wire order (size-sorted fields, extensions last):
HIL_SENSOR_WIRE = struct.Struct("<Q13fIB")          # time_usec, x/y/zacc, x/y/zgyro, x/y/zmag,
                                                    # abs_pressure, diff_pressure, pressure_alt,
                                                    # temperature, fields_updated, id
HIL_GPS_WIRE = struct.Struct("<QiiiHHHhhhHBBBH")    # time_usec, lat, lon, alt, eph, epv, vel, vn,
                                                    # ve, vd, cog, fix_type, satellites, id, yaw
HIL_STATE_WIRE = struct.Struct("<Q4f3f3i3h2H3h")    # time_usec, q[4], roll/pitch/yawspeed, lat, lon,
                                                    # alt, vx, vy, vz, ind/true_airspeed, x/y/zacc
HIL_ACTUATOR_WIRE = struct.Struct("<QQ16fB")        # time_usec, flags, controls[16], mode

_crc = mavlink.mcrf4xx            # pymavlink's C CRC-16/MCRF4XX (its fastcrc dependency)


def _crc_ok(data: bytes, size: int, crc_extra: bytes) -> bool:
    view = memoryview(data)
    crc = _crc(crc_extra, _crc(view[1:size - CHECKSUM_LEN], 0xFFFF))
    return crc == data[size - 2] | (data[size - 1] << 8)


def frame_message_id(data: bytes) -> int:
    """The message id of `data` if it is exactly one unsigned MAVLink 2 frame, else -1."""
    size = len(data)
    if size < HEADER_LEN + CHECKSUM_LEN or data[0] != V2_MARKER or data[2] != 0 \
            or size != data[1] + HEADER_LEN + CHECKSUM_LEN:
        return -1
    return data[7] | (data[8] << 8) | (data[9] << 16)


def _payload(data: bytes, wire: struct.Struct) -> bytes | memoryview:
    """The payload, zero-extended to the full layout (MAVLink 2 trims trailing zero bytes)."""
    n = data[1]
    if n >= wire.size:
        return memoryview(data)[HEADER_LEN:HEADER_LEN + wire.size]
    return bytes(data[HEADER_LEN:HEADER_LEN + n]) + bytes(wire.size - n)


_EXTRA_BYTES = {k: bytes([v]) for k, v in CRC_EXTRA.items()}


class SensorFrame:
    """One HIL_SENSOR in the message's own units (m/s^2, rad/s, gauss, hPa, degC); reused."""

    __slots__ = ("time_usec", "accel_frd", "gyro_frd", "mag_frd", "abs_pressure_hpa", "diff_pressure_hpa",
                 "pressure_alt_m", "temperature_c", "fields_updated", "sensor_id")

    def __init__(self) -> None:
        self.time_usec = 0
        self.accel_frd = np.zeros(3)
        self.gyro_frd = np.zeros(3)
        self.mag_frd = np.zeros(3)
        self.abs_pressure_hpa = 0.0
        self.diff_pressure_hpa = 0.0
        self.pressure_alt_m = 0.0
        self.temperature_c = 0.0
        self.fields_updated = 0
        self.sensor_id = 0

    def fill_from_message(self, msg) -> None:
        """From a pymavlink HIL_SENSOR (the generic path)."""
        self.time_usec = int(msg.time_usec)
        a, g, m = self.accel_frd, self.gyro_frd, self.mag_frd
        a[0], a[1], a[2] = msg.xacc, msg.yacc, msg.zacc
        g[0], g[1], g[2] = msg.xgyro, msg.ygyro, msg.zgyro
        m[0], m[1], m[2] = msg.xmag, msg.ymag, msg.zmag
        self.abs_pressure_hpa = msg.abs_pressure
        self.diff_pressure_hpa = msg.diff_pressure
        self.pressure_alt_m = msg.pressure_alt
        self.temperature_c = msg.temperature
        self.fields_updated = int(msg.fields_updated)
        self.sensor_id = int(getattr(msg, "id", 0))


def decode_hil_sensor(data: bytes, out: SensorFrame) -> bool:
    """Fill `out` from a datagram that is one valid HIL_SENSOR frame; False (out untouched) otherwise."""
    if frame_message_id(data) != ID_HIL_SENSOR or not _crc_ok(data, len(data), _EXTRA_BYTES[ID_HIL_SENSOR]):
        return False
    (out.time_usec, ax, ay, az, gx, gy, gz, mx, my, mz, out.abs_pressure_hpa, out.diff_pressure_hpa,
     out.pressure_alt_m, out.temperature_c, out.fields_updated, out.sensor_id) = \
        HIL_SENSOR_WIRE.unpack(_payload(data, HIL_SENSOR_WIRE))
    a, g, m = out.accel_frd, out.gyro_frd, out.mag_frd
    a[0], a[1], a[2] = ax, ay, az
    g[0], g[1], g[2] = gx, gy, gz
    m[0], m[1], m[2] = mx, my, mz
    return True


class GpsFields:
    """One HIL_GPS in the message's own units (degE7, mm, cm, cm/s), attribute names as pymavlink's."""

    __slots__ = ("time_usec", "lat", "lon", "alt", "eph", "epv", "vel", "vn", "ve", "vd", "cog", "fix_type",
                 "satellites_visible", "id", "yaw")

    def __init__(self, values) -> None:
        (self.time_usec, self.lat, self.lon, self.alt, self.eph, self.epv, self.vel, self.vn, self.ve, self.vd,
         self.cog, self.fix_type, self.satellites_visible, self.id, self.yaw) = values


def decode_hil_gps(data: bytes) -> GpsFields | None:
    if frame_message_id(data) != ID_HIL_GPS or not _crc_ok(data, len(data), _EXTRA_BYTES[ID_HIL_GPS]):
        return None
    return GpsFields(HIL_GPS_WIRE.unpack(_payload(data, HIL_GPS_WIRE)))


class StateFields:
    """One HIL_STATE_QUATERNION in the message's own units, attribute names as pymavlink's."""

    __slots__ = ("time_usec", "attitude_quaternion", "rollspeed", "pitchspeed", "yawspeed", "lat", "lon", "alt",
                 "vx", "vy", "vz", "ind_airspeed", "true_airspeed", "xacc", "yacc", "zacc")

    def __init__(self, v) -> None:
        self.time_usec = v[0]
        self.attitude_quaternion = v[1:5]
        (self.rollspeed, self.pitchspeed, self.yawspeed, self.lat, self.lon, self.alt, self.vx, self.vy, self.vz,
         self.ind_airspeed, self.true_airspeed, self.xacc, self.yacc, self.zacc) = v[5:]


def decode_hil_state_quaternion(data: bytes) -> StateFields | None:
    if frame_message_id(data) != ID_HIL_STATE_QUATERNION \
            or not _crc_ok(data, len(data), _EXTRA_BYTES[ID_HIL_STATE_QUATERNION]):
        return None
    return StateFields(HIL_STATE_WIRE.unpack(_payload(data, HIL_STATE_WIRE)))


class ActuatorPacker:
    """HIL_ACTUATOR_CONTROLS frames packed into one reused buffer (MAVLink 2, trailing zeros of the
    payload trimmed as the protocol requires, byte-identical to pymavlink's). `seq_source` is the
    pymavlink MAVLink object whose sequence numbers the other messages of the link use."""

    def __init__(self, seq_source, system_id: int, component_id: int) -> None:
        self._seq_source = seq_source
        self._buf = bytearray(HEADER_LEN + HIL_ACTUATOR_WIRE.size + CHECKSUM_LEN)
        buf = self._buf
        buf[0] = V2_MARKER
        buf[2] = 0                  # incompat flags: unsigned
        buf[3] = 0                  # compat flags
        buf[5] = system_id
        buf[6] = component_id
        buf[7], buf[8], buf[9] = ID_HIL_ACTUATOR_CONTROLS, 0, 0
        self._extra = _EXTRA_BYTES[ID_HIL_ACTUATOR_CONTROLS]

    def pack(self, time_usec: int, controls16, mode: int, flags: int) -> memoryview:
        """The frame, a view of the internal buffer valid until the next pack()."""
        buf = self._buf
        c = controls16
        HIL_ACTUATOR_WIRE.pack_into(buf, HEADER_LEN, time_usec, flags, c[0], c[1], c[2], c[3], c[4], c[5], c[6],
                                    c[7], c[8], c[9], c[10], c[11], c[12], c[13], c[14], c[15], mode)
        end = HEADER_LEN + HIL_ACTUATOR_WIRE.size
        while end > HEADER_LEN + 1 and buf[end - 1] == 0:    # MAVLink 2 payload truncation
            end -= 1
        length = end - HEADER_LEN
        buf[1] = length
        src = self._seq_source
        buf[4] = src.seq
        src.seq = (src.seq + 1) % 256
        view = memoryview(buf)
        crc = _crc(self._extra, _crc(view[1:end], 0xFFFF))
        buf[end] = crc & 0xFF
        buf[end + 1] = crc >> 8
        return view[:end + CHECKSUM_LEN]
