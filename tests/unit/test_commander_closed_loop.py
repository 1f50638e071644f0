"""Commander + navigator flying the real flight core and the simulator's physics in-process
(tests/closed_loop harness, no sockets): takeoff, hold, land, land detection, auto-disarm.
Figures are simulation time; each assertion prints what it measured."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "closed_loop"))
from commander_flight import Flight  # noqa: E402


@pytest.fixture(scope="module")
def flown():
    """One takeoff-hold-land flight, shared by the assertions below."""
    f = Flight()
    f.until(lambda: f.cmd.home is not None and f.cmd.status.checks_ok, 60.0, "checks pass")
    assert f.cmd.request_arm().ok
    assert f.cmd.request_takeoff_above_home(5.0).ok
    takeoff_s = f.until(lambda: f.cmd.mode_name == "AUTO.LOITER", 20.0, "takeoff complete")
    alts = []
    for _ in range(5 * 250):
        f.step()
        alts.append(f.alt_m)
    assert f.cmd.request_land().ok
    f.until(lambda: f.loop.truth().on_ground, 30.0, "touchdown")
    touchdown_s = f.t_s
    f.until(lambda: not f.cmd.armed, 20.0, "auto-disarm")
    landed_at = next(t for t, text in f.log if text == "Landing detected")
    disarmed_at = next(t for t, text in f.log if text.startswith("Disarmed (auto: landed)"))
    return dict(flight=f, takeoff_s=takeoff_s, hold_alts=alts, touchdown_s=touchdown_s,
                landed_at=landed_at, disarmed_at=disarmed_at)


def test_takeoff_time_and_hold_altitude(flown):
    # 5 m at MPC_TKO_SPEED 1.5 m/s is 3.3 s; done within NAV_MC_ALT_RAD 0.8 m of the target
    assert 2.0 < flown["takeoff_s"] < 6.0, f"takeoff took {flown['takeoff_s']:.2f} s"
    alts = flown["hold_alts"]
    worst = max(abs(a - 5.0) for a in alts[250:])
    assert worst < 0.3, f"hold after takeoff: worst altitude error {worst:.3f} m (truth)"


def test_land_detected_and_disarmed_in_sim_time(flown):
    detect_s = flown["landed_at"] - flown["touchdown_s"]
    assert 0.3 < detect_s <= 2.5, f"landing detected {detect_s:.2f} s after touchdown (brief: ~1-2 s)"
    print(f"landing detected {detect_s:.2f} s after touchdown")
    disarm_s = flown["disarmed_at"] - flown["landed_at"]
    assert abs(disarm_s - 2.0) <= 0.05, f"disarmed {disarm_s:.3f} s after landing, COM_DISARM_LAND 2 s"
    f = flown["flight"]
    assert f.cmd.mode_name == "AUTO.LOITER" and f.alt_m < 0.2, (f.cmd.mode_name, f.alt_m)


def test_upside_down_on_the_ground_refuses_arming_with_the_attitude_check():
    """A hex lying inverted on its airframe box: every sensor check passes, the attitude
    failure check (FD_FAIL_R) does not; the refusal names it, SYS_STATUS clears its pre-arm bit
    and the Zenoh status payload lists it."""
    import json
    import math
    from types import SimpleNamespace

    import numpy as np
    from pymavlink.dialects.v20 import common as mavlink

    from autopilot.mavlink.vehicle_messages import VehicleMessages
    from autopilot.telemetry_payloads import encode_status

    f = Flight(airframe_name="hex_x")
    box_half_height_m = 0.075      # sitl hex_x contact box: corners 0.075 m above/below the CoG
    f.loop.vehicle.reset(pos_ned_m=np.array([0.0, 0.0, -box_half_height_m]),
                         q_ned_frd=np.array([0.0, 1.0, 0.0, 0.0]))     # rolled 180 deg
    others_pass = lambda: f.cmd.home is not None and all(   # noqa: E731
        c.ok for c in f.cmd.status.checks if c.name != "attitude failure")
    f.until(others_pass, 60.0, "sensor and estimator checks pass")
    f.run(0.5)
    truth_q = f.loop.truth().q_ned_frd
    assert abs(truth_q[1]) > 0.99, f"the vehicle did not stay inverted: q {truth_q}"
    est = f.loop.core.estimate
    assert abs(abs(math.degrees(est.roll_rad)) - 180.0) < 5.0, f"estimated roll {math.degrees(est.roll_rad):.1f} deg"
    failing = [c for c in f.cmd.status.checks if not c.ok]
    assert [c.name for c in failing] == ["attitude failure"], failing
    result = f.cmd.request_arm()
    assert not result.ok and not f.cmd.armed, result
    assert result.reason.startswith("Arming denied: attitude failure: roll") and "FD_FAIL_R 60 deg" in result.reason, \
        result.reason
    assert any(text == result.reason for _, text in f.log), f.log[-5:]

    app = SimpleNamespace(airframe=f.loop.core.airframe, commander=f.cmd, core=f.loop.core, gps=None,
                          battery=f.battery)
    _, _, health = VehicleMessages(app, encoder=None).sensor_bits()
    assert not health & mavlink.MAV_SYS_STATUS_PREARM_CHECK, f"SYS_STATUS health {health:#x} keeps PREARM_CHECK"
    assert health & mavlink.MAV_SYS_STATUS_AHRS, f"the attitude estimate itself is healthy: {health:#x}"
    payload = json.loads(encode_status(0, f.cmd.status))
    check = next(c for c in payload["checks"] if c["name"] == "attitude failure")
    assert not check["ok"] and "FD_FAIL_R" in check["message"] and payload["checks_ok"] is False, payload
