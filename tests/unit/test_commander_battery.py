"""The battery failsafe and the battery arming check (commander/battery_failsafe.py), alone and in
the commander, with a pack whose level the test sets (PX4 failsafe.cpp fromBatteryWarningActParam,
batteryCheck.cpp)."""
from __future__ import annotations

import math

import pytest

from autopilot import events as ev
from autopilot.battery import CHARGE_STATE_CRITICAL as CRIT, CHARGE_STATE_EMERGENCY as EMERG, \
    CHARGE_STATE_LOW as LOW, CHARGE_STATE_OK as OK
from autopilot.commander import failsafes
from autopilot.commander.battery_failsafe import BatteryFailsafe, action_for
from autopilot.commander.params import PARAMS
from autopilot.commander.px4_modes import MAIN_AUTO, SUB_AUTO_LAND, SUB_AUTO_LOITER, SUB_AUTO_RTL
from autopilot.params.store import ParamStore
from commander_fakes import FakePack, Rig

HOLD, RTL, LAND = (MAIN_AUTO, SUB_AUTO_LOITER), (MAIN_AUTO, SUB_AUTO_RTL), (MAIN_AUTO, SUB_AUTO_LAND)
REACTION_STEPS = 2 * 5               # two commander steps (20 ms) of 4 ms sensor steps


@pytest.mark.parametrize("act, critical, emergency", [
    (0, None, None),
    (1, failsafes.RETURN, failsafes.RETURN),       # deprecated in PX4, still honoured
    (2, failsafes.LAND, failsafes.LAND),
    (3, failsafes.RETURN, failsafes.LAND),
])
def test_com_low_bat_act_per_level_as_px4(act, critical, emergency):
    assert action_for(LOW, act) is None
    assert action_for(CRIT, act) == critical and action_for(EMERG, act) == emergency


def _flying(pack: FakePack, act: int = 3) -> tuple[BatteryFailsafe, list]:
    fs = BatteryFailsafe(pack)
    responses = [fs.update(True, True, HOLD, True, act)]      # arming on a full pack: nothing to say
    assert responses == [None]
    return fs, responses


def test_each_level_answers_once_and_the_held_level_only_rises_while_armed():
    pack = FakePack()
    fs, _ = _flying(pack)
    pack.set(0.14, LOW)
    low = fs.update(True, True, HOLD, True, 3)
    assert low.action is None and low.severity == ev.WARNING and low.text.startswith("Low battery level, return advised")
    assert fs.update(True, True, HOLD, True, 3) is None, "the same level answers once"
    pack.set(0.06, CRIT)
    crit = fs.update(True, True, HOLD, True, 3)
    assert crit.action == failsafes.RETURN and crit.failsafe == "Battery critical" and crit.severity == ev.CRITICAL
    assert crit.text == "Failsafe: critical battery level (6.0 % remaining), returning", crit.text
    assert fs.update(True, True, RTL, True, 3) is None and fs.acting
    pack.set(0.5, OK)                         # SIM_BAT_MIN_PCT raised in flight: the held level stays
    assert fs.update(True, True, RTL, True, 3) is None and fs.level == CRIT
    pack.set(0.04, EMERG)
    emerg = fs.update(True, True, RTL, True, 3)
    assert emerg.action == failsafes.LAND and emerg.severity == ev.EMERGENCY and emerg.failsafe == "Battery emergency"
    fs.update(False, False, LAND, True, 3)    # disarmed: the level follows the pack again
    assert fs.level == EMERG and not fs.acting


def test_return_without_home_lands_and_no_return_over_a_landing():
    pack = FakePack()
    fs, _ = _flying(pack)
    pack.set(0.06, CRIT)
    assert fs.update(True, True, HOLD, False, 3).action == failsafes.LAND
    fs, _ = _flying(pack := FakePack())
    pack.set(0.06, CRIT)
    landing = fs.update(True, True, LAND, True, 3)
    assert landing.action is None and landing.text.startswith("Critical battery level, land now"), landing


def test_nothing_starts_on_the_ground_and_the_mode_flown_is_not_restarted():
    pack = FakePack()
    fs, _ = _flying(pack, act=2)
    pack.set(0.06, CRIT)
    assert fs.update(True, False, HOLD, True, 2).action is None          # armed on the ground
    fs, _ = _flying(pack := FakePack(), act=2)
    pack.set(0.06, CRIT)
    assert fs.update(True, True, HOLD, True, 2).action == failsafes.LAND
    pack.set(0.04, EMERG)
    again = fs.update(True, True, LAND, True, 2)
    assert again.action is None and again.text.startswith("Emergency battery level, land immediately"), again


def test_a_level_no_worse_than_at_arming_only_warns():
    pack = FakePack(0.06, CRIT)                  # a forced arming on a critical pack
    fs = BatteryFailsafe(pack)
    first = fs.update(True, True, HOLD, True, 3)
    assert first.action is None and first.text.startswith("Critical battery level"), first
    pack.set(0.04, EMERG)
    assert fs.update(True, True, HOLD, True, 3).action == failsafes.LAND


def test_arming_check_refuses_at_critical_and_below_com_arm_bat_min():
    pack = FakePack(0.14, LOW)
    fs = BatteryFailsafe(pack)
    assert fs.arming_check(-1.0).ok, "LOW only warns (PX4: arming check failure for no mode)"
    assert not fs.arming_check(0.2).ok and "COM_ARM_BAT_MIN 20 %" in fs.arming_check(0.2).message
    pack.set(0.06, CRIT)
    check = fs.arming_check(-1.0)
    assert not check.ok and check.message == "Low battery (6.0 % remaining, critical battery level)", check
    assert BatteryFailsafe(FakePack(0.0, EMERG, connected=False)).arming_check(0.5).ok, "no battery: nothing to check"
    assert BatteryFailsafe(None).arming_check(0.5).ok


# ------------------------------------------------------------------ in the commander
def _climbed(pack: FakePack, overrides: dict) -> Rig:
    rig = Rig(overrides, battery=pack).ready()
    assert rig.cmd.request_arm().ok, rig.recorder.texts()
    assert rig.cmd.request_takeoff_above_home(5.0).ok
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 15.0)
    return rig


def test_commander_returns_at_critical_and_lands_at_emergency():
    pack = FakePack()
    rig = _climbed(pack, {"COM_LOW_BAT_ACT": 3})
    pack.set(0.14, LOW)
    rig.step(REACTION_STEPS)
    assert rig.cmd.mode_name == "AUTO.LOITER" and rig.cmd.status.battery_warning == LOW
    assert any(t.startswith("Low battery level, return advised") for t in rig.recorder.texts("failsafe"))
    pack.set(0.06, CRIT)
    rig.step(REACTION_STEPS)
    st = rig.cmd.status
    assert rig.cmd.mode_name == "AUTO.RTL" and st.failsafe == "Battery critical" and st.battery_warning == CRIT, \
        rig.recorder.texts()[-4:]
    pack.set(0.04, EMERG)
    rig.step(REACTION_STEPS)
    assert rig.cmd.mode_name == "AUTO.LAND" and rig.cmd.status.failsafe == "Battery emergency", rig.recorder.texts()[-4:]
    rig.run_until(lambda: not rig.cmd.armed, 30.0)
    assert rig.cmd.status.failsafe is None, "a disarm ends the battery failsafe"


def test_a_ground_station_may_take_over_after_the_failsafe():
    pack = FakePack()
    rig = _climbed(pack, {"COM_LOW_BAT_ACT": 3})
    pack.set(0.06, CRIT)
    rig.step(REACTION_STEPS)
    assert rig.cmd.mode_name == "AUTO.RTL"
    assert rig.cmd.request_hold().ok
    rig.step(REACTION_STEPS)
    assert rig.cmd.mode_name == "AUTO.LOITER" and rig.cmd.status.failsafe is None, rig.recorder.texts()[-3:]


def test_com_low_bat_act_0_only_warns():
    pack = FakePack()
    rig = _climbed(pack, {})                     # PX4 default 0: warning
    for level, remaining in ((LOW, 0.14), (CRIT, 0.06), (EMERG, 0.04)):
        pack.set(remaining, level)
        rig.step(REACTION_STEPS)
    assert rig.cmd.mode_name == "AUTO.LOITER" and rig.cmd.status.failsafe is None
    texts = rig.recorder.texts("failsafe")
    assert [t.split(" (")[0] for t in texts[-3:]] == [
        "Low battery level, return advised", "Critical battery level, land now",
        "Emergency battery level, land immediately"], texts


def test_arming_refused_below_the_critical_level_with_the_reason():
    pack = FakePack(0.06, CRIT)
    rig = Rig(battery=pack).ready()
    result = rig.cmd.request_arm()
    assert not result.ok and result.reason == "Arming denied: battery: Low battery (6.0 % remaining, critical " \
                                              "battery level)", result
    assert not rig.cmd.status.checks_ok and not rig.cmd.armed
    pack.set(1.0, OK)
    rig.run_s(0.2)                               # the checks refresh at 10 Hz
    assert rig.cmd.request_arm().ok, rig.recorder.texts()[-2:]


@pytest.mark.parametrize("name, value", [("COM_LOW_BAT_ACT", 4), ("COM_LOW_BAT_ACT", -1), ("COM_LOW_BAT_ACT", 2.5),
                                         ("COM_ARM_BAT_MIN", math.nan), ("COM_ARM_BAT_MIN", 0.95)])
def test_bad_battery_failsafe_parameters_are_refused(name, value):
    params = ParamStore(PARAMS)
    before = params.get(name)
    result = params.set(name, value)
    assert not result.ok and params.get(name) == before, result
