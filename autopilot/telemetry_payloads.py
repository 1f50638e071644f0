"""JSON payloads of the autopilot's Zenoh keys (autopilot/keys.py; docs/telemetry.md lists every field).

UTF-8 JSON objects, SI units, frames in the field names. Every payload carries `seq` (0, 1, 2 ...
per key, so a recorder counts what it missed) and `time_usec`, the vehicle's flight time in
microseconds (equal to sim time with one simulator; see autopilot/clock.py). A value that is not
set (an axis not under position control) is JSON null. The estimate keeps the NaN spelling of
json.dumps for a value not yet known (lat/lon before the origin is set), as before.
"""
from __future__ import annotations

import json
import math
from dataclasses import fields

from autopilot.estimator.estimate import EstimatorFlags

SEVERITY_NAMES = ("emergency", "alert", "critical", "error", "warning", "notice", "info", "debug")  # MAV_SEVERITY 0..7


def _compact(payload: dict) -> bytes:
    return json.dumps(payload, separators=(",", ":"), allow_nan=True).encode()


def _finite_or_none(values) -> list:
    """Floats as a list, NaN or infinite values as None (JSON null)."""
    return [float(v) if math.isfinite(v) else None for v in values]


def _float_or_none(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def encode_status(seq: int, status, battery=None) -> bytes:
    """The `autopilot/{i}/status` payload from a commander VehicleStatus and the Battery model."""
    home = status.home
    payload = {
        "seq": seq,
        "time_usec": status.time_usec,
        "armed": status.armed,
        "mode": status.mode_name,
        "main_mode": status.main_mode,
        "sub_mode": status.sub_mode,
        "landed_state": status.landed_state,
        "landed_state_name": status.landed_state_name,
        "nav_phase": status.nav_phase,
        "checks": [{"name": c.name, "ok": c.ok, "message": c.message} for c in status.checks],
        "checks_ok": status.checks_ok,
        "failsafe": status.failsafe,
        "gcs_link_lost": status.gcs_link_lost,
        "home": None if home is None else {
            "lat_deg": home.lat_deg, "lon_deg": home.lon_deg, "alt_m": home.alt_m,
            "pos_ned_m": list(home.pos_ned_m)},
        "battery": None if battery is None or not battery.connected else {
            "voltage_v": _float_or_none(battery.voltage_v), "current_a": _float_or_none(battery.current_a),
            "remaining": _float_or_none(battery.remaining), "consumed_mah": _float_or_none(battery.consumed_mah),
            "charge_state": int(battery.charge_state), "time_remaining_s": _float_or_none(battery.time_remaining_s)},
    }
    return _compact(payload)


_FLAG_NAMES = tuple(f.name for f in fields(EstimatorFlags))
# The estimate payload at 50 Hz is formatted directly (json.dumps of the dict costs ~25 us a call
# in the loop): the same JSON json.dumps writes for these types; a value that is not finite (NaN
# lat/lon before the origin is set) takes the json.dumps path, which writes NaN / Infinity.
_ESTIMATE_FORMAT = (
    '{"seq":%d,"time_usec":%d,"pos_ned_m":[%r,%r,%r],"vel_ned_m_s":[%r,%r,%r],"q_wxyz":[%r,%r,%r,%r],'
    '"omega_frd_rad_s":[%r,%r,%r],"yaw_rad":%r,"lat_deg":%r,"lon_deg":%r,"alt_m":%r,"flags":{'
    + ",".join(f'"{name}":%s' for name in _FLAG_NAMES) + "}}")


def encode_estimate(seq: int, est) -> bytes:
    """The `autopilot/{i}/estimate` payload from a FlightCore Estimate or its live view (core.state)."""
    flags = est.flags
    floats = (*est.pos_ned_m.tolist(), *est.vel_ned_m_s.tolist(), *est.q_ned_frd.tolist(),
              *est.omega_frd_rad_s.tolist(), float(est.yaw_rad), float(est.lat_deg), float(est.lon_deg),
              float(est.alt_m))
    if math.isfinite(math.fsum(floats)):
        return (_ESTIMATE_FORMAT % ((int(seq), int(est.t_us)) + floats + tuple(
            "true" if getattr(flags, name) else "false" for name in _FLAG_NAMES))).encode()
    payload = {"seq": int(seq), "time_usec": int(est.t_us), "pos_ned_m": list(floats[0:3]),
               "vel_ned_m_s": list(floats[3:6]), "q_wxyz": list(floats[6:10]), "omega_frd_rad_s": list(floats[10:13]),
               "yaw_rad": floats[13], "lat_deg": floats[14], "lon_deg": floats[15], "alt_m": floats[16],
               "flags": {name: bool(getattr(flags, name)) for name in _FLAG_NAMES}}
    return json.dumps(payload, separators=(",", ":"), allow_nan=True).encode()


def encode_setpoint(seq: int, t_us: int, setpoint, out) -> bytes:
    """The `autopilot/{i}/setpoint` payload from the Setpoint the commander flies (its position:
    NaN on an axis under velocity control, sent as null) and FlightCore.outputs (control/outputs.py)."""
    return _compact({
        "seq": int(seq), "time_usec": int(t_us), "control_mode": out.mode,
        "pos_sp_ned_m": _finite_or_none(setpoint.pos_ned_m),
        "vel_sp_ned_m_s": _finite_or_none(out.vel_sp_ned_m_s),
        "accel_sp_ned_m_s2": _finite_or_none(out.accel_sp_ned_m_s2),
        "yaw_sp_rad": _float_or_none(out.yaw_sp_rad),
        "q_sp_wxyz": _finite_or_none(out.q_sp_ned_frd),
        "euler_sp_rad": _finite_or_none((out.roll_sp_rad, out.pitch_sp_rad, out.yaw_sp_rad)),
        "rate_sp_frd_rad_s": _finite_or_none(out.rate_sp_frd_rad_s),
        "thrust_sp_n": _float_or_none(out.thrust_sp_n),
        "collective_thrust": _float_or_none(out.collective_thrust),
    })


def encode_actuators(seq: int, t_us: int, armed: bool, controls, out) -> bytes:
    """The `autopilot/{i}/actuators` payload: the 16 HIL_ACTUATOR_CONTROLS values as sent and the
    allocation behind them (FlightCore.outputs)."""
    return _compact({
        "seq": int(seq), "time_usec": int(t_us), "armed": bool(armed),
        "controls": _finite_or_none(controls),
        "motor_u": _finite_or_none(out.motor_u), "servo_u": _finite_or_none(out.servo_u),
        "torque_sp_frd_nm": _finite_or_none(out.torque_sp_frd_nm),
        "torque_achieved_frd_nm": _finite_or_none(out.torque_achieved_frd_nm),
        "thrust_sp_n": _float_or_none(out.thrust_sp_n),
        "thrust_achieved_n": _float_or_none(out.thrust_achieved_n),
        "saturated": {"roll_pitch": bool(out.saturated_roll_pitch), "yaw": bool(out.saturated_yaw),
                      "thrust": bool(out.saturated_thrust)},
    })


def encode_event(seq: int, t_us: int, event) -> bytes:
    """The `autopilot/{i}/events` payload from an events.Event."""
    return _compact({
        "seq": int(seq), "time_usec": int(t_us), "event_seq": int(event.seq),
        "severity": int(event.severity), "severity_name": SEVERITY_NAMES[event.severity],
        "kind": event.kind, "text": event.text,
    })
