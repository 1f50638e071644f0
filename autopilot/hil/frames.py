"""Fast MAVLink 2 framing of the HIL hot path: HIL_SENSOR / HIL_GPS / HIL_STATE_QUATERNION in,
HIL_ACTUATOR_CONTROLS out, with a direct struct unpack / pack after (or with) the CRC.

pymavlink's generic parser costs tens of microseconds per message in pure Python; the lockstep
loop decodes one HIL_SENSOR and packs one HIL_ACTUATOR_CONTROLS per 4 ms of simulated time, so
at 10x real time that alone is a large share of the autopilot's budget. Here a datagram holding
exactly one well-formed, unsigned MAVLink 2 frame of one of the three messages is checked
(length, message id, CRC with the message's CRC_EXTRA, via pymavlink's C CRC) and unpacked in
one call; anything else (v1 frames, signed frames, several frames, unknown ids, a bad CRC) is
left to pymavlink, which counts and reports it as before. Wire layouts, CRC extras and the
frame checks are contract/mavlink_framing.py's, shared with the simulator.

    frame = SensorFrame()                     # reused: one per link
    if decode_hil_sensor(datagram, frame): ...    # True: frame holds the message
    n = packer.pack_into(...)                 # see ActuatorPacker
"""
from __future__ import annotations

import numpy as np

from contract.mavlink_framing import (CHECKSUM_LEN, CRC_EXTRA_BYTES, HEADER_LEN, HIL_ACTUATOR_WIRE, HIL_GPS_WIRE,
                                 HIL_SENSOR_WIRE, HIL_STATE_WIRE, ID_HIL_ACTUATOR_CONTROLS, ID_HIL_GPS,
                                 ID_HIL_SENSOR, ID_HIL_STATE_QUATERNION, V2_MARKER, crc16, crc_ok,
                                 frame_message_id, full_payload)

__all__ = ["ActuatorPacker", "GpsFields", "SensorFrame", "StateFields", "decode_hil_gps", "decode_hil_sensor",
           "decode_hil_state_quaternion", "frame_message_id"]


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
    if frame_message_id(data) != ID_HIL_SENSOR or not crc_ok(data, CRC_EXTRA_BYTES[ID_HIL_SENSOR]):
        return False
    (out.time_usec, ax, ay, az, gx, gy, gz, mx, my, mz, out.abs_pressure_hpa, out.diff_pressure_hpa,
     out.pressure_alt_m, out.temperature_c, out.fields_updated, out.sensor_id) = \
        HIL_SENSOR_WIRE.unpack(full_payload(data, HIL_SENSOR_WIRE))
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
    if frame_message_id(data) != ID_HIL_GPS or not crc_ok(data, CRC_EXTRA_BYTES[ID_HIL_GPS]):
        return None
    return GpsFields(HIL_GPS_WIRE.unpack(full_payload(data, HIL_GPS_WIRE)))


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
            or not crc_ok(data, CRC_EXTRA_BYTES[ID_HIL_STATE_QUATERNION]):
        return None
    return StateFields(HIL_STATE_WIRE.unpack(full_payload(data, HIL_STATE_WIRE)))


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
        self._extra = CRC_EXTRA_BYTES[ID_HIL_ACTUATOR_CONTROLS]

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
        crc = crc16(view[1:end], self._extra)
        buf[end] = crc & 0xFF
        buf[end + 1] = crc >> 8
        return view[:end + CHECKSUM_LEN]
