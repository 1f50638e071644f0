"""Auto-disarm timing and the GCS link loss failsafe, all in simulation time."""
from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.state_machine import UPDATE_PERIOD_US
from autopilot.mavlink.vehicle_messages import system_status
from commander_fakes import DT_US, Rig

STEP_S = UPDATE_PERIOD_US / 1e6   # the commander steps at 50 Hz of sim time


def test_auto_disarm_if_no_takeoff_after_com_disarm_prflt():
    rig = Rig({"COM_DISARM_PRFLT": 4.0}).ready()
    assert rig.cmd.request_arm().ok
    armed_at = rig.t_us
    rig.run_until(lambda: not rig.cmd.armed, 10.0)
    waited_s = (rig.t_us - armed_at) / 1e6
    assert 4.0 - STEP_S <= waited_s <= 4.0 + STEP_S, f"disarmed {waited_s:.3f} s after arming, want 4 s"
    assert "Disarmed (auto: no takeoff)" in rig.recorder.texts("arming")


def test_no_preflight_auto_disarm_when_disabled():
    rig = Rig({"COM_DISARM_PRFLT": -1.0}).ready()
    rig.cmd.request_arm()
    rig.run_s(30.0)
    assert rig.cmd.armed, "COM_DISARM_PRFLT < 0 disables the pre-takeoff auto-disarm"


def test_auto_disarm_com_disarm_land_after_landing():
    rig = Rig({"COM_DISARM_LAND": 3.0}).ready()
    rig.cmd.request_arm()
    rig.cmd.request_takeoff_above_home(3.0)
    rig.run_until(lambda: rig.cmd.mode_name == "AUTO.LOITER", 15.0)
    rig.cmd.request_land()
    rig.run_until(lambda: rig.cmd.landed, 20.0)
    landed_at = rig.t_us
    rig.run_until(lambda: not rig.cmd.armed, 5.0)
    waited_s = (rig.t_us - landed_at) / 1e6
    assert 3.0 - STEP_S <= waited_s <= 3.0 + 2 * STEP_S, f"disarmed {waited_s:.3f} s after landing, want 3 s"


def _flying_rig(overrides):
    rig = Rig({"COM_DL_LOSS_T": 5, **overrides}).ready()
    rig.cmd.note_gcs_heartbeat(rig.t_us)
    rig.cmd.request_arm()
    rig.cmd.request_takeoff_above_home(6.0)
    for _ in range(100):            # a GCS heartbeat each second while climbing
        rig.run_s(1.0)
        rig.cmd.note_gcs_heartbeat(rig.t_us)
        if rig.cmd.mode_name == "AUTO.LOITER":
            break
    assert rig.cmd.mode_name == "AUTO.LOITER", rig.recorder.texts()
    rig.cmd.note_gcs_heartbeat(rig.t_us)
    return rig


@pytest.mark.parametrize("action, mode", [(2, "AUTO.RTL"), (3, "AUTO.LAND"), (1, "AUTO.LOITER")])
def test_gcs_loss_failsafe_after_timeout_and_not_before(action, mode):
    rig = _flying_rig({"NAV_DLL_ACT": action})
    # the last heartbeat was just noted: COM_DL_LOSS_T 5 s from here (sim time)
    rig.step(int((5.0 - 2 * STEP_S) * 1e6 / DT_US))
    assert not rig.cmd.status.gcs_link_lost and rig.cmd.status.failsafe is None, rig.cmd.status
    assert rig.cmd.mode_name == "AUTO.LOITER"
    waited_s = rig.run_until(lambda: rig.cmd.status.gcs_link_lost, 1.0) + (5.0 - 2 * STEP_S)
    # heartbeats are stamped at the commander's last step, detection happens at a step: +-1 step each
    assert 5.0 - STEP_S <= waited_s <= 5.0 + 2 * STEP_S, f"loss detected {waited_s:.3f} s after the last heartbeat"
    assert rig.cmd.status.failsafe == "GCS link lost"
    assert system_status(rig.cmd.status) == mavlink.MAV_STATE_CRITICAL, "HEARTBEAT during the failsafe"
    assert rig.cmd.mode_name == mode, rig.recorder.texts("failsafe")
    assert any(t.startswith("Failsafe: GCS link lost") for t in rig.recorder.texts("failsafe"))
    rig.cmd.note_gcs_heartbeat(rig.t_us)
    assert rig.cmd.status.failsafe is None and not rig.cmd.status.gcs_link_lost
    assert system_status(rig.cmd.status) == mavlink.MAV_STATE_ACTIVE
    assert "GCS link regained" in rig.recorder.texts("failsafe")
    assert rig.cmd.mode_name == mode, "the failsafe mode stays after the link returns (PX4)"


def test_gcs_loss_disarm_action_stops_motors():
    rig = _flying_rig({"NAV_DLL_ACT": 6})
    rig.run_s(5.1)
    assert not rig.cmd.armed, rig.recorder.texts()


def test_gcs_loss_disabled_by_default_and_never_before_a_gcs_was_seen():
    rig = _flying_rig({})                     # NAV_DLL_ACT default 0 (PX4)
    rig.run_s(6.0)
    assert rig.cmd.status.gcs_link_lost and rig.cmd.status.failsafe is None
    assert rig.cmd.mode_name == "AUTO.LOITER"
    quiet = Rig({"COM_DL_LOSS_T": 5, "NAV_DLL_ACT": 2}).ready()
    quiet.cmd.request_arm()
    quiet.cmd.request_takeoff_above_home(4.0)
    quiet.run_s(20.0)
    assert not quiet.cmd.status.gcs_link_lost and quiet.cmd.mode_name == "AUTO.LOITER", \
        "a vehicle that never saw a GCS has no GCS link to lose"


def test_gcs_loss_on_the_ground_takes_no_action():
    rig = Rig({"COM_DL_LOSS_T": 5, "NAV_DLL_ACT": 2}).ready()
    rig.cmd.note_gcs_heartbeat(rig.t_us)
    rig.run_s(6.0)
    assert rig.cmd.status.gcs_link_lost and rig.cmd.mode_name == "AUTO.LOITER" and not rig.cmd.armed


def test_a_live_gcs_is_never_lost_faster_than_real_time():
    """At --speed 0 a run goes 20x real time: MAVSDK's 1 Hz heartbeats are 20 s of simulated time
    apart, longer than COM_DL_LOSS_T 5 s, yet the station is alive; no loss, no failsafe over four
    such gaps (each alone would trip a check on the sim clock only)."""
    rig = _flying_rig({"NAV_DLL_ACT": 2})
    rig.wall_per_sim_s = 1.0 / 20.0
    for _ in range(4):
        rig.run_s(20.0)                         # one wall second
        rig.cmd.note_gcs_heartbeat(rig.t_us)
    texts = rig.recorder.texts("failsafe")
    assert not any("GCS link" in t for t in texts), texts
    assert rig.cmd.mode_name == "AUTO.LOITER" and rig.cmd.status.failsafe is None, rig.cmd.status


def test_a_silent_gcs_is_lost_after_com_dl_loss_t_on_both_clocks():
    rig = _flying_rig({"NAV_DLL_ACT": 2})
    rig.wall_per_sim_s = 1.0 / 5.0              # 5x real time: 5 wall s are 25 s of sim time
    sim_s = rig.run_until(lambda: rig.cmd.status.gcs_link_lost, 50.0)
    wall_s = sim_s * rig.wall_per_sim_s
    assert 25.0 - STEP_S <= sim_s <= 25.0 + 2 * STEP_S, f"lost after {sim_s:.2f} s sim, {wall_s:.2f} s wall"
    assert rig.cmd.mode_name == "AUTO.RTL", rig.recorder.texts("failsafe")
    slow = _flying_rig({"NAV_DLL_ACT": 3})
    slow.wall_per_sim_s = 2.0                   # half real time: the sim clock decides
    sim_s = slow.run_until(lambda: slow.cmd.status.gcs_link_lost, 20.0)
    assert 5.0 - STEP_S <= sim_s <= 5.0 + 2 * STEP_S, f"lost after {sim_s:.2f} s sim at half speed, want 5 s"
    assert slow.cmd.mode_name == "AUTO.LAND", slow.recorder.texts("failsafe")
