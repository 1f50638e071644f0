"""The demo flight (`sitl demo`, gcs_scripts.takeoff_hover_land) flown in process by the
commander, measured as the demo measures it.

Steps, as the script commands them over MAVLink: wait for the arming checks -> ARM_AFTER_READY_S
later (the stack's ready line, then the script connecting, in sim time) arm -> take off
to ALT_M above home at once (AUTO.TAKEOFF) -> wait until the estimate is within the script's
tolerance of the target -> hover HOVER_S -> land where the vehicle is (AUTO.LAND) -> wait for
the automatic disarm. The figures are fleet.flight_metrics' on the simulator's ground truth, with
the step times of this flight; the bounds are fleet.flight_metrics' own.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from closed_loop_harness import SENSOR_PERIOD_US
from commander_flight import Flight
from gcs_scripts.actions import AUTO_DISARM_TIMEOUT_S
from gcs_scripts.takeoff_hover_land import LAND_MARGIN_S, LAND_SPEED_BOUND_M_S
from fleet.flight_metrics import FlightMetrics, StepTimes, compute_flight_metrics

ALT_M = 10.0
HOVER_S = 10.0
CHECKS_TIMEOUT_S = 60.0         # the script's wait for a position estimate and arming
# `sitl demo` at --speed 0 arms 2.0 s of sim time after its autopilot's checks pass (its log: checks
# pass at 10.0 s, as here, "arming" at 12.03 s): the wall time the launcher and the script take to
# see the ready status and connect. Arming at the very moment the checks pass gives a horizontal
# hover RMS of 0.41 m on every airframe (the position estimate is still settling), 1-4 s later
# 0.11-0.21 m.
ARM_AFTER_READY_S = 2.0
REACHED_TOLERANCE_M = 0.5       # gcs_scripts.actions.takeoff: "reached" within 0.5 m (its estimate)
TAKEOFF_TIMEOUT_S = 40.0        # gcs_scripts.actions.takeoff's wait
LAND_TIMEOUT_S = ALT_M / LAND_SPEED_BOUND_M_S + LAND_MARGIN_S + AUTO_DISARM_TIMEOUT_S


@dataclass(frozen=True)
class MeasuredFlight:
    airframe: str
    wind_ned_m_s: tuple[float, float, float]
    metrics: FlightMetrics
    disarmed: bool
    events: tuple[str, ...]

    def report(self) -> str:
        return (f"{self.airframe}, wind {self.wind_ned_m_s} m/s: " + "; ".join(self.metrics.lines())
                + f"; disarmed after landing: {'yes' if self.disarmed else 'no'}")


def _height_above_home_m(f: Flight) -> float:
    """What the script watches: the estimate's height above home (GLOBAL_POSITION_INT relative_alt)."""
    return float(f.cmd.home.pos_ned_m[2] - f.loop.core.estimate.pos_ned_m[2])


def fly_takeoff_hover_land(airframe: str, wind_ned_m_s=(0.0, 0.0, 0.0), seed: int = 0) -> MeasuredFlight:
    """seed: of the sensor noise; 0 is `sitl run`'s default, so the flight is the stack's."""
    f = Flight(airframe_name=airframe, wind_ned_m_s=wind_ned_m_s, seed=seed)
    f.until(lambda: f.cmd.home is not None and f.cmd.status.checks_ok, CHECKS_TIMEOUT_S, "arming checks pass")
    f.run(ARM_AFTER_READY_S)
    assert f.cmd.request_arm().ok, f.log[-3:]
    takeoff_command_s = f.t_s
    assert f.cmd.request_takeoff_above_home(ALT_M).ok, f.log[-3:]
    f.until(lambda: abs(_height_above_home_m(f) - ALT_M) <= REACHED_TOLERANCE_M, TAKEOFF_TIMEOUT_S,
            f"{ALT_M:g} m above home")
    hover_start_s = f.t_s
    f.run(HOVER_S)
    hover_end_s = land_command_s = f.t_s
    assert f.cmd.request_land().ok, f.log[-3:]
    try:
        f.until(lambda: not f.cmd.armed, LAND_TIMEOUT_S, "the automatic disarm after landing")
    except AssertionError:
        pass                                   # reported as disarmed=False with the figures
    log = f.loop.log
    # each row holds the truth the step started from, stamped with the time after the step
    t_s = np.asarray(log.t_s) - SENSOR_PERIOD_US / 1e6
    steps = StepTimes(takeoff_command_s, hover_start_s, hover_end_s, land_command_s)
    metrics = compute_flight_metrics(t_s, np.asarray(log.pos), steps, ALT_M, "ground truth (in process)")
    return MeasuredFlight(airframe, tuple(wind_ned_m_s), metrics, not f.cmd.armed,
                          tuple(text for _, text in f.log))
