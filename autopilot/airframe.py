"""The airframe the flight stack believes: geometry for the allocation, mass and inertia for the
controllers, the HIL_ACTUATOR_CONTROLS channel map, and per-airframe parameter defaults.

Files live in autopilot/airframes/*.toml (format in docs/flight_stack.md). The geometry section
uses the same layout and conventions as the simulator's airframe files (docs/architecture.md
rotor convention), restricted to what a flight stack can know; a ``[params]`` table overrides
parameter defaults for this airframe (tuning gains).

Every problem found raises AirframeConfigError naming the file and the field.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from contract.toml_fields import TomlFieldReader, frozen, read_toml_file
from contract.physical_constants import STANDARD_GRAVITY_M_S2

AIRFRAME_DIR = Path(__file__).resolve().parent / "airframes"
MAV_TYPES = ("QUADROTOR", "HEXAROTOR", "OCTOROTOR", "TRICOPTER")
N_CONTROL_CHANNELS = 16  # HIL_ACTUATOR_CONTROLS.controls[16] (MAVLink common.xml)

_TOP_KEYS = {"name", "description", "mav_type", "body", "rotor_defaults", "rotors", "servos",
             "channels", "params"}
_BODY_KEYS = {"mass_kg", "inertia_frd_kg_m2"}
_ROTOR_KEYS = {"name", "position_frd_m", "axis_frd", "spin", "kf_n_s2", "km_nm_s2", "w_max_rad_s",
               "radius_m", "servo"}
_SERVO_KEYS = {"name", "tilt_axis_frd", "min_rad", "max_rad", "rate_rad_s"}
_CHANNEL_KEYS = {"index", "kind", "target"}


class AirframeConfigError(ValueError):
    """A bad autopilot airframe file or dict; the message names the source and the field."""


@dataclass(frozen=True, eq=False)
class RotorGeometry:
    name: str
    position_frd_m: np.ndarray  # (3,) hub relative to the centre of mass
    axis_frd: np.ndarray        # (3,) unit thrust direction on the body with the servo at 0 rad
    spin: int                   # +1: rotor angular velocity along +axis_frd (right-hand rule)
    kf_n_s2: float              # N/(rad/s)^2, thrust = kf w^2
    km_nm_s2: float             # N m/(rad/s)^2, drag torque = km w^2 against the spin
    w_max_rad_s: float          # rad/s at motor command 1
    radius_m: float             # m, propeller radius: disc area pi r^2 of the rotor power model (rotor_power.py)
    servo: int | None           # index into servos of the servo tilting this rotor, or None

    @property
    def thrust_max_n(self) -> float:
        return self.kf_n_s2 * self.w_max_rad_s ** 2


@dataclass(frozen=True, eq=False)
class ServoGeometry:
    name: str
    tilt_axis_frd: np.ndarray   # (3,) unit; a positive angle turns the rotor axis about it
    min_rad: float              # angle at command -1
    max_rad: float              # angle at command +1
    rate_rad_s: float           # slew-rate limit

    def angle_to_command(self, angle_rad: float) -> float:
        """Servo angle (rad) -> command in [-1, 1] (linear over [min, max])."""
        return 2.0 * (angle_rad - self.min_rad) / (self.max_rad - self.min_rad) - 1.0


@dataclass(frozen=True, eq=False)
class ChannelMap:
    index: int   # position in HIL_ACTUATOR_CONTROLS.controls[]
    kind: str    # "motor" | "servo"
    target: int  # rotor or servo index


@dataclass(frozen=True, eq=False)
class AutopilotAirframe:
    name: str
    description: str
    mav_type: str
    mass_kg: float
    inertia_frd_kg_m2: np.ndarray       # (3, 3)
    rotors: tuple[RotorGeometry, ...]
    servos: tuple[ServoGeometry, ...]
    channels: tuple[ChannelMap, ...]
    param_overrides: Mapping[str, float]  # parameter defaults for this airframe ([params] table)
    source: str

    @property
    def hover_thrust_n(self) -> float:
        return self.mass_kg * STANDARD_GRAVITY_M_S2




def list_autopilot_airframes() -> list[str]:
    """Names of the packaged autopilot airframes."""
    return sorted(p.stem for p in AIRFRAME_DIR.glob("*.toml"))


def load_autopilot_airframe(name_or_path: str | Path) -> AutopilotAirframe:
    """Load a packaged airframe by name ("quad_x") or any airframe file by path."""
    if not isinstance(name_or_path, (str, Path)):
        raise AirframeConfigError(f"airframe must be a name or a path, got {type(name_or_path).__name__}")
    text = str(name_or_path)
    is_path = text.endswith(".toml") or "/" in text or "\\" in text
    path = Path(text) if is_path else AIRFRAME_DIR / f"{text}.toml"
    if not path.is_file():
        raise AirframeConfigError(
            f"{path}: no such airframe file (packaged: {', '.join(list_autopilot_airframes())})")
    data = read_toml_file(path, AirframeConfigError)
    airframe = autopilot_airframe_from_dict(data, source=str(path))
    if not is_path and airframe.name != text:
        raise AirframeConfigError(f"{path}: field 'name' is {airframe.name!r}, expected {text!r}")
    return airframe


def autopilot_airframe_from_dict(data: Mapping[str, Any], source: str = "<memory>") -> AutopilotAirframe:
    """Validate a dict with the file layout into an AutopilotAirframe."""
    check = _Checker(source)
    check.document(data, _TOP_KEYS)
    mav_type = check.choice(data, "mav_type", "", MAV_TYPES)
    body = check.table(data, "body", "")
    check.no_unknown_keys(body, _BODY_KEYS, "body")
    servos = _servos(check, data)
    rotors = _rotors(check, data, len(servos))
    channels = _channels(check, data, len(rotors), len(servos))
    return AutopilotAirframe(
        name=check.string(data, "name", ""), description=check.string(data, "description", ""),
        mav_type=mav_type, mass_kg=check.number(body, "mass_kg", "body", positive=True),
        inertia_frd_kg_m2=_inertia(check, body), rotors=rotors, servos=servos, channels=channels,
        param_overrides=_params(check, data), source=source)


def _inertia(check: "_Checker", body: Mapping) -> np.ndarray:
    inertia = check.matrix(body, "inertia_frd_kg_m2", "body", rows=3, columns=3)
    if float(np.max(np.abs(inertia - inertia.T))) > 1e-12:
        check.fail("body.inertia_frd_kg_m2", "must be symmetric")
    if np.linalg.eigvalsh(inertia)[0] <= 0.0:
        check.fail("body.inertia_frd_kg_m2", "must be positive definite")
    return frozen(inertia)


def _servos(check: "_Checker", data: Mapping) -> tuple[ServoGeometry, ...]:
    servos = []
    for i, row in enumerate(check.array_of_tables(data, "servos", required=False)):
        ctx = f"servos[{i}]"
        check.no_unknown_keys(row, _SERVO_KEYS, ctx)
        min_rad = check.number(row, "min_rad", ctx)
        max_rad = check.number(row, "max_rad", ctx)
        if not min_rad < max_rad:
            check.fail(f"{ctx}.max_rad", f"must exceed min_rad ({max_rad} <= {min_rad})")
        if max(abs(min_rad), abs(max_rad)) >= 0.5 * math.pi:
            check.fail(f"{ctx}.min_rad", "servo limits must lie within (-pi/2, pi/2) rad")
        servos.append(ServoGeometry(
            name=check.string(row, "name", ctx), tilt_axis_frd=check.unit_vector(row, "tilt_axis_frd", ctx),
            min_rad=min_rad, max_rad=max_rad, rate_rad_s=check.number(row, "rate_rad_s", ctx, positive=True)))
    return tuple(servos)


def _rotors(check: "_Checker", data: Mapping, n_servos: int) -> tuple[RotorGeometry, ...]:
    rotors = []
    for ctx, row in check.rows_with_defaults(data, "rotors", "rotor_defaults", _ROTOR_KEYS,
                                             _ROTOR_KEYS - {"name", "position_frd_m", "servo"}):
        spin = check.integer(row, "spin", ctx)
        if spin not in (-1, 1):
            check.fail(f"{ctx}.spin", f"must be +1 or -1, got {spin}")
        servo = None
        if "servo" in row:
            servo = check.integer(row, "servo", ctx)
            if not 0 <= servo < n_servos:
                check.fail(f"{ctx}.servo", f"index {servo} out of range ({n_servos} servos)")
        rotors.append(RotorGeometry(
            name=check.string(row, "name", ctx), position_frd_m=check.vector(row, "position_frd_m", ctx),
            axis_frd=check.unit_vector(row, "axis_frd", ctx), spin=spin,
            kf_n_s2=check.number(row, "kf_n_s2", ctx, positive=True),
            km_nm_s2=check.number(row, "km_nm_s2", ctx, non_negative=True),
            w_max_rad_s=check.number(row, "w_max_rad_s", ctx, positive=True),
            radius_m=check.number(row, "radius_m", ctx, positive=True), servo=servo))
    return tuple(rotors)


def _channels(check: "_Checker", data: Mapping, n_rotors: int, n_servos: int) -> tuple[ChannelMap, ...]:
    channels = []
    used_index: set[int] = set()
    used_target: set[tuple[str, int]] = set()
    for i, row in enumerate(check.array_of_tables(data, "channels", required=True)):
        ctx = f"channels[{i}]"
        check.no_unknown_keys(row, _CHANNEL_KEYS, ctx)
        index = check.integer(row, "index", ctx)
        if not 0 <= index < N_CONTROL_CHANNELS or index in used_index:
            check.fail(f"{ctx}.index", f"{index} is out of 0..{N_CONTROL_CHANNELS - 1} or used twice")
        kind = check.string(row, "kind", ctx)
        if kind not in ("motor", "servo"):
            check.fail(f"{ctx}.kind", f"{kind!r} is not 'motor' or 'servo'")
        target = check.integer(row, "target", ctx)
        limit = n_rotors if kind == "motor" else n_servos
        if not 0 <= target < limit or (kind, target) in used_target:
            check.fail(f"{ctx}.target", f"{kind} {target} is out of range ({limit}) or driven twice")
        used_index.add(index)
        used_target.add((kind, target))
        channels.append(ChannelMap(index, kind, target))
    for r in range(n_rotors):
        if ("motor", r) not in used_target:
            check.fail("channels", f"rotor {r} has no motor channel")
    for s in range(n_servos):
        if ("servo", s) not in used_target:
            check.fail("channels", f"servo {s} has no servo channel")
    return tuple(channels)


def _params(check: "_Checker", data: Mapping) -> Mapping[str, float]:
    table = check.table(data, "params", "", required=False)
    values = {}
    for name, value in table.items():
        if not 0 < len(name) <= 16:
            check.fail(f"params.{name}", "parameter names are 1..16 characters")
        values[name] = check.number(table, name, "params")
    return values


class _Checker(TomlFieldReader):
    """Typed field access raising AirframeConfigError with the source and field path."""

    error_type = AirframeConfigError
    table_type = Mapping

    def _as_number(self, value: Any, field: str, positive: bool = False, non_negative: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(field, f"must be a finite number, got {value!r}")
        if (positive and value <= 0.0) or (non_negative and value < 0.0):
            self.fail(field, f"must be {'positive' if positive else 'non-negative'}, got {value}")
        return float(value)

    def matrix(self, table: Mapping, key: str, ctx: str, rows: int, columns: int) -> np.ndarray:
        value = self._get(table, key, ctx)
        if not (isinstance(value, list) and len(value) == rows
                and all(isinstance(r, list) and len(r) == columns for r in value)):
            self.fail(f"{ctx}.{key}", f"must be {rows} rows of {columns} numbers")
        return frozen(np.array([[self._as_number(v, f"{ctx}.{key}") for v in r] for r in value]))
