"""The commander + navigator flying the real flight core on the simulator's physics and sensors
in process (closed_loop_harness, no sockets), as the app runs them: commander.update, then the
core's sensor step and control, then physics, then the battery model (drawn by the motor commands
just flown, at 50 Hz, as autopilot/app.py). Times are simulation time; `log` keeps every
event as (t_s, text); `plans` is an optional plan source (tests/plan_fakes.py, or a PlanStore
made on the `events` bus handed in), `mission_progress` the MissionProgress AUTO.MISSION reports
to (a mission needs both)."""
from __future__ import annotations

from autopilot.airframe import load_autopilot_airframe
from autopilot.wiring import make_battery, route_fault_changes
from autopilot.commander.state_machine import Commander
from autopilot.events import EventBus
from autopilot.params.definitions import all_param_defs
from autopilot.params.store import ParamStore
from autopilot.navigator.navigator import Navigator
from closed_loop_harness import ClosedLoop

STEPS_PER_S = 250          # HIL_SENSOR rate


class Flight:
    def __init__(self, overrides: dict | None = None, airframe_name: str = "quad_x",
                 wind_ned_m_s=(0.0, 0.0, 0.0), seed: int = 1, plans=None, mission_progress=None,
                 events: EventBus | None = None, sensor_params=None, wall_clock=None) -> None:
        """wall_clock: the commander's wall clock (monotonic s; None: the real one); a test of a
        timeout on both clocks passes one that follows the simulation (sim_wall_clock)."""
        airframe = load_autopilot_airframe(airframe_name)
        self.params = ParamStore(all_param_defs(), None, {**airframe.param_overrides, **(overrides or {})})
        self.loop = ClosedLoop(airframe_name, seed=seed, wind_ned_m_s=wind_ned_m_s, params=self.params.as_dict(),
                               sensor_params=sensor_params)
        self.events = EventBus() if events is None else events
        self.log: list[tuple[float, str]] = []
        self.events_seen: list[tuple[float, object]] = []       # (t_s, Event): severity and kind too
        self.events.subscribe(lambda e: self.log.append((self.t_s, e.text)))
        self.events.subscribe(lambda e: self.events_seen.append((self.t_s, e)))
        self.battery = make_battery(airframe, self.params)
        self.params.subscribe(lambda name, value: self.battery.apply_params(self.params))
        clock = {} if wall_clock is None else {"wall_clock": wall_clock}
        self.cmd = Commander(self.loop.core, self.params, Navigator(), self.events, plans, mission_progress,
                             battery=self.battery, **clock)
        route_fault_changes(self.loop.injection, self.battery, self.cmd)   # as autopilot/app.py

    @property
    def t_s(self) -> float:
        return self.loop.t_us / 1e6

    @property
    def alt_m(self) -> float:
        return -float(self.loop.truth().pos_ned_m[2])

    def step(self, setpoint=None) -> None:
        """One sensor step; the core flies the commander's setpoint, or `setpoint` when given
        (a test's own guidance: the commander still runs, its setpoint unused)."""
        loop, cmd = self.loop, self.cmd
        cmd.update(loop.t_us)
        if loop.t_us % 100_000 == 0:
            cmd.note_gps_fix(loop.t_us, 3)
        loop.armed = cmd.outputs_enabled
        t_us = loop.t_us
        loop.step(cmd.setpoint if setpoint is None else setpoint)
        self.battery.maybe_update(t_us, loop.controls, loop.armed, loop.core.state.alt_m)

    def until(self, predicate, max_s: float, what: str) -> float:
        t0 = self.t_s
        while not predicate():
            if self.t_s - t0 > max_s:
                raise AssertionError(f"{what} not within {max_s} s sim time; mode {self.cmd.mode_name}, "
                                     f"alt {self.alt_m:.2f} m, events {self.log[-6:]}")
            self.step()
        return self.t_s - t0

    def wait_ready(self, max_s: float = 60.0) -> float:
        """Until home is set and the arming checks pass; sim seconds it took."""
        return self.until(lambda: self.cmd.home is not None and self.cmd.status.checks_ok, max_s, "checks pass")

    def take_off(self, height_m: float, max_s: float = 20.0) -> None:
        """Once ready: arm, take off height_m above home, until the takeoff completes (Hold)."""
        self.wait_ready()
        assert self.cmd.request_arm().ok, self.log[-3:]
        assert self.cmd.request_takeoff_above_home(height_m).ok, self.log[-3:]
        self.until(lambda: self.cmd.mode_name == "AUTO.LOITER", max_s, "takeoff complete")

    def event_time(self, text_prefix: str, after_s: float = -1.0) -> float | None:
        """Sim time of the first event starting with text_prefix at or after after_s."""
        return next((t for t, text in self.log if t >= after_s and text.startswith(text_prefix)), None)

    def run(self, seconds: float) -> None:
        for _ in range(int(round(seconds * STEPS_PER_S))):
            self.step()
