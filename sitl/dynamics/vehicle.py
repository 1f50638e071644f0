"""`Vehicle`: the allocation-free Python face of the physics kernels.

    vehicle = Vehicle(load_airframe("quad_x"))          # resting level on the ground at home
    vehicle.step(0.001, w_cmd_rad_s, servo_cmd_rad, wind_ned_m_s)
    vehicle.step_n(4, 0.001, w_cmd_rad_s, servo_cmd_rad, wind_ned_m_s)
    truth = vehicle.truth()          # copies, to keep
    live = vehicle.truth_view()      # read-only views, refreshed in place (the loop's path)
    vehicle.set_rotor_faults(thrust_scale, stopped)   # damaged props, stopped motors (faults)

Commands are held over the step (n steps for step_n). Passing float64 numpy arrays (or None
for no servos / no wind) keeps a step free of allocation; other sequences are converted.
One step_n call is one IMU period: the truth's mean_* fields average over it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..airframe import Airframe
from ..environment import GRAVITY_M_S2
from . import layout as L
from .integrator import MAX_DT_S, N_RK_ROWS, step_vehicle
from .readout import fill_truth
from .rotor_drag import unit_drag_matrices

PHYSICS_DT_S = 0.001  # s: the default physics step (1 kHz)
_FLOAT64 = np.dtype(np.float64)  # native float64: the one dtype object such arrays carry


class Truth(NamedTuple):
    pos_ned_m: np.ndarray  # (3,) centre of mass, NED from home on the ground, m
    vel_ned_m_s: np.ndarray  # (3,) NED, m/s
    q_ned_frd: np.ndarray  # (4,) [w, x, y, z], rotates FRD vectors into NED
    omega_frd_rad_s: np.ndarray  # (3,) body rates, FRD
    specific_force_frd_m_s2: np.ndarray  # (3,) non-gravitational force / mass, ground included,
    #                                      at the end of the last step
    rotor_w_rad_s: np.ndarray  # (n_rotors,)
    servo_angle_rad: np.ndarray  # (n_servos,)
    on_ground: bool  # the ground carried load during the last step
    # What an IMU reports for the last step / step_n call (delta-velocity and delta-angle over
    # the call, divided by its duration); after reset(): the instantaneous values.
    mean_specific_force_frd_m_s2: np.ndarray  # (3,) FRD, m/s^2, ground impulses included
    mean_omega_frd_rad_s: np.ndarray  # (3,) FRD, rad/s


@dataclass(frozen=True)
class PhysicsParams:
    """Switches of the physics model (all on for simulation; tests turn parts off)."""
    gravity_m_s2: float = GRAVITY_M_S2  # down along NED z
    ground: bool = True  # ground plane at z = 0 NED
    drag: bool = True  # body drag and in-plane rotor drag from the airframe's coefficients
    gyroscopic: bool = True  # rotor angular momentum h: its gyroscopic torque
    # the rotors' -dh/dt reaction on the body (with gyroscopic): off by default until the flight
    # stack copes with the yaw kick of a stopping motor (docs/airframes.md, "Rotor inertia")
    rotor_reaction: bool = False
    # m above mean sea level of NED z = 0 (the home): body drag sees the ISA air density of the
    # altitude flown (0: sea level, the density the airframes' drag figures are given at)
    home_alt_m: float = 0.0


class VehicleError(ValueError):
    """A bad argument to Vehicle; the state is unchanged."""


def _body_array(airframe: Airframe, params: PhysicsParams) -> np.ndarray:
    body = np.zeros(L.N_BODY)
    inertia = np.asarray(airframe.inertia_frd_kg_m2, dtype=np.float64)
    body[L.B_MASS] = airframe.mass_kg
    body[L.B_INV_MASS] = 1.0 / airframe.mass_kg
    body[L.B_INERTIA:L.B_INERTIA + 9] = inertia.ravel()
    body[L.B_INV_INERTIA:L.B_INV_INERTIA + 9] = np.linalg.inv(inertia).ravel()
    body[L.B_DRAG_LIN:L.B_DRAG_LIN + 3] = airframe.drag_linear_n_s_m
    body[L.B_DRAG_QUAD:L.B_DRAG_QUAD + 3] = airframe.drag_quadratic_n_s2_m2
    body[L.B_GRAVITY] = params.gravity_m_s2
    body[L.B_FRICTION] = airframe.friction_coefficient
    body[L.B_GROUND_ON] = 1.0 if params.ground else 0.0
    body[L.B_GYRO_ON] = 1.0 if params.gyroscopic else 0.0
    body[L.B_ROTOR_REACTION_ON] = 1.0 if params.gyroscopic and params.rotor_reaction else 0.0
    body[L.B_DRAG_ON] = 1.0 if params.drag else 0.0
    body[L.B_HOME_ALT_M] = params.home_alt_m
    body[L.B_CONTACT_RADIUS] = float(np.max(np.linalg.norm(airframe.contact_points_frd_m, axis=1)))
    return body


def _rotor_table(airframe: Airframe) -> np.ndarray:
    table = np.zeros((len(airframe.rotors), L.N_ROTOR_COLS))
    for i, rotor in enumerate(airframe.rotors):
        table[i, L.R_POS:L.R_POS + 3] = rotor.position_frd_m
        table[i, L.R_AXIS:L.R_AXIS + 3] = rotor.axis_frd
        table[i, L.R_SPIN] = rotor.spin
        table[i, L.R_KF] = rotor.kf_n_s2
        table[i, L.R_KM] = rotor.km_nm_s2
        table[i, L.R_W_MAX] = rotor.w_max_rad_s
        table[i, L.R_TAU_UP] = rotor.tau_up_s
        table[i, L.R_TAU_DOWN] = rotor.tau_down_s
        table[i, L.R_INERTIA] = rotor.inertia_kg_m2
        table[i, L.R_INPLANE_DRAG] = rotor.inplane_drag_n_s2_m
        table[i, L.R_DRAG_UNIT:L.R_DRAG_UNIT + L.N_DRAG_MATRIX] = \
            unit_drag_matrices(rotor.axis_frd, rotor.position_frd_m)
        table[i, L.R_SERVO] = -1 if rotor.servo is None else rotor.servo
    return table


def _servo_table(airframe: Airframe) -> np.ndarray:
    table = np.zeros((len(airframe.servos), L.N_SERVO_COLS))
    for j, servo in enumerate(airframe.servos):
        table[j, L.V_AXIS:L.V_AXIS + 3] = servo.tilt_axis_frd
        table[j, L.V_MIN] = servo.min_rad
        table[j, L.V_MAX] = servo.max_rad
        table[j, L.V_RATE] = servo.rate_rad_s
    return table


def _vector(value, length: int, name: str) -> np.ndarray:
    """value as `length` finite float64; VehicleError naming `name` for anything else."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):          # text, None, ragged nesting ...
        array = None
    if array is None or array.shape != (length,) or not np.all(np.isfinite(array)):
        raise VehicleError(f"{name} must be {length} finite numbers, got {value!r}")
    return array


def _flags(value, length: int, name: str) -> np.ndarray:
    """value as `length` booleans (bool or numpy bool only: no numbers, no text); VehicleError
    naming `name` for anything else."""
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):          # ragged nesting ...
        array = None
    if array is None or array.dtype != np.bool_ or array.shape != (length,):
        raise VehicleError(f"{name} must be {length} booleans, got {value!r}")
    return array


class Vehicle:
    """Rigid-body multirotor state stepped in place by the numba kernels."""

    def __init__(self, airframe: Airframe, params: PhysicsParams | None = None) -> None:
        self.airframe = airframe
        self.params = PhysicsParams() if params is None else params
        self.n_rotors = len(airframe.rotors)
        self.n_servos = len(airframe.servos)
        n_points = airframe.contact_points_frd_m.shape[0]
        self._body = _body_array(airframe, self.params)
        self._rotors = _rotor_table(airframe)
        # the healthy rotors' kF, kM and w_max, which set_rotor_faults scales
        self._healthy_kf = self._rotors[:, L.R_KF].copy()
        self._healthy_km = self._rotors[:, L.R_KM].copy()
        self._healthy_w_max = self._rotors[:, L.R_W_MAX].copy()
        self._servos = _servo_table(airframe)
        self._contacts = np.ascontiguousarray(airframe.contact_points_frd_m, dtype=np.float64)
        self._state = np.zeros(L.N_RIGID + self.n_rotors + self.n_servos)
        self._lam = np.zeros((n_points, 3))
        self._out = np.zeros(L.N_OUT)
        # truth_view(): one buffer refreshed per call, read through read-only views
        self._truth_buf = np.zeros(L.T_ROTORS + self.n_rotors + self.n_servos)
        self._truth_rot = np.zeros((3, 3))
        self._view_airborne, self._view_on_ground = _truth_views(self._truth_buf, self.n_rotors)
        # kernel scratch, owned here so that a step allocates nothing
        self._wrench = np.zeros((L.N_STAGES, L.N_WRENCH))
        self._rk = np.zeros((N_RK_ROWS, L.N_RIGID))
        self._geom = np.zeros((n_points, 6))
        self._mat3 = np.zeros((2, 3, 3))
        self._vec3 = np.zeros((6, 3))
        self._backup = np.zeros(self._state.shape[0] + 3 * n_points)
        self._no_servo = np.zeros(0)
        self._no_wind = np.zeros(3)
        self.reset()

    # ------------------------------------------------------------------ state setting
    def reset(self, pos_ned_m=None, vel_ned_m_s=None, q_ned_frd=None, omega_frd_rad_s=None,
              rotor_w_rad_s=None, servo_angle_rad=None) -> None:
        """Set the state. Defaults: resting level on the ground at home, rotors and servos at 0.

        With the ground on, the default position puts the lowest contact point on z = 0 NED.
        """
        if pos_ned_m is None:
            rest = self.airframe.rest_height_m if self.params.ground else 0.0
            pos_ned_m = (0.0, 0.0, -rest)
        pos = _vector(pos_ned_m, 3, "pos_ned_m")
        vel_ned = _vector((0.0, 0.0, 0.0) if vel_ned_m_s is None else vel_ned_m_s, 3,
                          "vel_ned_m_s")
        q = _vector((1.0, 0.0, 0.0, 0.0) if q_ned_frd is None else q_ned_frd, 4, "q_ned_frd")
        norm = float(np.linalg.norm(q))
        if abs(norm - 1.0) > 1e-6:
            raise VehicleError(f"q_ned_frd must be a unit quaternion, has norm {norm:.9g}")
        q = q / norm
        omega = _vector((0.0, 0.0, 0.0) if omega_frd_rad_s is None else omega_frd_rad_s, 3,
                        "omega_frd_rad_s")
        rotor_w = _vector(np.zeros(self.n_rotors) if rotor_w_rad_s is None else rotor_w_rad_s,
                          self.n_rotors, "rotor_w_rad_s")
        w_max = self._healthy_w_max
        if np.any(rotor_w < 0.0) or np.any(rotor_w > w_max):
            raise VehicleError(f"rotor_w_rad_s must lie in [0, w_max], got {rotor_w.tolist()}")
        servo = _vector(np.zeros(self.n_servos) if servo_angle_rad is None else servo_angle_rad,
                        self.n_servos, "servo_angle_rad")
        if np.any(servo < self._servos[:, L.V_MIN]) or np.any(servo > self._servos[:, L.V_MAX]):
            raise VehicleError(f"servo_angle_rad outside the servo limits: {servo.tolist()}")
        rot = _rotation(q)
        s = self._state
        s[L.S_POS:L.S_POS + 3] = pos
        s[L.S_VEL:L.S_VEL + 3] = rot.T @ vel_ned
        s[L.S_QUAT:L.S_QUAT + 4] = q
        s[L.S_OMEGA:L.S_OMEGA + 3] = omega
        s[L.N_RIGID:L.N_RIGID + self.n_rotors] = rotor_w
        s[L.N_RIGID + self.n_rotors:] = servo
        self._lam[:] = 0.0
        out = self._out
        out[:] = 0.0
        on_ground = self.params.ground and self._lowest_point_z(pos, rot) >= -1e-9
        if on_ground:  # resting: the ground carries the weight, like an IMU on the pad reads
            out[L.O_SPECIFIC_FORCE:L.O_SPECIFIC_FORCE + 3] = \
                rot.T @ np.array([0.0, 0.0, -self.params.gravity_m_s2])
        out[L.O_ON_GROUND] = 1.0 if on_ground else 0.0
        out[L.O_MEAN_SPECIFIC_FORCE:L.O_MEAN_SPECIFIC_FORCE + 3] = \
            out[L.O_SPECIFIC_FORCE:L.O_SPECIFIC_FORCE + 3]
        out[L.O_MEAN_OMEGA:L.O_MEAN_OMEGA + 3] = omega

    def _lowest_point_z(self, pos: np.ndarray, rot: np.ndarray) -> float:
        return float(np.max(pos[2] + self._contacts @ rot[2]))

    # ------------------------------------------------------------------ rotor faults
    def set_rotor_faults(self, thrust_scale, stopped) -> None:
        """Damaged propellers and stopped motors, until the next call (reset() keeps them).

        thrust_scale: per rotor, 0..1, the fraction of its thrust kF w^2 left, applied to its
        drag torque kM w^2 in the same proportion (1: healthy). stopped: per rotor, true if its
        motor delivers no speed: the rotor spins down with its tau_down whatever the command,
        then gives no thrust, torque or momentum. Only the rotor table changes (kF, kM, w_max
        in place), so the step keeps its kernels and allocates nothing. VehicleError, nothing
        changed, for a wrong size, a scale outside 0..1 or not a number, a flag not a bool.
        """
        scale = _vector(thrust_scale, self.n_rotors, "thrust_scale")
        if np.any(scale < 0.0) or np.any(scale > 1.0):
            raise VehicleError(f"thrust_scale must lie in [0, 1], got {scale.tolist()}")
        stop = _flags(stopped, self.n_rotors, "stopped")
        table = self._rotors
        table[:, L.R_KF] = self._healthy_kf * scale
        table[:, L.R_KM] = self._healthy_km * scale
        table[:, L.R_W_MAX] = np.where(stop, 0.0, self._healthy_w_max)

    @property
    def rotor_thrust_scale(self) -> np.ndarray:
        """Per rotor, the fraction of its healthy thrust left (copy; set_rotor_faults)."""
        return self._rotors[:, L.R_KF] / self._healthy_kf

    @property
    def rotor_stopped(self) -> np.ndarray:
        """Per rotor, true while its motor is stopped (copy; set_rotor_faults)."""
        return self._rotors[:, L.R_W_MAX] == 0.0

    # ------------------------------------------------------------------ stepping
    def step(self, dt_s: float, w_cmd_rad_s, servo_cmd_rad=None, wind_ned_m_s=None) -> None:
        """Advance one step of dt_s seconds with the given rotor speed and servo commands."""
        self.step_n(1, dt_s, w_cmd_rad_s, servo_cmd_rad, wind_ned_m_s)

    def step_n(self, n: int, dt_s: float, w_cmd_rad_s, servo_cmd_rad=None,
               wind_ned_m_s=None) -> None:
        """Advance n steps of dt_s seconds each with the commands held (one kernel call)."""
        w_cmd = self._array(w_cmd_rad_s, "w_cmd_rad_s")
        servo_cmd = self._no_servo if servo_cmd_rad is None else \
            self._array(servo_cmd_rad, "servo_cmd_rad")
        wind = self._no_wind if wind_ned_m_s is None else self._array(wind_ned_m_s, "wind_ned_m_s")
        if type(n) is not int or n < 1:
            raise VehicleError(f"n must be a positive int, got {n!r}")
        status = step_vehicle(self._state, self._body, self._rotors, self._servos,
                              self._contacts, self._lam, w_cmd, servo_cmd, wind, float(dt_s), n,
                              self._wrench, self._rk, self._geom, self._mat3, self._vec3,
                              self._backup, self._out)
        if status != L.OK:
            raise VehicleError(f"{L.ERROR_TEXT[status]} (dt_s={dt_s!r}, MAX_DT_S={MAX_DT_S}, "
                               f"{self.n_rotors} rotors, {self.n_servos} servos)")

    @staticmethod
    def _array(value, name: str) -> np.ndarray:
        """value itself if it is already a 1-D contiguous float64 array, else a converted copy."""
        if type(value) is np.ndarray and value.dtype is _FLOAT64 and value.ndim == 1 \
                and value.flags.c_contiguous:
            return value
        try:
            array = np.ascontiguousarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise VehicleError(f"{name} must be a sequence of numbers, got {value!r}") from None
        if array.ndim != 1:
            raise VehicleError(f"{name} must be one-dimensional, got shape {array.shape}")
        return array

    # ------------------------------------------------------------------ reading
    def truth(self) -> Truth:
        """A snapshot of the state that later steps leave alone (its own arrays, writable)."""
        buf = np.empty_like(self._truth_buf)
        on_ground = bool(fill_truth(self._state, self._out, self._truth_rot, buf))
        return _truth_of(buf, self.n_rotors, on_ground)

    def truth_view(self) -> Truth:
        """The state now, without allocating: read-only views into one buffer of this vehicle
        that this call refreshes (one kernel call). The arrays change at the next truth_view();
        copy whatever must outlive that. Two Truth objects are reused (on the ground or not)."""
        if fill_truth(self._state, self._out, self._truth_rot, self._truth_buf):
            return self._view_on_ground
        return self._view_airborne

    @property
    def vel_frd_m_s(self) -> np.ndarray:
        """Velocity of the centre of mass in the body frame (copy), m/s."""
        return self._state[L.S_VEL:L.S_VEL + 3].copy()

    @property
    def ground_impulse_ned_n_s(self) -> np.ndarray:
        """Ground impulse on the body over the last step (copy), NED, N s."""
        return self._out[L.O_CONTACT_IMPULSE:L.O_CONTACT_IMPULSE + 3].copy()

    def lowest_point_z_m(self) -> float:
        """NED z of the lowest contact point (0 on the ground, negative above it), m."""
        q = self._state[L.S_QUAT:L.S_QUAT + 4]
        return self._lowest_point_z(self._state[L.S_POS:L.S_POS + 3], _rotation(q))


def _truth_of(buf: np.ndarray, n_rotors: int, on_ground: bool) -> Truth:
    """A Truth whose arrays are slices of buf (layout.py T_*)."""
    return Truth(
        pos_ned_m=buf[L.T_POS:L.T_POS + 3],
        vel_ned_m_s=buf[L.T_VEL_NED:L.T_VEL_NED + 3],
        q_ned_frd=buf[L.T_QUAT:L.T_QUAT + 4],
        omega_frd_rad_s=buf[L.T_OMEGA:L.T_OMEGA + 3],
        specific_force_frd_m_s2=buf[L.T_SPECIFIC_FORCE:L.T_SPECIFIC_FORCE + 3],
        rotor_w_rad_s=buf[L.T_ROTORS:L.T_ROTORS + n_rotors],
        servo_angle_rad=buf[L.T_ROTORS + n_rotors:],
        on_ground=on_ground,
        mean_specific_force_frd_m_s2=buf[L.T_MEAN_SPECIFIC_FORCE:L.T_MEAN_SPECIFIC_FORCE + 3],
        mean_omega_frd_rad_s=buf[L.T_MEAN_OMEGA:L.T_MEAN_OMEGA + 3],
    )


def _truth_views(buf: np.ndarray, n_rotors: int) -> tuple[Truth, Truth]:
    """(airborne, on the ground) Truths of the same read-only views into buf."""
    view = buf.view()
    view.flags.writeable = False
    airborne = _truth_of(view, n_rotors, False)
    return airborne, airborne._replace(on_ground=True)


def _rotation(q: np.ndarray) -> np.ndarray:
    """R(q) for q = [w, x, y, z]: FRD -> NED."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])
