"""The autopilot's three clocks. It has no clock of its own: its time comes from the simulator.

- sim time: HIL_SENSOR.time_usec, echoed in each HIL_ACTUATOR_CONTROLS.
- flight time (t_us): sim time plus an offset that changes only when the simulator's time goes
  backwards or leaps by more than MAX_SIM_STEP_US (a restarted simulator), so the core, the
  commander and every MAVLink timestamp (time_boot_ms) see a monotonic clock that advances
  exactly as the simulation does: with one simulator, time_boot_ms == sim time / 1000. It is 0
  before the first HIL_SENSOR and stands still while the simulation does.
- schedule time: flight time plus the wall duration of the silent periods (the wait for the
  simulator at start, HIL outages). The MAVLink streams are scheduled in it, so they continue
  through a silent period (their timestamps standing still) and never run backwards.
"""
from __future__ import annotations

import logging

from contract.hil_timing import SENSOR_PERIOD_US

log = logging.getLogger("autopilot")   # the app's logger: these lines have always carried its name

MAX_SIM_STEP_US = 1_000_000       # a larger forward leap of sim time counts as a new simulation


class Clocks:
    """Flight time from each new sim time, and the schedule clock across silent periods."""

    def __init__(self, silent_since_wall: float) -> None:
        self.t_us = 0                     # flight time of the last iteration
        self.sim_t_last: int | None = None
        self.time_jumps = 0
        self.silent = True                # no HIL_SENSOR flowing: the schedule clock runs on wall time
        self._sim_offset_us = 0
        self._nominal_step_us = SENSOR_PERIOD_US
        self._schedule_offset_us = 0      # accumulated wall duration of silent periods (start, outages)
        self._silent_since_wall = silent_since_wall

    def advance(self, sim_t: int) -> int:
        """Flight time for a new HIL_SENSOR time (it becomes t_us)."""
        last = self.sim_t_last
        if last is not None:
            step = sim_t - last
            if 0 < step <= MAX_SIM_STEP_US:
                self._nominal_step_us = step
            else:
                self.time_jumps += 1
                self._sim_offset_us = self.t_us + self._nominal_step_us - sim_t
                log.warning("simulation time jumped from %.6f s to %.6f s (a new simulator?); the "
                            "autopilot's clock continues at %.6f s", last / 1e6, sim_t / 1e6,
                            (sim_t + self._sim_offset_us) / 1e6)
        self.sim_t_last = sim_t
        self.t_us = sim_t + self._sim_offset_us
        return self.t_us

    def schedule_us(self, now_wall: float | None) -> int:
        """Schedule time, microseconds (now_wall is read only while silent)."""
        if self.silent:
            return self.t_us + self._schedule_offset_us + int((now_wall - self._silent_since_wall) * 1e6)
        return self.t_us + self._schedule_offset_us

    def schedule_of(self, t_us: int) -> int:
        """Schedule time of a flight time while sensors flow."""
        return t_us + self._schedule_offset_us

    def go_silent(self, since_wall: float) -> None:
        """The link fell silent at since_wall (the last HIL_SENSOR's wall time)."""
        self.silent = True
        self._silent_since_wall = since_wall

    def end_silence(self, now_wall: float) -> None:
        """Sensors flow again: the schedule clock ran on wall time; keep it continuous from here."""
        self._schedule_offset_us += int((now_wall - self._silent_since_wall) * 1e6)
        self.silent = False

    def silent_for_s(self, now_wall: float) -> float:
        """Wall seconds since the link fell silent."""
        return now_wall - self._silent_since_wall
