"""The controller's setpoints and actuator commands of one instance out of a recording.

Keys (published by the autopilot at 50 Hz of sim time; fields in docs/recording.md):
`autopilot/{i}/setpoint`: pos_sp_ned_m [n, e, d] (m, local NED, null for an axis not under
position control), euler_sp_rad [roll, pitch, yaw] (or q_sp_wxyz when euler_sp_rad is absent);
`autopilot/{i}/actuators`: motor_u [n_rotors] (0..1 of max rotor speed), saturated
{roll_pitch, yaw, thrust} (bools). A payload whose needed fields are malformed is skipped and
counted (series.SkipCounts).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contract import autopilot_keys
from fleet.recording.reader import Recording
from fleet.recording.series import (Malformed, Series, SkipCounts, checked_payloads,
                                   euler_from_q_wxyz, padded, time_usec_of, unit_quaternion_of,
                                   vector_of)

SATURATION_AXES = ("roll_pitch", "yaw", "thrust")


@dataclass
class SetpointSeries:
    pos_sp_ned_m: Series          # (N, 3) m NED, NaN where an axis is not under position control
    euler_sp_rad: Series          # (N, 3) roll, pitch, yaw setpoint, rad (same times)
    counts: SkipCounts


@dataclass
class ActuatorSeries:
    motor_u: Series               # (N, n_rotors) 0..1 of max rotor speed, NaN past a short row
    saturated_share: dict[str, float]   # axis -> share of the samples with a saturated dict
    saturation_samples: int       # samples whose `saturated` was an object of bools
    counts: SkipCounts


def _euler_sp(payload: dict) -> list[float]:
    if "euler_sp_rad" in payload:
        return vector_of(payload, "euler_sp_rad", 3)
    q = unit_quaternion_of(payload, "q_sp_wxyz")
    return [float(v) for v in euler_from_q_wxyz(np.array(q))[0]]


def _setpoint_row(payload: dict) -> tuple:
    return (time_usec_of(payload), vector_of(payload, "pos_sp_ned_m", 3, null_ok=True),
            _euler_sp(payload))


def setpoint_series(recording: Recording, instance: int) -> SetpointSeries:
    rows, counts = checked_payloads(recording, autopilot_keys.setpoint_key(instance),
                                    _setpoint_row)
    n = len(rows)
    t_s = np.array([r[0] for r in rows], dtype=np.int64) / 1e6
    return SetpointSeries(
        pos_sp_ned_m=Series(t_s, np.array([r[1] for r in rows], dtype=float).reshape(n, 3)),
        euler_sp_rad=Series(t_s, np.array([r[2] for r in rows], dtype=float).reshape(n, 3)),
        counts=counts)


def _saturation(payload: dict) -> tuple[bool, ...] | None:
    flags = payload.get("saturated")
    if not isinstance(flags, dict) or not all(isinstance(flags.get(a), bool)
                                              for a in SATURATION_AXES):
        return None
    return tuple(flags[a] for a in SATURATION_AXES)


def _actuator_row(payload: dict) -> tuple:
    motor_u = vector_of(payload, "motor_u", None)
    if not motor_u:
        raise Malformed("motor_u")
    return time_usec_of(payload), motor_u, _saturation(payload)


def actuator_series(recording: Recording, instance: int) -> ActuatorSeries:
    rows, counts = checked_payloads(recording, autopilot_keys.actuators_key(instance),
                                    _actuator_row)
    flags = np.array([r[2] for r in rows if r[2] is not None], dtype=bool).reshape(-1, 3)
    share = ({a: float(flags[:, k].mean()) for k, a in enumerate(SATURATION_AXES)}
             if len(flags) else {})
    return ActuatorSeries(
        motor_u=Series(np.array([r[0] for r in rows], dtype=np.int64) / 1e6,
                       padded([r[1] for r in rows])),
        saturated_share=share, saturation_samples=len(flags), counts=counts)
