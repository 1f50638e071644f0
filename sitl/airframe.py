"""Airframes as data: load and validate `sitl/airframes/*.toml` into a frozen `Airframe`.

A file (or an in-memory dict with the same layout, see `airframe_from_dict`) describes the
rigid body, the ground contact points, the rotors as rows of a table, the tilt servos and the
HIL_ACTUATOR_CONTROLS channel map. Frames and units follow docs/architecture.md (body FRD,
SI units); the file format is documented field by field in docs/airframes.md.

Every problem found in a file raises `AirframeError` naming the file and the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from contract.toml_fields import TomlFieldReader, frozen, read_toml_file

AIRFRAME_DIR = Path(__file__).resolve().parent / "airframes"

MAV_TYPES = ("QUADROTOR", "HEXAROTOR", "OCTOROTOR", "TRICOPTER")
CHANNEL_KINDS = ("motor", "servo")
N_CONTROL_CHANNELS = 16  # HIL_ACTUATOR_CONTROLS.controls[16] (MAVLink common.xml)

_TOP_KEYS = {"name", "description", "mav_type", "body", "ground", "rotor_defaults", "rotors",
             "servos", "channels"}
_BODY_KEYS = {"mass_kg", "inertia_frd_kg_m2", "drag_linear_n_s_m", "drag_quadratic_n_s2_m2"}
_GROUND_KEYS = {"friction_coefficient", "contact_points_frd_m"}
_ROTOR_KEYS = {"name", "position_frd_m", "axis_frd", "spin", "kf_n_s2", "km_nm_s2",
               "w_max_rad_s", "tau_up_s", "tau_down_s", "inertia_kg_m2", "inplane_drag_n_s2_m",
               "servo"}
_ROTOR_DEFAULTABLE = _ROTOR_KEYS - {"name", "position_frd_m", "servo"}
_SERVO_KEYS = {"name", "tilt_axis_frd", "min_rad", "max_rad", "rate_rad_s"}
_CHANNEL_KEYS = {"index", "kind", "target"}


class AirframeError(ValueError):
    """A bad airframe file or dict; the message names the source and the field."""


class AirframeInfo(NamedTuple):
    name: str
    description: str


@dataclass(frozen=True, eq=False)
class Rotor:
    name: str
    position_frd_m: np.ndarray  # (3,) m, rotor hub relative to the centre of mass
    axis_frd: np.ndarray  # (3,) unit vector of the thrust force on the body (servo at 0)
    spin: int  # +1: rotor angular velocity along +axis_frd (CCW seen from above for an up axis)
    kf_n_s2: float  # N/(rad/s)^2, thrust = kf w^2
    km_nm_s2: float  # N m/(rad/s)^2, drag torque = km w^2 against the spin
    w_max_rad_s: float  # rad/s, speed at full command
    tau_up_s: float  # s, first-order lag time constant when speeding up
    tau_down_s: float  # s, first-order lag time constant when slowing down
    inertia_kg_m2: float  # kg m^2, rotor + prop inertia about its spin axis (gyroscopic torque)
    # N/((m/s)(rad/s)) = N s^2/m: in-plane drag -c |w| v_perp at the hub (0: none; optional)
    inplane_drag_n_s2_m: float
    servo: int | None  # index into Airframe.servos tilting this rotor's axis, or None


@dataclass(frozen=True, eq=False)
class Servo:
    name: str
    tilt_axis_frd: np.ndarray  # (3,) unit vector; positive angle turns the rotor axis about it
    min_rad: float  # rad, angle at command -1
    max_rad: float  # rad, angle at command +1
    rate_rad_s: float  # rad/s, slew-rate limit


@dataclass(frozen=True, eq=False)
class Channel:
    index: int  # 0..15, position in HIL_ACTUATOR_CONTROLS.controls[]
    kind: str  # "motor" | "servo"
    target: int  # rotor index (motor) or servo index (servo)


@dataclass(frozen=True, eq=False)
class Airframe:
    name: str
    description: str
    mav_type: str  # "QUADROTOR" | "HEXAROTOR" | "OCTOROTOR" | "TRICOPTER"
    mass_kg: float
    inertia_frd_kg_m2: np.ndarray  # (3, 3) about the centre of mass, body FRD
    drag_linear_n_s_m: np.ndarray  # (3,) N/(m/s) per body axis, on air-relative velocity
    drag_quadratic_n_s2_m2: np.ndarray  # (3,) N/(m/s)^2 per body axis, on air-relative velocity
    friction_coefficient: float  # Coulomb friction coefficient at the ground contact points
    contact_points_frd_m: np.ndarray  # (k, 3) m, points that touch the ground, body FRD
    rotors: tuple[Rotor, ...]
    servos: tuple[Servo, ...]
    channels: tuple[Channel, ...]
    source: str  # file path or "<memory>" label the airframe was built from

    @property
    def rest_height_m(self) -> float:
        """Height of the centre of mass above flat ground when resting level (m)."""
        return float(np.max(self.contact_points_frd_m[:, 2]))


# ----------------------------------------------------------------------------- public API

def airframe_path(name: str) -> Path:
    """Path of the packaged airframe file for `name` (it may not exist)."""
    return AIRFRAME_DIR / f"{name}.toml"


def list_airframes() -> list[AirframeInfo]:
    """Names and descriptions of the packaged airframes, sorted by name."""
    infos = []
    for path in sorted(AIRFRAME_DIR.glob("*.toml")):
        airframe = load_airframe(str(path))
        infos.append(AirframeInfo(airframe.name, airframe.description))
    return infos


def load_airframe(name_or_path: str) -> Airframe:
    """Load a packaged airframe by name (`"quad_x"`) or any airframe file by path."""
    if not isinstance(name_or_path, (str, Path)):
        raise AirframeError(f"airframe must be a name or a path, got {type(name_or_path).__name__}")
    text = str(name_or_path)
    looks_like_path = text.endswith(".toml") or "/" in text or "\\" in text
    path = Path(text) if looks_like_path else airframe_path(text)
    if not path.is_file():
        known = ", ".join(p.stem for p in sorted(AIRFRAME_DIR.glob("*.toml")))
        raise AirframeError(f"{path}: no such airframe file (packaged airframes: {known})")
    data = read_toml_file(path, AirframeError)
    airframe = airframe_from_dict(data, source=str(path))
    if not looks_like_path and airframe.name != text:
        raise AirframeError(f"{path}: field 'name': is {airframe.name!r} but the file is "
                            f"loaded as {text!r}; make them equal")
    return airframe


def airframe_from_dict(data: dict[str, Any], source: str = "<memory>") -> Airframe:
    """Validate a dict with the file layout of docs/airframes.md into an `Airframe`."""
    check = _Checker(source)
    check.document(data, _TOP_KEYS)
    name = check.string(data, "name", "")
    if not name.replace("_", "").replace("-", "").isalnum():
        check.fail("name", f"{name!r} must contain only letters, digits, '_' and '-'")
    description = check.string(data, "description", "")
    mav_type = check.choice(data, "mav_type", "", MAV_TYPES)

    body = check.table(data, "body", "")
    check.no_unknown_keys(body, _BODY_KEYS, "body")
    mass_kg = check.number(body, "mass_kg", "body", positive=True)
    inertia = _parse_inertia(check, body)
    drag_lin = check.vector(body, "drag_linear_n_s_m", "body", 3, non_negative=True)
    drag_quad = check.vector(body, "drag_quadratic_n_s2_m2", "body", 3, non_negative=True)

    ground = check.table(data, "ground", "")
    check.no_unknown_keys(ground, _GROUND_KEYS, "ground")
    friction = check.number(ground, "friction_coefficient", "ground", non_negative=True)
    contacts = check.matrix(ground, "contact_points_frd_m", "ground", columns=3, min_rows=1)

    servos = _parse_servos(check, data)
    rotors = _parse_rotors(check, data, len(servos))
    channels = _parse_channels(check, data, len(rotors), len(servos))
    return Airframe(name=name, description=description, mav_type=mav_type, mass_kg=mass_kg,
                    inertia_frd_kg_m2=inertia, drag_linear_n_s_m=drag_lin,
                    drag_quadratic_n_s2_m2=drag_quad, friction_coefficient=friction,
                    contact_points_frd_m=contacts, rotors=rotors, servos=servos,
                    channels=channels, source=source)


# ----------------------------------------------------------------------------- sections

def _parse_inertia(check: _Checker, body: dict) -> np.ndarray:
    inertia = check.matrix(body, "inertia_frd_kg_m2", "body", columns=3, min_rows=3, max_rows=3)
    field = "body.inertia_frd_kg_m2"
    asymmetry = float(np.max(np.abs(inertia - inertia.T)))
    if asymmetry > 1e-12 * max(1.0, float(np.max(np.abs(inertia)))):
        check.fail(field, f"must be symmetric (largest |I - I^T| = {asymmetry:g} kg m^2)")
    eigenvalues = np.linalg.eigvalsh(inertia)
    if eigenvalues[0] <= 0.0:
        check.fail(field, f"must be positive definite (eigenvalues {eigenvalues.tolist()} kg m^2)")
    e = np.sort(eigenvalues)
    if e[0] + e[1] < e[2] * (1.0 - 1e-9):
        check.fail(field, f"principal moments {e.tolist()} violate the triangle inequality "
                          "(no rigid body has them)")
    return frozen(inertia)


def _parse_servos(check: _Checker, data: dict) -> tuple[Servo, ...]:
    servos = []
    for i, row in enumerate(check.array_of_tables(data, "servos", required=False)):
        ctx = f"servos[{i}]"
        check.no_unknown_keys(row, _SERVO_KEYS, ctx)
        name = check.string(row, "name", ctx)
        axis = check.unit_vector(row, "tilt_axis_frd", ctx)
        min_rad = check.number(row, "min_rad", ctx)
        max_rad = check.number(row, "max_rad", ctx)
        if not min_rad < max_rad:
            check.fail(f"{ctx}.max_rad", f"must be greater than min_rad ({max_rad} <= {min_rad})")
        if max(abs(min_rad), abs(max_rad)) > math.pi:
            check.fail(f"{ctx}.min_rad", "servo limits must lie within [-pi, pi] rad")
        rate = check.number(row, "rate_rad_s", ctx, positive=True)
        servos.append(Servo(name, axis, min_rad, max_rad, rate))
    return tuple(servos)


def _parse_rotors(check: _Checker, data: dict, n_servos: int) -> tuple[Rotor, ...]:
    rotors = []
    for ctx, row in check.rows_with_defaults(data, "rotors", "rotor_defaults", _ROTOR_KEYS,
                                             _ROTOR_DEFAULTABLE):
        spin = check.integer(row, "spin", ctx)
        if spin not in (-1, 1):
            check.fail(f"{ctx}.spin", f"must be +1 or -1, got {spin}")
        servo = None
        if "servo" in row:
            servo = check.integer(row, "servo", ctx)
            if not 0 <= servo < n_servos:
                check.fail(f"{ctx}.servo", f"servo index {servo} out of range "
                                           f"(the file defines {n_servos} servos)")
        rotors.append(Rotor(
            name=check.string(row, "name", ctx),
            position_frd_m=check.vector(row, "position_frd_m", ctx, 3),
            axis_frd=check.unit_vector(row, "axis_frd", ctx),
            spin=spin,
            kf_n_s2=check.number(row, "kf_n_s2", ctx, positive=True),
            km_nm_s2=check.number(row, "km_nm_s2", ctx, non_negative=True),
            w_max_rad_s=check.number(row, "w_max_rad_s", ctx, positive=True),
            tau_up_s=check.number(row, "tau_up_s", ctx, positive=True),
            tau_down_s=check.number(row, "tau_down_s", ctx, positive=True),
            inertia_kg_m2=check.number(row, "inertia_kg_m2", ctx, non_negative=True),
            inplane_drag_n_s2_m=check.number(row, "inplane_drag_n_s2_m", ctx, non_negative=True,
                                             missing=0.0),
            servo=servo))
    return tuple(rotors)


def _parse_channels(check: _Checker, data: dict, n_rotors: int,
                    n_servos: int) -> tuple[Channel, ...]:
    channels = []
    seen_index: dict[int, int] = {}
    seen_target: dict[tuple[str, int], int] = {}
    for i, row in enumerate(check.array_of_tables(data, "channels", required=True)):
        ctx = f"channels[{i}]"
        check.no_unknown_keys(row, _CHANNEL_KEYS, ctx)
        index = check.integer(row, "index", ctx)
        if not 0 <= index < N_CONTROL_CHANNELS:
            check.fail(f"{ctx}.index", f"{index} out of range 0..{N_CONTROL_CHANNELS - 1}")
        if index in seen_index:
            check.fail(f"{ctx}.index", f"duplicate channel {index} "
                                       f"(also channels[{seen_index[index]}])")
        seen_index[index] = i
        kind = check.choice(row, "kind", ctx, CHANNEL_KINDS)
        target = check.integer(row, "target", ctx)
        limit = n_rotors if kind == "motor" else n_servos
        if not 0 <= target < limit:
            check.fail(f"{ctx}.target", f"{kind} index {target} out of range "
                                        f"(the file defines {limit} {kind}s)")
        if (kind, target) in seen_target:
            check.fail(f"{ctx}.target", f"{kind} {target} is already driven by "
                                        f"channels[{seen_target[(kind, target)]}]")
        seen_target[(kind, target)] = i
        channels.append(Channel(index, kind, target))
    for r in range(n_rotors):
        if ("motor", r) not in seen_target:
            check.fail("channels", f"rotor {r} has no motor channel")
    return tuple(channels)


# ----------------------------------------------------------------------------- checking

class _Checker(TomlFieldReader):
    """Typed field access that raises AirframeError naming the source and the field."""

    error_type = AirframeError
    table_type = dict

    def _as_number(self, value: Any, field: str, positive: bool = False,
                   non_negative: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(field, f"must be a number, got {value!r}")
        number = float(value)
        if not math.isfinite(number):
            self.fail(field, f"must be finite, got {number}")
        if positive and number <= 0.0:
            self.fail(field, f"must be positive, got {number}")
        if non_negative and number < 0.0:
            self.fail(field, f"must not be negative, got {number}")
        return number

    def matrix(self, table: dict, key: str, ctx: str, columns: int, min_rows: int,
               max_rows: int | None = None) -> np.ndarray:
        field = self._path(ctx, key)
        value = self._get(table, key, ctx)
        rows_ok = isinstance(value, list) and len(value) >= min_rows and (
            max_rows is None or len(value) <= max_rows)
        if not rows_ok or not all(isinstance(r, list) and len(r) == columns for r in value):
            shape = f"{min_rows}" if max_rows == min_rows else f"at least {min_rows}"
            self.fail(field, f"must be a list of {shape} rows of {columns} numbers, got {value!r}")
        numbers = [[self._as_number(v, field) for v in row] for row in value]
        return frozen(np.array(numbers, dtype=np.float64))
