"""FlightCore: estimator + control cascade + allocation behind one arrays-in/arrays-out object.

No sockets, no MAVLink, no clock: time is the t_us the caller passes (the HIL_SENSOR time).

    core = FlightCore(airframe, params)                 # ground_truth=True: fly on on_ground_truth
    core.on_sensor(t_us, accel, gyro, mag, abs_pressure_hpa, temperature_c, fields_updated)
    core.on_gps(t_us, lat_deg, lon_deg, alt_m, vel_ned_m_s, eph_m, epv_m, fix_type, satellites)
    core.control(t_us, setpoint, armed, out_controls)   # fills HIL_ACTUATOR_CONTROLS.controls[16]
    core.estimate, core.outputs                         # snapshots (copies)
    core.state, core.collective_thrust                  # cheap live reads for the loop

Parameters: ``params`` maps parameter names to values; names FlightCore does not own are
ignored, names it owns but missing take the airframe's ``[params]`` default, then the
ParamDef default (autopilot/control/params.py, autopilot/estimator/params.py).
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from autopilot.airframe import AutopilotAirframe
from autopilot.control.allocation import Allocator
from autopilot.control.cascade import ControlCascade
from autopilot.control.outputs import ControlOutputs
from autopilot.control.params import CONTROL_PARAMS
from autopilot.estimator.estimate import Estimate
from autopilot.estimator.estimator import Estimator
from autopilot.estimator.ground_truth import GroundTruthEstimator
from autopilot.estimator.params import ESTIMATOR_PARAMS
from autopilot.estimator.view import EstimateView
from autopilot.params.definitions import ParamDef
from autopilot.setpoint import Setpoint

# HIL_SENSOR fields_updated bits (MAVLink common.xml HIL_SENSOR_UPDATED_FLAGS)
HIL_SENSOR_UPDATED_XACC = 1 << 0
HIL_SENSOR_UPDATED_XGYRO = 1 << 3
HIL_SENSOR_UPDATED_XMAG = 1 << 6
HIL_SENSOR_UPDATED_ABS_PRESSURE = 1 << 9
HIL_SENSOR_UPDATED_TEMPERATURE = 1 << 12

FLIGHT_CORE_PARAMS: tuple[ParamDef, ...] = CONTROL_PARAMS + ESTIMATOR_PARAMS


def resolve_params(airframe: AutopilotAirframe, params: Mapping[str, float]) -> dict[str, float]:
    """Effective values of every FlightCore parameter: given value, else airframe default, else
    ParamDef default. Raises ValueError for a value outside its ParamDef range or not a number."""
    values: dict[str, float] = {}
    for definition in FLIGHT_CORE_PARAMS:
        if definition.name in params:
            value, origin = params[definition.name], "given"
        elif definition.name in airframe.param_overrides:
            value, origin = airframe.param_overrides[definition.name], f"airframe {airframe.name}"
        else:
            value, origin = definition.default, "default"
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"parameter {definition.name} ({origin}) must be a number, got {value!r}") from None
        if not definition.minimum <= value <= definition.maximum:
            raise ValueError(f"parameter {definition.name} ({origin}) = {value} is outside "
                             f"[{definition.minimum}, {definition.maximum}] {definition.unit}")
        values[definition.name] = value
    return values


class FlightCore:
    """The flight stack's math core; see the module docstring."""

    def __init__(self, airframe: AutopilotAirframe, params: Mapping[str, float], ground_truth: bool = False) -> None:
        """ground_truth: estimate from on_ground_truth (the simulator's truth, GroundTruthEstimator)
        instead of the filters (Estimator)."""
        if not isinstance(airframe, AutopilotAirframe):
            raise TypeError(f"airframe must be an AutopilotAirframe, got {type(airframe).__name__}")
        self._airframe = airframe
        self._params = resolve_params(airframe, params)
        self._estimator = (GroundTruthEstimator if ground_truth else Estimator)(self._params)
        self._allocator = Allocator(airframe)
        self._cascade = ControlCascade(airframe, self._allocator, self._params)
        self._estimate_cache: Estimate | None = None
        self._view = EstimateView(self._estimator)

    # ------------------------------------------------------------------ configuration
    @property
    def airframe(self) -> AutopilotAirframe:
        return self._airframe

    @property
    def needs_gps(self) -> bool:
        """Whether the estimate needs HIL_GPS fixes (False on ground truth)."""
        return self._estimator.needs_gps

    @property
    def params(self) -> Mapping[str, float]:
        """Effective parameter values (a copy)."""
        return dict(self._params)

    def apply_params(self, params: Mapping[str, float]) -> None:
        """Take new parameter values; all are checked before any is applied."""
        resolved = resolve_params(self._airframe, {**self._params, **params})
        self._params = resolved
        self._estimator.apply_params(resolved)
        self._cascade.apply_params(resolved)

    # ------------------------------------------------------------------ sensors
    def on_sensor(self, t_us: int, accel_frd_m_s2, gyro_frd_rad_s, mag_frd_gauss,
                  abs_pressure_hpa: float, temperature_c: float, fields_updated: int) -> None:
        """One HIL_SENSOR sample (250 Hz). Mag and baro are used only when their bits in
        ``fields_updated`` are set; a sample with bad time or non-finite IMU data is counted
        and dropped (Estimate flags go unhealthy after a timeout)."""
        self._estimator.on_sensor(
            int(t_us), accel_frd_m_s2, gyro_frd_rad_s,
            mag_frd_gauss if fields_updated & HIL_SENSOR_UPDATED_XMAG else None,
            abs_pressure_hpa if fields_updated & HIL_SENSOR_UPDATED_ABS_PRESSURE else None,
            temperature_c)
        self._estimate_cache = None

    def on_gps(self, t_us: int, lat_deg: float, lon_deg: float, alt_m: float, vel_ned_m_s,
               eph_m: float, epv_m: float, fix_type: int, satellites: int) -> None:
        """One HIL_GPS fix, SI units (alt AMSL in m, velocity NED in m/s, eph/epv in m)."""
        self._estimator.on_gps(int(t_us), lat_deg, lon_deg, alt_m, vel_ned_m_s, eph_m, epv_m,
                               int(fix_type), int(satellites))
        self._estimate_cache = None

    def on_ground_truth(self, t_us: int, truth) -> None:
        """The simulator's truth as the estimate, for a core built with ground_truth=True (debugging;
        ``truth`` has the fields of autopilot.hil.messages.GroundTruth: q_ned_frd, omega_frd_rad_s,
        lat_deg, lon_deg, alt_m, vel_ned_m_s, accel_frd_m_s2, all SI). RuntimeError otherwise."""
        self._estimator.on_ground_truth(int(t_us), truth.q_ned_frd, truth.omega_frd_rad_s, truth.lat_deg,
                                        truth.lon_deg, truth.alt_m, truth.vel_ned_m_s, truth.accel_frd_m_s2)
        self._estimate_cache = None

    @property
    def state(self) -> EstimateView:
        """The current estimate read in place (estimator/view.py): no copy, valid until the next
        sensor sample; for the loop's readers (commander, MAVLink, Zenoh). `estimate` is the snapshot."""
        return self._view

    @property
    def estimate(self) -> Estimate:
        if self._estimate_cache is None:
            self._estimate_cache = self._estimator.snapshot()
        return self._estimate_cache

    # ------------------------------------------------------------------ control
    def control(self, t_us: int, setpoint: Setpoint, armed: bool, out_controls: np.ndarray) -> None:
        """Run the cascade and the allocation; write HIL_ACTUATOR_CONTROLS.controls into
        ``out_controls`` (16 floats: motors in [0, 1], servos in [-1, 1], unused 0)."""
        if not isinstance(out_controls, np.ndarray) or out_controls.shape != (16,) \
                or out_controls.dtype != np.float64:
            raise ValueError("out_controls must be a float64 numpy array of shape (16,)")
        self._cascade.run(int(t_us), self._view, setpoint, bool(armed), out_controls)

    @property
    def outputs(self) -> ControlOutputs:
        """A snapshot of every control output (copies; for telemetry and tests)."""
        return self._cascade.snapshot()

    @property
    def collective_thrust(self) -> float:
        """The last collective thrust command, 0..1 of the maximum (idle: the idle thrust): a
        cheap read for the land detector and VFR_HUD."""
        return self._cascade.collective_thrust

    def set_in_air(self, in_air: bool) -> None:
        """The land detector's verdict for the estimator (PX4 EKF2 reads vehicle_land_detected): its
        in-flight GPS checks (estimator/gps_data_checks.py) apply only in the air."""
        if hasattr(self._estimator, "in_air"):
            self._estimator.in_air = bool(in_air)

    def set_failed_motors(self, rotors) -> None:
        """Remove these rotors (0-based) from the allocation's effectiveness (PX4 CA_FAILURE_MODE 1);
        () puts every rotor back."""
        self._allocator.set_failed_rotors(rotors)

    @property
    def allocator(self) -> Allocator:
        """The control allocation (its effectiveness and last thrust fractions, for the motor
        failure detector); read only."""
        return self._allocator

    def reset_control(self) -> None:
        """Zero the integrators and filters of the cascade (call on arming)."""
        self._cascade.reset()
