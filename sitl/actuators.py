"""HIL_ACTUATOR_CONTROLS.controls[16] -> rotor speed and servo angle commands.

Through the airframe's channel map (docs/airframes.md):
  motor channel, u in [0, 1]:   w_cmd = u * w_max          (linear, as PX4's simulators do)
  servo channel, u in [-1, 1]:  angle = min + (u + 1)/2 (max - min)   (linear over the travel)
A non-finite value counts as invalid and is read as 0 (motor stopped / servo centred); a value
out of range counts as invalid and is clamped. Disarmed, every motor command is 0 while the
servos still follow their channels. Channels the map does not use are ignored.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .airframe import N_CONTROL_CHANNELS, Airframe

_MOTOR = 0
_SERVO = 1
_FLOAT64 = np.dtype(np.float64)   # native float64: the one dtype object such arrays carry


@njit(cache=True, fastmath=False)
def _map_controls(controls, armed, ch_index, ch_kind, ch_target, w_max, servo_min, servo_max,
                  out_w_cmd, out_servo_cmd):
    invalid = 0
    for c in range(ch_index.shape[0]):
        u = controls[ch_index[c]]
        target = ch_target[c]
        if ch_kind[c] == _MOTOR:
            if not math.isfinite(u):
                invalid += 1
                u = 0.0
            elif u < 0.0:
                invalid += 1
                u = 0.0
            elif u > 1.0:
                invalid += 1
                u = 1.0
            out_w_cmd[target] = u * w_max[target] if armed else 0.0
        else:
            if not math.isfinite(u):
                invalid += 1
                u = 0.0
            elif u < -1.0:
                invalid += 1
                u = -1.0
            elif u > 1.0:
                invalid += 1
                u = 1.0
            low = servo_min[target]
            out_servo_cmd[target] = low + 0.5 * (u + 1.0) * (servo_max[target] - low)
    return invalid


class ActuatorMap:
    """Maps the 16 HIL actuator controls onto one airframe's rotors and servos."""

    def __init__(self, airframe: Airframe) -> None:
        self.airframe = airframe
        self.n_rotors = len(airframe.rotors)
        self.n_servos = len(airframe.servos)
        channels = airframe.channels
        self._ch_index = np.array([c.index for c in channels], dtype=np.int64)
        self._ch_kind = np.array([_MOTOR if c.kind == "motor" else _SERVO for c in channels],
                                 dtype=np.int64)
        self._ch_target = np.array([c.target for c in channels], dtype=np.int64)
        self._w_max = np.array([r.w_max_rad_s for r in airframe.rotors], dtype=np.float64)
        self._servo_min = np.array([s.min_rad for s in airframe.servos], dtype=np.float64)
        self._servo_max = np.array([s.max_rad for s in airframe.servos], dtype=np.float64)
        self._controls = np.zeros(N_CONTROL_CHANNELS)
        self._w_shape = (self.n_rotors,)
        self._servo_shape = (self.n_servos,)

    def new_outputs(self) -> tuple[np.ndarray, np.ndarray]:
        """Zeroed (w_cmd_rad_s, servo_cmd_rad) arrays of the right sizes, to reuse."""
        return np.zeros(self.n_rotors), np.zeros(self.n_servos)

    def apply(self, controls16, armed: bool, out_w_cmd: np.ndarray,
              out_servo_cmd: np.ndarray) -> int:
        """Fill out_w_cmd (rad/s) and out_servo_cmd (rad); returns the count of invalid values.

        controls16: 16 numbers (a float64 array is used as is; a list or tuple is copied into
        an internal buffer). The outputs must be float64 arrays sized per rotor and per servo.
        """
        controls = controls16
        if (type(controls) is np.ndarray and controls.dtype is _FLOAT64
                and controls.shape == (N_CONTROL_CHANNELS,)
                and type(out_w_cmd) is np.ndarray and out_w_cmd.dtype is _FLOAT64
                and out_w_cmd.shape == self._w_shape
                and type(out_servo_cmd) is np.ndarray and out_servo_cmd.dtype is _FLOAT64
                and out_servo_cmd.shape == self._servo_shape):   # the loop's case, checked fast
            return _map_controls(controls, bool(armed), self._ch_index, self._ch_kind,
                                 self._ch_target, self._w_max, self._servo_min, self._servo_max,
                                 out_w_cmd, out_servo_cmd)
        if type(controls) is not np.ndarray or controls.dtype != np.float64 or controls.ndim != 1:
            if len(controls16) != N_CONTROL_CHANNELS:
                raise ValueError(f"ActuatorMap.apply: controls16 must hold {N_CONTROL_CHANNELS} "
                                 f"values, got {len(controls16)}")
            try:
                self._controls[:] = controls16
            except (TypeError, ValueError):
                raise ValueError("ActuatorMap.apply: controls16 must be numbers") from None
            controls = self._controls
        elif controls.shape[0] != N_CONTROL_CHANNELS:
            raise ValueError(f"ActuatorMap.apply: controls16 must hold {N_CONTROL_CHANNELS} "
                             f"values, got {controls.shape[0]}")
        for name, out, size in (("out_w_cmd", out_w_cmd, self.n_rotors),
                                ("out_servo_cmd", out_servo_cmd, self.n_servos)):
            if type(out) is not np.ndarray or out.dtype != np.float64 or out.shape != (size,):
                raise ValueError(f"ActuatorMap.apply: {name} must be a float64 array of "
                                 f"shape ({size},)")
        return int(_map_controls(controls, bool(armed), self._ch_index, self._ch_kind,
                                 self._ch_target, self._w_max, self._servo_min, self._servo_max,
                                 out_w_cmd, out_servo_cmd))
