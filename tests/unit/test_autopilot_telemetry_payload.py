"""The `autopilot/{i}/estimate` payload, formatted directly for speed, is the JSON json.dumps would
write: same fields, same values (NaN before the origin is set), for the snapshot and the live view."""
from __future__ import annotations

import json
import math
from dataclasses import fields

import numpy as np

from autopilot.airframe import load_autopilot_airframe
from autopilot.flight_core import FlightCore
from autopilot.telemetry_payloads import encode_estimate

G = 9.80665


def _reference(seq: int, est) -> dict:
    flags = est.flags
    return json.loads(json.dumps({
        "seq": seq, "time_usec": int(est.t_us), "pos_ned_m": [float(x) for x in est.pos_ned_m],
        "vel_ned_m_s": [float(x) for x in est.vel_ned_m_s], "q_wxyz": [float(x) for x in est.q_ned_frd],
        "omega_frd_rad_s": [float(x) for x in est.omega_frd_rad_s], "yaw_rad": float(est.yaw_rad),
        "lat_deg": float(est.lat_deg), "lon_deg": float(est.lon_deg), "alt_m": float(est.alt_m),
        "flags": {f.name: bool(getattr(flags, f.name)) for f in fields(flags)}}, allow_nan=True))


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return type(a) is type(b) and a == b


def test_estimate_payload_equals_the_json_reference_before_and_after_the_origin():
    core = FlightCore(load_autopilot_airframe("quad_x"), {})
    accel, gyro, mag = np.array([0.3, -0.2, -G]), np.array([0.01, -0.02, 0.003]), np.array([0.21, 0.01, 0.43])
    t = 0
    checked_nan = checked_fix = False
    for k in range(3500):
        t += 4000
        core.on_sensor(t, accel, gyro, mag, 955.0, 15.0, 0x1BFF)
        if t % 100_000 == 0:
            core.on_gps(t, 47.397742, 8.545594, 488.0, (0.1, -0.2, 0.0), 0.9, 1.78, 3, 10)
        if k % 250 == 17:
            for est in (core.state, core.estimate):
                got = json.loads(encode_estimate(k, est))
                want = _reference(k, est)
                assert _same(got, want), (got, want)
            checked_nan |= math.isnan(got["lat_deg"])
            checked_fix |= math.isfinite(got["lat_deg"]) and got["flags"]["position_ok"]
    assert checked_nan and checked_fix, (checked_nan, checked_fix)
