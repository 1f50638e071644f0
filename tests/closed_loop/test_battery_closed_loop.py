"""The battery in closed loop (commander + navigator + flight core on the simulator's physics and
sensors, default noise, in process, the battery drawn by the motor commands as in the app).

Flight: converge -> arm -> take off to 10 m -> reposition 20 m north -> hold there while the pack
drains -> at the critical level the battery failsafe (COM_LOW_BAT_ACT 3) returns -> land at home.
The drain is shortened (SIM_BAT_DRAIN: a full pack would last 150 s of hover) and the critical and
emergency levels set apart (BAT_CRIT_THR 0.25, BAT_EMERGEN_THR 0.03, within PX4's ranges) so the
return, ~25 s of flight, ends before the emergency level would land the vehicle where it is.

Figures, from ground truth: the electrical power of the hold against the hover power the model
computes from the airframe (autopilot/rotor_power.py), the time from the critical level to the
Return, the landing distance from home.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from autopilot.battery import CHARGE_STATE_CRITICAL
from autopilot.commander.params import LOW_BAT_ACT_RETURN_OR_LAND
from autopilot.rotor_power import air_density_kg_m3
from commander_flight import Flight
from fleet.flight_metrics import CALM_AIR_BOUNDS

TAKEOFF_M = 10.0
NORTH_M = 20.0
OVERRIDES = {
    "COM_LOW_BAT_ACT": LOW_BAT_ACT_RETURN_OR_LAND,
    "SIM_BAT_DRAIN": 150.0,       # s: a full pack lasts 150 s of hover
    "BAT_LOW_THR": 0.3,
    "BAT_CRIT_THR": 0.25,
    "BAT_EMERGEN_THR": 0.03,
    "RTL_RETURN_ALT": TAKEOFF_M,  # return at the hold's height (no climb to PX4's 60 m)
    "RTL_DESCEND_ALT": TAKEOFF_M,
}
POWER_TOLERANCE = 0.10            # brief: current x voltage within ~10 % of the computed hover power
POWER_WINDOW_S = 10.0             # of the hold, after it settled
SETTLE_S = 3.0
REACTION_MAX_S = 0.05             # the level is seen at the next 50 Hz battery update, acted on at the next
                                  # 50 Hz commander step: two 20 ms periods plus one sensor step
LAND_ERROR_M = CALM_AIR_BOUNDS.landing_distance_m   # 0.5 m from home, ground truth


@dataclass(frozen=True)
class BatteryFlight:
    hold_power_w: float            # mean voltage x current over POWER_WINDOW_S of the hold
    hover_power_w: float           # the model's hover power at the hold's air density
    critical_s: float              # sim time the pack first reported CRITICAL
    return_s: float                # sim time of "Mode AUTO.RTL"
    failsafe_text: str             # the announcement
    status_failsafe: str | None    # VehicleStatus.failsafe while returning
    remaining_at_landing: float    # 0..1
    landing_error_m: float         # truth, horizontal distance from home at the end
    modes: tuple[str, ...]         # modes in the order they were entered after the hold

    def report(self) -> str:
        return (f"hold {self.hold_power_w:.1f} W vs hover model {self.hover_power_w:.1f} W "
                f"({100 * (self.hold_power_w / self.hover_power_w - 1):+.1f} %); critical at {self.critical_s:.2f} s, "
                f"Return {1000 * (self.return_s - self.critical_s):.0f} ms later ({self.failsafe_text!r}, status "
                f"{self.status_failsafe!r}); landed {self.landing_error_m:.2f} m from home with "
                f"{100 * self.remaining_at_landing:.1f} % left; modes {' > '.join(self.modes)}")


@lru_cache(maxsize=None)
def flown() -> BatteryFlight:
    f = Flight(OVERRIDES)
    f.wait_ready()
    home_truth = f.loop.truth().pos_ned_m.copy()          # resting on the ground, where it arms
    f.take_off(TAKEOFF_M)
    target = f.loop.core.estimate.pos_ned_m + np.array([NORTH_M, 0.0, 0.0])
    lat, lon, _ = f.loop.core.estimate.origin.to_geodetic(target)
    assert f.cmd.request_reposition(lat, lon).ok
    f.until(lambda: f.cmd.status.nav_phase == "hold", 15.0, "reposition reached")
    f.run(SETTLE_S)

    power, critical_s = [], math.nan
    for _ in range(int(POWER_WINDOW_S * 250)):
        f.step()
        power.append(f.battery.voltage_v * f.battery.current_a)
    hover_w = f.battery.hover_power_w(air_density_kg_m3(f.loop.core.state.alt_m))

    modes, t_hold = [f.cmd.mode_name], f.t_s
    status_failsafe = None
    while f.cmd.armed:
        if f.t_s - t_hold > 200.0:
            raise AssertionError(f"not landed within 200 s of the hold: {f.battery.remaining:.3f} left, mode "
                                 f"{f.cmd.mode_name}, events {f.log[-6:]}")
        f.step()
        if math.isnan(critical_s) and f.battery.charge_state >= CHARGE_STATE_CRITICAL:
            critical_s = f.t_s
        if f.cmd.mode_name != modes[-1]:
            modes.append(f.cmd.mode_name)
        if f.cmd.mode_name == "AUTO.RTL" and status_failsafe is None:
            status_failsafe = f.cmd.status.failsafe
    return_s = f.event_time("Mode AUTO.RTL", t_hold)
    announcement = next((text for t, text in f.log if text.startswith("Failsafe: critical battery")), "")
    end = f.loop.truth().pos_ned_m
    return BatteryFlight(
        hold_power_w=float(np.mean(power)), hover_power_w=hover_w, critical_s=critical_s,
        return_s=math.nan if return_s is None else return_s, failsafe_text=announcement,
        status_failsafe=status_failsafe, remaining_at_landing=f.battery.remaining,
        landing_error_m=float(np.hypot(*(end - home_truth)[:2])), modes=tuple(modes))


def test_hold_draws_the_hover_power_of_the_airframe():
    f = flown()
    print(f"\n{f.report()}")
    assert abs(f.hold_power_w / f.hover_power_w - 1.0) <= POWER_TOLERANCE, f.report()


def test_critical_battery_returns_and_lands_at_home():
    f = flown()
    print(f"\n{f.report()}")
    assert f.failsafe_text.endswith("returning") and f.status_failsafe == "Battery critical", f.report()
    assert 0.0 <= f.return_s - f.critical_s <= REACTION_MAX_S, f.report()
    assert f.modes[:2] == ("AUTO.LOITER", "AUTO.RTL") and "AUTO.LAND" not in f.modes, \
        f"the return must end before the emergency level lands it in place: {f.report()}"
    assert f.landing_error_m <= LAND_ERROR_M, f.report()
    assert f.remaining_at_landing >= OVERRIDES["BAT_EMERGEN_THR"], f.report()
