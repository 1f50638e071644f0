"""The `sitl/{i}/truth` payload encoder: the same JSON as json.dumps, NaN kept as NaN."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sitl.dynamics.vehicle import Truth
from sitl.telemetry import encode_truth

FIELDS = ("seq", "time_usec", "pos_ned_m", "vel_ned_m_s", "q_wxyz", "omega_frd_rad_s",
          "specific_force_frd_m_s2", "lat_deg", "lon_deg", "alt_m", "rotor_rad_s", "servo_rad",
          "wind_ned_m_s", "on_ground", "armed")  # docs/telemetry.md, in this order


def random_truth(rng, n_rotors: int, n_servos: int) -> Truth:
    v = lambda n: rng.standard_normal(n) * 10.0 ** rng.integers(-8, 4)  # noqa: E731
    return Truth(pos_ned_m=v(3), vel_ned_m_s=v(3), q_ned_frd=v(4), omega_frd_rad_s=v(3),
                 specific_force_frd_m_s2=v(3), rotor_w_rad_s=np.abs(v(n_rotors)),
                 servo_angle_rad=v(n_servos), on_ground=bool(rng.integers(2)),
                 mean_specific_force_frd_m_s2=v(3), mean_omega_frd_rad_s=v(3))


def reference(seq, t_us, truth, geodetic, armed, wind) -> bytes:
    values = (seq, t_us, truth.pos_ned_m.tolist(), truth.vel_ned_m_s.tolist(),
              truth.q_ned_frd.tolist(), truth.omega_frd_rad_s.tolist(),
              truth.specific_force_frd_m_s2.tolist(), *geodetic, truth.rotor_w_rad_s.tolist(),
              truth.servo_angle_rad.tolist(), wind.tolist(), truth.on_ground, armed)
    return json.dumps(dict(zip(FIELDS, values)), separators=(",", ":"), allow_nan=True).encode()


@pytest.mark.parametrize("n_rotors, n_servos", [(4, 0), (3, 1), (6, 0)])
def test_payload_is_json_dumps_text(n_rotors, n_servos):
    rng = np.random.default_rng(n_rotors * 10 + n_servos)
    for k in range(200):
        truth = random_truth(rng, n_rotors, n_servos)
        geodetic = (47.397742 + rng.standard_normal() * 1e-4, 8.545594 - 1e-5 * k, 488.0 + k * 0.1)
        wind = rng.standard_normal(3)
        ours = encode_truth(k, 4000 * (k + 1), truth, geodetic, bool(k % 2), wind)
        expected = reference(k, 4000 * (k + 1), truth, geodetic, bool(k % 2), wind)
        assert ours == expected, f"sample {k}:\n ours     {ours!r}\n json     {expected!r}"
    decoded = json.loads(ours)
    assert list(decoded) == list(FIELDS) and len(decoded["rotor_rad_s"]) == n_rotors


def test_non_finite_values_are_written_as_json_does():
    rng = np.random.default_rng(5)
    truth = random_truth(rng, 4, 0)
    truth.pos_ned_m[1] = math.nan
    truth.vel_ned_m_s[0] = math.inf
    wind = np.zeros(3)
    ours = encode_truth(3, 16000, truth, (math.nan, 8.5, 488.0), True, wind)
    assert ours == reference(3, 16000, truth, (math.nan, 8.5, 488.0), True, wind), ours
    assert b'"lat_deg":NaN' in ours and b"Infinity" in ours, ours
