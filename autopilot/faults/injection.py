"""MAV_CMD_INJECT_FAILURE: which failures are active, decided the way PX4 decides them.

param1 FAILURE_UNIT, param2 FAILURE_TYPE, param3 instance (0: all instances; 1..N: instance N,
PX4's convention). What PX4's handlers accept (src/modules/simulation/failure_injection
FailureInjection::check_failure_injections for the sensors, src/lib/mixer_module FailureInjector
for the motors, battery_simulator for the battery) is accepted here; every other combination
answers UNSUPPORTED, as PX4 does:
- gyro, accel, mag, baro: OK, OFF, STUCK;
- GPS: OK, OFF, STUCK, WRONG (PX4's offsets: +1 deg latitude and longitude, +100 m altitude,
  velocity +5 north, -8 east, +2 down m/s);
- motor: OK, OFF (the motor's output stops: HIL_ACTUATOR_CONTROLS carries 0 for it);
- battery (instance 0 only): OK, OFF (the pack reads empty, PX4's "battery empty");
- MAVLink signal: OK, OFF (every message from the ground links is dropped, except the
  INJECT_FAILURE command that ends it, so a test can restore the link);
- RC signal: OK, OFF (PX4's `failure rc_signal` unit; with no RC receiver here the manual control
  input is MANUAL_CONTROL, and every one is dropped, so the signal is lost after COM_RC_LOSS_T).
SYS_FAILURE_EN 0 answers DENIED (PX4 mavlink_receiver.cpp).
"""
from __future__ import annotations

from typing import Callable, NamedTuple

from pymavlink.dialects.v20 import common as mavlink

OK = mavlink.FAILURE_TYPE_OK
OFF = mavlink.FAILURE_TYPE_OFF
STUCK = mavlink.FAILURE_TYPE_STUCK
WRONG = mavlink.FAILURE_TYPE_WRONG
TYPE_NAMES = {OK: "ok", OFF: "off", STUCK: "stuck", mavlink.FAILURE_TYPE_GARBAGE: "garbage", WRONG: "wrong",
              mavlink.FAILURE_TYPE_SLOW: "slow", mavlink.FAILURE_TYPE_DELAYED: "delayed",
              mavlink.FAILURE_TYPE_INTERMITTENT: "intermittent"}

GYRO = mavlink.FAILURE_UNIT_SENSOR_GYRO
ACCEL = mavlink.FAILURE_UNIT_SENSOR_ACCEL
MAG = mavlink.FAILURE_UNIT_SENSOR_MAG
BARO = mavlink.FAILURE_UNIT_SENSOR_BARO
GPS = mavlink.FAILURE_UNIT_SENSOR_GPS
BATTERY = mavlink.FAILURE_UNIT_SYSTEM_BATTERY
MOTOR = mavlink.FAILURE_UNIT_SYSTEM_MOTOR
MAVLINK_SIGNAL = mavlink.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL
RC_SIGNAL = mavlink.FAILURE_UNIT_SYSTEM_RC_SIGNAL
UNIT_NAMES = {GYRO: "gyro", ACCEL: "accel", MAG: "mag", BARO: "baro", GPS: "GPS",
              mavlink.FAILURE_UNIT_SENSOR_OPTICAL_FLOW: "optical flow", mavlink.FAILURE_UNIT_SENSOR_VIO: "VIO",
              mavlink.FAILURE_UNIT_SENSOR_DISTANCE_SENSOR: "distance sensor",
              mavlink.FAILURE_UNIT_SENSOR_AIRSPEED: "airspeed", BATTERY: "battery", MOTOR: "motor",
              mavlink.FAILURE_UNIT_SYSTEM_SERVO: "servo", mavlink.FAILURE_UNIT_SYSTEM_AVOIDANCE: "avoidance",
              RC_SIGNAL: "RC signal", MAVLINK_SIGNAL: "MAVLink signal"}
SUPPORTED = {
    GYRO: (OK, OFF, STUCK), ACCEL: (OK, OFF, STUCK), MAG: (OK, OFF, STUCK), BARO: (OK, OFF, STUCK),
    GPS: (OK, OFF, STUCK, WRONG), MOTOR: (OK, OFF), BATTERY: (OK, OFF), MAVLINK_SIGNAL: (OK, OFF),
    RC_SIGNAL: (OK, OFF),
}
MAX_MOTORS = 8          # PX4 esc_status_s::CONNECTED_ESC_MAX; instances 1..8
SINGLE_INSTANCE_UNITS = (GPS, BATTERY, MAVLINK_SIGNAL, RC_SIGNAL)   # PX4 ignores the instance of GPS; battery: only 0

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
DENIED = mavlink.MAV_RESULT_DENIED
UNSUPPORTED = mavlink.MAV_RESULT_UNSUPPORTED


class InjectionResult(NamedTuple):
    result: int         # MAV_RESULT
    text: str           # what the STATUSTEXT says (a refusal's reason or the failure now active)


class FailureInjection:
    """What MAV_CMD_INJECT_FAILURE has made active; the data paths ask it (sensor_path.py, app)."""

    def __init__(self, n_motors: int) -> None:
        self._n_motors = max(0, min(int(n_motors), MAX_MOTORS))
        self._active: dict[tuple[int, int], tuple[int, int]] = {}   # (unit, instance) -> (FAILURE_TYPE, revision)
        self.revision = 0                                 # +1 at every accepted request
        self._subscribers: list[Callable[[], None]] = []
        self._stopped_motors: tuple[int, ...] = ()

    def subscribe(self, fn: Callable[[], None]) -> None:
        """fn() after every accepted request (what is active may have changed)."""
        self._subscribers.append(fn)

    # ------------------------------------------------------------------ the command
    def request(self, enabled: bool, unit: int, kind: int, instance: int) -> InjectionResult:
        """One MAV_CMD_INJECT_FAILURE (param1..3, whole numbers: the MAVLink side checks them);
        enabled: SYS_FAILURE_EN."""
        if not enabled:
            return InjectionResult(DENIED, "Failure injection disabled (SYS_FAILURE_EN 0)")
        unit_name, kind_name = UNIT_NAMES.get(unit, f"unit {unit}"), TYPE_NAMES.get(kind, f"type {kind}")
        if kind not in SUPPORTED.get(unit, ()):
            return InjectionResult(UNSUPPORTED, f"Failure {unit_name} {kind_name} not supported")
        instances = self._instances(unit, instance)
        if not instances:
            return InjectionResult(UNSUPPORTED, f"Failure {unit_name} instance {instance} not supported")
        self.revision += 1
        for i in instances:
            if kind == OK:
                self._active.pop((unit, i), None)
            else:
                self._active[(unit, i)] = (kind, self.revision)
        self._stopped_motors = tuple(i - 1 for (u, i), (k, _) in sorted(self._active.items()) if u == MOTOR and k == OFF)
        for fn in tuple(self._subscribers):
            fn()
        which = unit_name if instance == 0 or unit in SINGLE_INSTANCE_UNITS else f"{unit_name} {instance}"
        return InjectionResult(ACCEPTED, f"Failure injected: {which} {kind_name}" if kind != OK
                               else f"Failure cleared: {which} ok")

    def _instances(self, unit: int, instance: int) -> tuple[int, ...]:
        if unit == BATTERY:
            return (0,) if instance == 0 else ()
        if unit in SINGLE_INSTANCE_UNITS:
            return (0,)
        if unit == MOTOR:
            if instance == 0:
                return tuple(range(1, self._n_motors + 1))
            return (instance,) if instance <= self._n_motors else ()
        return (0,) if instance in (0, 1) else ()    # one simulated IMU, mag, baro (instance 1)

    # ------------------------------------------------------------------ queries
    @property
    def any_active(self) -> bool:
        return bool(self._active)

    def kind(self, unit: int, instance: int = 0) -> int:
        """The FAILURE_TYPE active on a unit (OK when none)."""
        return self._active.get((unit, instance), (OK, 0))[0]

    def since(self, unit: int, instance: int = 0) -> int:
        """The revision of the request that set the unit's failure (0 when none): a STUCK unit
        holds the value it had at that request."""
        return self._active.get((unit, instance), (OK, 0))[1]

    def stopped_motors(self) -> tuple[int, ...]:
        """0-based indices of the motors whose output is stopped (kept from the last request: the
        app asks every step while a failure is active)."""
        return self._stopped_motors
