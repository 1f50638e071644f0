"""`autopilot run --use-ground-truth` flies on the simulator's HIL_STATE_QUATERNION instead of its
estimator: a whole --speed 0 stack (sitl + autopilot + Zenoh router) flies arm -> take off to
5 m -> hover 3 s -> land through the GCS port, and the autopilot's published estimate
(`autopilot/0/estimate`) follows the simulator's truth (`sitl/0/truth`) to within the
HIL_STATE_QUATERNION quantisation and one sensor step, far tighter than any estimator. And against a
scripted simulator that sends what minimal bridges send (IMU-only HIL_SENSOR, no HIL_GPS) it arms
and takes off."""
from __future__ import annotations

import math

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from autopilot_process import Processes, free_port
from contract.hil_timing import SENSOR_PERIOD_US
from scripted_sim import ScriptedGcs, ScriptedSim

from fleet.demo_flight import fly_measured
from fleet.stack import Stack
from contract import autopilot_keys
from fleet.truth_recorder import PositionRecorder, TruthRecorder
from stack_support import fast_stack_config

ALT_M = 5.0
HOVER_S = 3.0
# HIL_STATE_QUATERNION carries lat/lon in 1e-7 deg (1.1 cm) and alt in mm, and the autopilot flies
# the truth of the previous step (4 ms: 6 mm at the 1.5 m/s climb); an estimator's error wanders by
# tenths of a metre over a flight (GPS and baro drift).
TRUTH_TRACKING_M = 0.03


def test_flight_on_ground_truth_follows_the_truth(tmp_path, port_slot):
    config = fast_stack_config(port_slot, tmp_path, autopilot_args=("--use-ground-truth",))
    with Stack(config, progress=print) as stack:
        truth = TruthRecorder(stack.session, 0)
        estimate = PositionRecorder(stack.session, autopilot_keys.estimate_key(0))
        try:
            result = fly_measured(stack, ALT_M, HOVER_S)
        finally:
            truth.close()
            estimate.close()
        ap_log = (config.log_dir / "autopilot0.log").read_text()
    figures = "; ".join(result.summary_lines())
    print(figures)
    assert result.disarmed, f"not disarmed after landing: {figures}"

    t_truth, p_truth, _ = truth.arrays()
    t_est, p_est, _ = estimate.arrays()
    airborne = -p_truth[:, 2] > 0.5
    assert airborne.sum() > 100, f"only {airborne.sum()} truth samples above 0.5 m"
    start, end = t_truth[airborne][0], t_truth[airborne][-1]
    window = (t_est >= start) & (t_est <= end)
    assert window.sum() > 100, f"{window.sum()} estimates in the flight window"
    truth_at = np.column_stack([np.interp(t_est[window], t_truth, p_truth[:, k]) for k in range(3)])
    diff = p_est[window] - truth_at
    offset = np.median(diff, axis=0)      # the estimate's origin is the truth position at start
    spread = np.max(np.linalg.norm(diff - offset, axis=1))
    climb = float(-p_truth[:, 2].min())
    assert abs(climb - ALT_M) < 0.5, f"climbed to {climb:.2f} m, want {ALT_M} m: {figures}"
    assert spread <= TRUTH_TRACKING_M, (f"estimate vs truth: worst {spread * 100:.1f} cm beyond the constant "
                                        f"origin offset {offset.round(3)} over {window.sum()} samples")
    assert "flying on ground truth: first HIL_STATE_QUATERNION" in ap_log, ap_log[-2000:]
    print(f"ground truth flight: estimate within {spread * 100:.2f} cm of the truth over {window.sum()} samples, "
          f"climb {climb:.2f} m")


def test_arms_and_takes_off_on_imu_and_ground_truth_alone_without_gps():
    """A simulator bridge that sends HIL_SENSOR with accelerometer and gyro only and no HIL_GPS,
    plus HIL_STATE_QUATERNION: `--use-ground-truth` arms on it and spins the motors up for a
    takeoff (the scripted vehicle stays on the ground, so the climb command saturates)."""
    sim, gcs = ScriptedSim(), ScriptedGcs()
    try:
        with Processes() as procs:
            ap = procs.autopilot("--hil", f"udp:127.0.0.1:{sim.port}", "--no-zenoh", "--use-ground-truth",
                                 "--gcs-remote-port", str(gcs.port), "--gcs-bind-port", str(free_port()),
                                 "--api-remote-port", str(free_port()), "--api-bind-port", str(free_port()))
            sim.wait_for("HEARTBEAT", 20.0)
            armed_at_k = takeoff_at_k = None
            motors = []
            for k in range(1, 2501):                      # 10 s of sim time
                t_us = k * SENSOR_PERIOD_US
                reply = sim.step(t_us, sim.sensor_imu_only(t_us), sim.ground_truth(t_us))
                if k % 25:
                    continue
                gcs.service()
                if gcs.peer is None:
                    continue
                gcs.send_heartbeat()
                if armed_at_k is None and k >= 500:
                    if gcs.acks.get(mavlink.MAV_CMD_COMPONENT_ARM_DISARM) == mavlink.MAV_RESULT_ACCEPTED:
                        armed_at_k = k
                        gcs.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, 488.0 + 5.0)
                    else:
                        gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
                elif armed_at_k is not None and takeoff_at_k is None:
                    if gcs.acks.get(mavlink.MAV_CMD_NAV_TAKEOFF) == mavlink.MAV_RESULT_ACCEPTED:
                        takeoff_at_k = k
                if takeoff_at_k is not None:
                    motors.append(float(np.mean(reply.controls[:4])))
            assert ap.stop() == 0, ap.text()
    finally:
        sim.close()
        gcs.close()
    denials = [t for t in gcs.texts if "denied" in t.lower()]
    assert armed_at_k is not None, f"never armed; texts {gcs.texts[-10:]}"
    assert not any("GPS" in t for t in denials), denials
    assert takeoff_at_k is not None, f"takeoff not accepted; texts {gcs.texts[-10:]}"
    assert gcs.heartbeat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, gcs.heartbeat
    print(f"armed {armed_at_k * SENSOR_PERIOD_US / 1e6:.2f} s, takeoff accepted "
          f"{takeoff_at_k * SENSOR_PERIOD_US / 1e6:.2f} s (sim); mean motor command then {motors[-1]:.2f}")
    assert motors and motors[-1] > 0.5, f"motor commands during the takeoff {motors[-5:]}, want a climb"
