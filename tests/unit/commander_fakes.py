"""Plain-data stand-ins for the flight core, for commander and navigator unit tests.

FakeCore exposes what the commander reads (estimate, outputs.collective_thrust, params,
reset_control). PointMassVehicle is a kinematic vehicle that follows a Setpoint the way a
well-tuned position/velocity cascade would (first-order velocity response), sits on flat
ground at home altitude, and winds its thrust down while pushed into the ground; it is what
"the flight core + physics" look like to the commander in these tests.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.airframe import load_autopilot_airframe
from autopilot.control.allocation import Allocator
from autopilot.estimator.estimate import Estimate, EstimatorFlags, TestRatios
from autopilot.estimator.local_frame import LocalOrigin

HOME = LocalOrigin(47.397742, 8.545594, 488.0)   # PX4 SITL default home (Zurich)
GRAVITY_M_S2 = 9.80665
THR_HOVER = 0.5
THR_MIN = 0.12
THR_IDLE = 0.10
DT_US = 4000                                      # 250 Hz, the HIL_SENSOR rate


def healthy_flags(**overrides) -> EstimatorFlags:
    values = dict(gyro_ok=True, accel_ok=True, mag_ok=True, baro_ok=True, gps_ok=True, attitude_ok=True,
                  velocity_ok=True, position_xy_ok=True, position_z_ok=True, position_ok=True, converged=True)
    values.update(overrides)
    return EstimatorFlags(**values)


@dataclass
class FakeOutputs:
    collective_thrust: float = 0.0


class PointMassVehicle:
    """Kinematic vehicle on flat ground (NED down = 0 at ground level, home at the origin)."""

    VEL_TAU_S = 0.3          # velocity response time constant
    POS_GAIN_1_S = 1.0       # position error -> velocity command
    THRUST_UNWIND_PER_S = 0.15  # thrust drop per second while pushed into the ground

    def __init__(self) -> None:
        self.pos_ned_m = np.zeros(3)
        self.vel_ned_m_s = np.zeros(3)
        self.accel_ned_m_s2 = np.zeros(3)
        self.yaw_rad = 0.0
        self.roll_rad = 0.0      # attitude the estimate reports (a vehicle lying tilted)
        self.pitch_rad = 0.0
        self.thrust = 0.0
        self.on_ground = True

    def step(self, dt_s: float, setpoint, armed: bool) -> None:
        if not armed:
            self.thrust = 0.0
            self._ground_or_fall(dt_s, powered=False)
            return
        if setpoint.idle:
            self.thrust = THR_IDLE
            self._ground_or_fall(dt_s, powered=False)
            return
        pos, vel = self.pos_ned_m.tolist(), self.vel_ned_m_s.tolist()   # scalars: 250 Hz in every test
        v_cmd = [0.0, 0.0, 0.0]
        for i, (p, v) in enumerate(zip(setpoint.pos_ned_m.tolist(), setpoint.vel_ned_m_s.tolist())):
            ff = 0.0 if math.isnan(v) else v
            v_cmd[i] = ff + self.POS_GAIN_1_S * (p - pos[i]) if not math.isnan(p) else ff
        v_cmd[2] = min(v_cmd[2], _or(setpoint.max_descent_m_s, 1.5))
        v_cmd[2] = max(v_cmd[2], -_or(setpoint.max_climb_m_s, 3.0))
        xy = math.hypot(v_cmd[0], v_cmd[1])
        lim = _or(setpoint.max_speed_xy_m_s, 12.0)
        if xy > lim:
            v_cmd[0], v_cmd[1] = v_cmd[0] * lim / xy, v_cmd[1] * lim / xy
        if not math.isnan(setpoint.yaw_rad):
            self.yaw_rad = setpoint.yaw_rad
        if self.on_ground and v_cmd[2] >= 0.0:       # pushed into the ground
            self.thrust = max(THR_MIN, min(self.thrust, THR_HOVER) - self.THRUST_UNWIND_PER_S * dt_s)
            self.vel_ned_m_s[:] = 0.0
            self.accel_ned_m_s2[:] = 0.0
            return
        gain = min(1.0, dt_s / self.VEL_TAU_S)
        new_vel = [v + (c - v) * gain for v, c in zip(vel, v_cmd)]
        self.thrust = THR_HOVER - (new_vel[2] - vel[2]) / dt_s / GRAVITY_M_S2 * THR_HOVER
        self.on_ground = False
        self.vel_ned_m_s[:] = new_vel
        self.pos_ned_m[:] = [p + v * dt_s for p, v in zip(pos, new_vel)]
        self.accel_ned_m_s2 = np.array([(n - o) / dt_s for n, o in zip(new_vel, vel)])
        self._touch_ground()

    def _ground_or_fall(self, dt_s: float, powered: bool) -> None:
        if self.on_ground:
            self.vel_ned_m_s[:] = 0.0
            self.accel_ned_m_s2[:] = 0.0
            return
        self.accel_ned_m_s2 = np.array([0.0, 0.0, GRAVITY_M_S2])
        self.vel_ned_m_s[2] += GRAVITY_M_S2 * dt_s
        self.pos_ned_m += self.vel_ned_m_s * dt_s
        self._touch_ground()

    def _touch_ground(self) -> None:
        if self.pos_ned_m[2] >= 0.0:
            self.pos_ned_m[2] = 0.0
            self.vel_ned_m_s[:] = 0.0
            self.accel_ned_m_s2[:] = 0.0
            self.on_ground = True


class FakeCore:
    """What the commander sees of FlightCore, driven by a PointMassVehicle."""

    def __init__(self, flags: EstimatorFlags | None = None) -> None:
        self.needs_gps = True        # FlightCore.needs_gps: False when flying on ground truth
        self.vehicle = PointMassVehicle()
        self.flags = flags if flags is not None else healthy_flags()
        self.position_known = True
        self.outputs = FakeOutputs()
        self.params = {"MPC_THR_HOVER": THR_HOVER, "MPC_THR_MIN": THR_MIN}
        self.reset_count = 0
        self.airframe = load_autopilot_airframe("quad_x")   # the motor-failure detector's geometry
        self.allocator = Allocator(self.airframe)
        self.failed_motors: tuple[int, ...] = ()

    def set_failed_motors(self, rotors) -> None:
        """FlightCore.set_failed_motors (CA_FAILURE_MODE 1), recorded."""
        self.failed_motors = tuple(rotors)

    def set_in_air(self, in_air: bool) -> None:
        """FlightCore.set_in_air (the estimator's in-flight checks), recorded."""
        self.in_air = bool(in_air)

    @property
    def estimate(self) -> Estimate:
        v = self.vehicle
        known = self.position_known
        nan3 = np.full(3, np.nan)
        lat, lon, alt = HOME.to_geodetic(v.pos_ned_m) if known else (math.nan, math.nan, math.nan)
        return Estimate(
            t_us=0, q_ned_frd=np.array([math.cos(v.yaw_rad / 2), 0.0, 0.0, math.sin(v.yaw_rad / 2)]),
            roll_rad=v.roll_rad, pitch_rad=v.pitch_rad, yaw_rad=v.yaw_rad, omega_frd_rad_s=np.zeros(3),
            pos_ned_m=v.pos_ned_m.copy() if known else nan3, vel_ned_m_s=v.vel_ned_m_s.copy(),
            accel_ned_m_s2=v.accel_ned_m_s2.copy(), lat_deg=lat, lon_deg=lon, alt_m=alt,
            origin=HOME if known else None, gyro_bias_frd_rad_s=np.zeros(3),
            accel_bias_ned_m_s2=np.zeros(3), baro_offset_m=0.0, pos_std_ned_m=np.full(3, 0.3),
            vel_std_ned_m_s=np.full(3, 0.1), tilt_std_rad=0.01, yaw_std_rad=0.02, flags=self.flags,
            test_ratios=TestRatios(0.1, 0.1, 0.1, 0.1, 0.1))

    @property
    def state(self) -> Estimate:
        """The live view the real core offers (here the same values as the snapshot)."""
        return self.estimate

    @property
    def collective_thrust(self) -> float:
        return self.outputs.collective_thrust

    def reset_control(self) -> None:
        self.reset_count += 1

    def step(self, t_us_dt: int, setpoint, armed: bool) -> None:
        self.vehicle.step(t_us_dt * 1e-6, setpoint, armed)
        self.outputs.collective_thrust = self.vehicle.thrust


class FakePack:
    """A battery whose level a test sets: remaining fraction and the MAV_BATTERY_CHARGE_STATE of it."""

    def __init__(self, remaining: float = 1.0, charge_state: int = 1, connected: bool = True) -> None:
        self.remaining = remaining
        self.charge_state = charge_state
        self.connected = connected

    def set(self, remaining: float, charge_state: int) -> None:
        self.remaining, self.charge_state = remaining, charge_state


class Recorder:
    """EventBus subscriber keeping every event."""

    def __init__(self) -> None:
        self.events = []

    def __call__(self, event) -> None:
        self.events.append(event)

    def texts(self, kind: str | None = None) -> list[str]:
        return [e.text for e in self.events if kind is None or e.kind == kind]


def _or(value: float, default: float) -> float:
    return default if math.isnan(value) else value


class Rig:
    """Commander + navigator + FakeCore + EventBus on a 250 Hz simulation clock (plans: a plan
    source for fences and rally points, tests/plan_fakes.py)."""

    def __init__(self, overrides: dict[str, float] | None = None, flags: EstimatorFlags | None = None,
                 gps_fix_type: int = 3, plans=None, events=None, mission_progress=None,
                 params=None, battery=None) -> None:
        """plans: the plan source the commander reads; events: the EventBus to use (a MAVLink
        test bench's, so its STATUSTEXT carry the commander's events); a new one by default;
        mission_progress: the MissionProgress for AUTO.MISSION; params: the parameter table
        (a ParamStore, whose changes the commander hears); DefaultParams(overrides) by default;
        battery: what the battery failsafe reads (.connected, .charge_state, .remaining; FakePack),
        None: no battery."""
        from autopilot.commander.state_machine import Commander
        from autopilot.commander.params import DefaultParams
        from autopilot.events import EventBus
        from autopilot.navigator.navigator import Navigator

        self.params = params if params is not None else DefaultParams(overrides)
        self.core = FakeCore(flags)
        self.events = events if events is not None else EventBus()
        self.recorder = Recorder()
        self.events.subscribe(self.recorder)
        self.nav = Navigator()
        self.t_us = 0
        self.wall_s = 0.0            # the wall clock the commander reads: it keeps pace with sim time
        self.wall_per_sim_s = 1.0    # unless a test runs the rig faster (< 1) or slower than real time
        self.cmd = Commander(self.core, self.params, self.nav, self.events, plans, mission_progress,
                             wall_clock=lambda: self.wall_s, battery=battery)
        self.gps_fix_type = gps_fix_type

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.t_us += DT_US
            self.wall_s += DT_US / 1e6 * self.wall_per_sim_s
            if self.gps_fix_type >= 0 and self.t_us % 100_000 == 0:
                self.cmd.note_gps_fix(self.t_us, self.gps_fix_type)
            self.cmd.update(self.t_us)
            self.core.step(DT_US, self.cmd.setpoint, self.cmd.armed)

    def run_s(self, seconds: float) -> None:
        self.step(int(round(seconds * 1e6 / DT_US)))

    def run_until(self, predicate, max_s: float) -> float:
        """Step until predicate() is true; returns the simulation time it took (s), or raises."""
        t0 = self.t_us
        while not predicate():
            if self.t_us - t0 > max_s * 1e6:
                raise AssertionError(
                    f"condition not met within {max_s} s sim time; mode {self.cmd.mode_name}, "
                    f"phase {self.nav.phase}, pos {self.core.vehicle.pos_ned_m}, armed {self.cmd.armed}, "
                    f"events {self.recorder.texts()[-8:]}")
            self.step()
        return (self.t_us - t0) / 1e6

    @property
    def altitude_m(self) -> float:
        return -float(self.core.vehicle.pos_ned_m[2])

    def ready(self) -> "Rig":
        """Run until home is set and the checks can pass (GPS fixes flowing)."""
        self.run_until(lambda: self.cmd.home is not None, 2.0)
        self.run_s(0.2)
        return self
