"""OFFBOARD and manual control from outside clients on one real stack at --speed 0, judged by the
simulator's ground truth (sitl/0/truth over Zenoh): MAVSDK's offboard plugin (set_position_ned,
set_position_global, set_velocity_ned, set_velocity_body, set_acceleration_ned, set_attitude,
set_attitude_rate, start, stop) on the API link; a pymavlink raw SET_POSITION_TARGET_LOCAL_NED stream
and its loss (COM_OBL_RC_ACT Land) on the API link; gcs_scripts/offboard_square.py on the GCS link;
MAVSDK's manual_control plugin (set_manual_control_input at 10 Hz of wall time,
start_position_control, start_altitude_control) on the API link; last, on the same stack, MAVSDK's
failure plugin switching the GPS off in a hover (the position-loss failsafe: Descend, landed near
the point, docs/faults.md).

MAVSDK sends its setpoints at 20 Hz of wall time; at --speed 0 the simulation runs 10-30x faster,
so a setpoint reaches the vehicle every 0.5-1.5 s of simulation time, around PX4's default
COM_OF_LOSS_T of 1 s (which counts simulation time, as PX4 SITL in lockstep does). The MAVSDK
flight therefore sets COM_OF_LOSS_T to 10 s first; the pymavlink stream, sent as fast as the
test loops, keeps the default and measures the loss reaction against it.
"""
from __future__ import annotations

import math
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavutil

import client_waits
from mavsdk_client import mavsdk_system
from offboard_masks import POS_ONLY
from contract.map_projection import reproject
from fleet.stack import Stack
from fleet.truth_recorder import TruthStateRecorder
from sitl.geo import DEFAULT_HOME
from stack_support import fast_stack_config

M = mavutil.mavlink
REPO = Path(__file__).resolve().parents[2]
CLIENT_WALL_S = 90.0              # wall bound on each waiting step at --speed 0
ALT_M = 5.0
REACH_M = 0.3                     # issue 10: each offboard position reached within 0.3 m ...
REACH_WITHIN_S = 10.0             # ... within 10 s of simulation time
STATUSTEXT_CHUNK_CHARS = 50      # MAVLink STATUSTEXT.text length
ATTITUDE_TOLERANCE_DEG = 1.5      # the estimator's tilt error is up to ~1 deg before a turn (docs/flight_stack.md)
MAVSDK_LOSS_T_S = 10.0            # COM_OF_LOSS_T for a wall-clock 20 Hz stream at --speed 0 (module docstring)
# set_acceleration_ned(-1, 0, 0) from 1 m/s north: the north velocity change in ACCEL_WINDOW_S of
# simulation time from the send. At most 1.14 m/s: the setpoint plus the rotor drag (0.37 m/s^2 per
# m/s, sitl/airframes/quad_x.toml) from the first instant, dv/dt = -1 - 0.37 v; the same sequence
# flown in process (tests/closed_loop harness) gives 0.92, the pitch taking ~0.25 s to turn from
# the drag trim to the setpoint's; 0.80 leaves 0.1 s of simulation time for the setpoint's way
# here (a few ms of wall time at --speed 0). Measured 0.90-0.94. With the velocity integrator and D term still acting
# on the axis (before PX4's feed-forward-only acceleration control) it was 0.57 in process.
ACCEL_WINDOW_S = 1.0
# offboard_square.py counts a corner reached within 0.3 m of its estimate (LOCAL_POSITION_NED), then
# holds there; the truth's closest approach adds the estimator's drift: 0.14-0.23 m at the corners
# of the closed-loop square (docs/commander.md), 0.2 m here
SQUARE_CORNER_TRUTH_M = REACH_M + 0.2
ACCEL_CHANGE_M_S = (0.80, 1.14)


def roll_deg(q) -> float:
    return math.degrees(math.atan2(2 * (q[0] * q[1] + q[2] * q[3]), 1 - 2 * (q[1] ** 2 + q[2] ** 2)))


def wait_for(what: str, condition, status=lambda: ""):
    return client_waits.wait_for(what, condition, CLIENT_WALL_S, status)


def sleep_sim(truth: TruthStateRecorder, seconds: float) -> None:
    end = truth.t_s + seconds
    wait_for(f"{seconds} s of simulation time", lambda: truth.t_s >= end)


@pytest.fixture(scope="module")
def stack(tmp_path_factory, slot_pool):
    with slot_pool.lease() as slot, Stack(fast_stack_config(slot, tmp_path_factory.mktemp("offboard"), airframe="quad_x"),
                                          progress=print) as running:
        truth = TruthStateRecorder(running.session, 0)
        try:
            yield running, truth
        finally:
            truth.close()


def reach(truth: TruthStateRecorder, target_ned_m, what: str) -> float:
    """Simulation seconds until the truth is within REACH_M of target (at most REACH_WITHIN_S)."""
    t0 = truth.t_s
    target = np.asarray(target_ned_m, dtype=float)
    wait_for(f"{what} within {REACH_M} m", lambda: np.linalg.norm(truth.pos_ned_m - target) <= REACH_M
             or truth.t_s - t0 > REACH_WITHIN_S, lambda: f"at {truth.pos_ned_m}, target {target}")
    took_s = truth.t_s - t0
    print(f"{what}: reached in {took_s:.2f} s, {np.linalg.norm(truth.pos_ned_m - target):.3f} m off")
    assert took_s <= REACH_WITHIN_S, f"{what} not within {REACH_M} m in {REACH_WITHIN_S} s: at {truth.pos_ned_m}"
    return took_s


def mean_velocity(truth: TruthStateRecorder, seconds: float) -> np.ndarray:
    rows = truth.since(truth.t_s - seconds)
    return np.mean([r.vel_ned_m_s for r in rows], axis=0)


def test_mavsdk_offboard_plugin_flies_every_setpoint_kind(stack):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.offboard import (AccelerationNed, Attitude, AttitudeRate, Offboard, OffboardError,
                                         OffboardResult, PositionGlobalYaw, PositionNedYaw, VelocityBodyYawspeed,
                                         VelocityNedYaw)
    from mavsdk.plugins.param import Param
    from mavsdk.plugins.telemetry import FlightMode, Telemetry

    running, truth = stack
    with mavsdk_system(running.config.ports.api_base) as system:
        telemetry, action, offboard, param = Telemetry(system), Action(system), Offboard(system), Param(system)
        wait_for("MAVSDK health all ok", telemetry.health_all_ok, status=lambda: str(telemetry.health()))
        param.set_param_float("COM_OF_LOSS_T", MAVSDK_LOSS_T_S)
        hover = param.get_param_float("MPC_THR_HOVER")
        with pytest.raises(OffboardError) as refused:
            offboard.start()
        assert refused.value.result == OffboardResult.NO_SETPOINT_SET, refused.value

        offboard.set_position_ned(PositionNedYaw(0.0, 0.0, -ALT_M, 0.0))
        offboard.start()                                     # disarmed: PX4 accepts OFFBOARD, arming needs the stream
        action.arm()
        wait_for("OFFBOARD in MAVSDK", lambda: telemetry.flight_mode() == FlightMode.OFFBOARD)
        reach(truth, (0.0, 0.0, -ALT_M), "set_position_ned takeoff to 5 m")
        offboard.set_position_ned(PositionNedYaw(5.0, 0.0, -ALT_M, 0.0))
        reach(truth, (5.0, 0.0, -ALT_M), "set_position_ned 5 m north")
        lat, lon = reproject(DEFAULT_HOME.lat_deg, DEFAULT_HOME.lon_deg, 5.0, 5.0)
        offboard.set_position_global(PositionGlobalYaw(lat, lon, ALT_M, 0.0, PositionGlobalYaw.AltitudeType.REL_HOME))
        reach(truth, (5.0, 5.0, -ALT_M), "set_position_global 5 m north, 5 m east, 5 m above home")

        offboard.set_velocity_ned(VelocityNedYaw(0.0, -1.5, 0.0, 0.0))
        sleep_sim(truth, 5.0)
        v = mean_velocity(truth, 1.0)
        print(f"set_velocity_ned (0, -1.5, 0): truth {v}")
        assert np.linalg.norm(v - (0.0, -1.5, 0.0)) <= 0.2, v
        offboard.set_velocity_body(VelocityBodyYawspeed(1.0, 0.0, 0.0, 0.0))      # nose north: forward is north
        sleep_sim(truth, 5.0)
        v = mean_velocity(truth, 1.0)
        print(f"set_velocity_body forward 1 m/s: truth {v}")
        assert np.linalg.norm(v - (1.0, 0.0, 0.0)) <= 0.2, v
        t_sent = truth.t_s
        offboard.set_acceleration_ned(AccelerationNed(-1.0, 0.0, 0.0))
        sleep_sim(truth, ACCEL_WINDOW_S + 0.1)
        rows = truth.since(t_sent)
        before, after = np.interp((t_sent, t_sent + ACCEL_WINDOW_S), [r.t_s for r in rows], [r.vel_ned_m_s[0] for r in rows])
        print(f"set_acceleration_ned north -1 m/s^2: north velocity {before:.3f} -> {after:.3f} m/s in "
              f"{ACCEL_WINDOW_S} s of simulation time")
        assert ACCEL_CHANGE_M_S[0] <= before - after <= ACCEL_CHANGE_M_S[1], (before, after)
        offboard.set_position_ned(PositionNedYaw(*truth.pos_ned_m[:2], -ALT_M, 0.0))
        sleep_sim(truth, 5.0)

        offboard.set_attitude(Attitude(5.0, 0.0, 0.0, hover / math.cos(math.radians(5.0))))
        sleep_sim(truth, 1.5)
        rolls = [roll_deg(r.q_wxyz) for r in truth.since(truth.t_s - 0.5)]
        print(f"set_attitude roll 5 deg: truth roll {np.mean(rolls):.2f} deg (min {min(rolls):.2f}, max {max(rolls):.2f})")
        assert abs(np.mean(rolls) - 5.0) <= ATTITUDE_TOLERANCE_DEG, rolls
        offboard.set_attitude_rate(AttitudeRate(0.0, 0.0, 30.0, hover))
        sleep_sim(truth, 1.5)
        rates = [math.degrees(r.omega_frd_rad_s[2]) for r in truth.since(truth.t_s - 0.5)]
        print(f"set_attitude_rate yaw 30 deg/s: truth yaw rate {np.mean(rates):.2f} deg/s")
        assert abs(np.mean(rates) - 30.0) <= 3.0, rates
        offboard.set_position_ned(PositionNedYaw(*truth.pos_ned_m[:2], -ALT_M, 0.0))
        sleep_sim(truth, 5.0)

        offboard.stop()
        wait_for("Hold after offboard.stop()", lambda: telemetry.flight_mode() == FlightMode.HOLD)
        action.land()
        wait_for("disarm after landing", lambda: not telemetry.armed(), status=lambda: f"at {truth.pos_ned_m}")
        param.set_param_float("COM_OF_LOSS_T", 1.0)


class RawLink:
    """pymavlink on the API link, streaming a position setpoint on every pass of `until` (as fast as
    the test loops); the latest HEARTBEAT and vehicle time, every STATUSTEXT with its vehicle time."""

    LOOP_WALL_S = 0.002

    def __init__(self, port: int) -> None:
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=245, source_component=191)
        self.heartbeat = None
        self.time_boot_ms = 0
        self.statustexts: list[tuple[float, str]] = []
        self.target_ned_m: np.ndarray | None = None     # None: not streaming
        self._chunks: dict[int, list[str]] = {}
        self.last_sent_ms = 0

    def pump(self) -> None:
        while (msg := self.conn.recv_match(blocking=False)) is not None:
            kind = msg.get_type()
            if kind == "HEARTBEAT" and msg.get_srcSystem() == 1 and msg.type != M.MAV_TYPE_GCS:
                self.heartbeat = msg
            elif kind in ("ATTITUDE", "SYSTEM_TIME", "GLOBAL_POSITION_INT"):
                self.time_boot_ms = max(self.time_boot_ms, msg.time_boot_ms)
            elif kind == "STATUSTEXT":
                self._take_statustext(msg)
        if self.target_ned_m is not None:
            self.send_position(self.target_ned_m)
            self.last_sent_ms = self.time_boot_ms

    def _take_statustext(self, msg) -> None:
        """MAVLink 2 sends a text over 50 characters as chunks of one id, the last one shorter."""
        self._chunks.setdefault(msg.id, []).append(msg.text)
        if msg.id == 0 or len(msg.text) < STATUSTEXT_CHUNK_CHARS:
            self.statustexts.append((self.time_boot_ms / 1e3, "".join(self._chunks.pop(msg.id))))

    def until(self, what: str, condition, status=lambda: ""):
        def step():
            self.pump()
            time.sleep(self.LOOP_WALL_S)
            return condition()
        return wait_for(what, step, status)

    def said(self, prefix: str) -> float | None:
        """Vehicle time of the first STATUSTEXT starting with prefix."""
        return next((t for t, text in self.statustexts if text.startswith(prefix)), None)

    @property
    def main_mode(self) -> int:
        return -1 if self.heartbeat is None else (self.heartbeat.custom_mode >> 16) & 0xFF

    def send_position(self, ned_m, frame=M.MAV_FRAME_LOCAL_NED) -> None:
        self.conn.mav.set_position_target_local_ned_send(0, 1, 1, frame, POS_ONLY, *ned_m, 0, 0, 0, 0, 0, 0, 0, 0)

    def command(self, command: int, *params: float) -> None:
        self.conn.mav.command_long_send(1, 1, command, 0, *params, *([0.0] * (7 - len(params))))

    def set_param(self, name: str, value: float, int_param: bool) -> None:
        encoded = np.array([value], dtype=np.int32).view(np.float32)[0] if int_param else value   # PX4: bytewise
        self.conn.mav.param_set_send(1, 1, name.encode(), float(encoded),
                                     M.MAV_PARAM_TYPE_INT32 if int_param else M.MAV_PARAM_TYPE_REAL32)


def test_pymavlink_raw_stream_and_its_loss_as_com_obl_rc_act(stack):
    running, truth = stack
    link = RawLink(running.config.ports.api_base)
    try:
        link.until("a heartbeat on the API link", lambda: link.heartbeat is not None and link.time_boot_ms > 0)
        link.set_param("COM_OBL_RC_ACT", 4, int_param=True)           # Land
        link.set_param("COM_OF_LOSS_T", 1.0, int_param=False)         # PX4's default
        link.target_ned_m = np.array([0.0, 0.0, -3.0])
        start_ms = link.time_boot_ms
        link.until("0.5 s of streaming", lambda: link.time_boot_ms - start_ms >= 500)
        link.command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 6, 0)   # main mode 6: OFFBOARD
        link.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        link.until("3 m in ground truth", lambda: np.linalg.norm(truth.pos_ned_m - link.target_ned_m) < REACH_M,
                   lambda: f"at {truth.pos_ned_m}, main mode {link.main_mode}")
        link.target_ned_m = np.array([0.0, 3.0, -3.0])
        link.until("3 m east in ground truth", lambda: np.linalg.norm(truth.pos_ned_m - link.target_ned_m) < REACH_M,
                   lambda: f"at {truth.pos_ned_m}")
        link.send_position(link.target_ned_m, frame=M.MAV_FRAME_BODY_OFFSET_NED)
        link.until("PX4's STATUSTEXT for an unsupported frame",
                   lambda: link.said("SET_POSITION_TARGET_LOCAL_NED coordinate frame 9 unsupported") is not None)
        link.target_ned_m = None
        link.until("the offboard loss failsafe", lambda: link.said("Failsafe: offboard signal lost") is not None)
        reaction_s = link.said("Failsafe: offboard signal lost") - link.last_sent_ms / 1e3
        print(f"offboard loss: failsafe announced {reaction_s:.3f} s (vehicle time) after the last setpoint")
        # COM_OF_LOSS_T + one commander period (20 ms), read at the granularity of the vehicle time this
        # client sees (ATTITUDE at 15 Hz: 67 ms) on both sides
        assert 1.0 - 0.1 <= reaction_s <= 1.0 + 0.02 + 0.15, reaction_s
        land_mode = 4 << 16 | 6 << 24                                  # AUTO.LAND (px4_custom_mode.h)
        link.until("AUTO.LAND with a CRITICAL heartbeat (failsafe)", lambda: link.heartbeat.custom_mode == land_mode
                   and link.heartbeat.system_status == M.MAV_STATE_CRITICAL)
        link.until("disarm after the landing", lambda: not link.heartbeat.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED,
                   lambda: f"at {truth.pos_ned_m}")
        disarmed_s = link.time_boot_ms / 1e3      # the truth stream over Zenoh may trail the MAVLink link
        link.until("ground truth up to the disarm", lambda: truth.t_s >= disarmed_s,
                   lambda: f"truth at {truth.t_s:.2f} s, disarmed at {disarmed_s:.2f} s")
        assert truth.pos_ned_m[2] > -0.3 and np.hypot(*(truth.pos_ned_m[:2] - (0.0, 3.0))) < 0.5, truth.pos_ned_m
    finally:
        link.conn.close()


def test_offboard_square_script(stack):
    running, truth = stack
    t0 = truth.t_s
    done = subprocess.run([sys.executable, "-m", "gcs_scripts.offboard_square", "--url",
                           f"udpin:127.0.0.1:{running.config.ports.gcs}", "--alt", "3", "--side", "5", "--hold", "0.5"],
                          cwd=REPO, capture_output=True, text=True, timeout=CLIENT_WALL_S * 2)
    print(done.stdout, done.stderr)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    rows = truth.since(t0)
    pos = np.array([r.pos_ned_m for r in rows])
    start = pos[0]
    for north, east in ((5.0, 0.0), (5.0, 5.0), (0.0, 5.0), (0.0, 0.0)):
        corner = start + (north, east, -3.0)
        closest = float(np.min(np.linalg.norm(pos - corner, axis=1)))
        print(f"corner ({north}, {east}) at 3 m: closest truth approach {closest:.3f} m")
        assert closest <= SQUARE_CORNER_TRUTH_M, (corner, closest)
    assert rows[-1][5], "on the ground at the end"


class StickStream:
    """A joystick as MAVSDK's manual_control example drives one: set_manual_control_input(x pitch,
    y roll, z throttle 0..1, r yaw) called every STICK_PERIOD_WALL_S of wall time from a thread,
    with the latest sticks `set` by the test; counts the calls and keeps the first error."""

    def __init__(self, manual) -> None:
        self._manual = manual
        self._lock = threading.Lock()
        self._sticks = (0.0, 0.0, 0.5, 0.0)          # centred; z 0.5 is mid throttle in MAVSDK's [0, 1]
        self._stop = threading.Event()
        self.sent = 0
        self.error: Exception | None = None
        self._thread = threading.Thread(target=self._run, name="mavsdk-sticks", daemon=True)
        self._thread.start()

    def set(self, x: float = 0.0, y: float = 0.0, z: float = 0.5, r: float = 0.0) -> None:
        with self._lock:
            self._sticks = (x, y, z, r)

    def _run(self) -> None:
        while not self._stop.wait(STICK_PERIOD_WALL_S):
            with self._lock:
                sticks = self._sticks
            try:
                self._manual.set_manual_control_input(*sticks)
                self.sent += 1
            except Exception as error:     # noqa: BLE001 - kept and asserted by the test
                self.error = self.error or error

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)


STICK_PERIOD_WALL_S = 0.1         # MAVSDK-Python examples/manual_control.py: one input every 0.1 s (10 Hz)
# at --speed 0 (10-30x) an input every 0.1 s of wall time is one every 1-3 s of simulation time: a new
# stick reaches the vehicle up to 3 s of simulation time after `set`; the climb then settles
STICK_SETTLE_SIM_S = 4.0
CLIMB_STICK_Z = 0.9               # throttle 0.8 in PX4's [-1, 1]: above the 0.65 takeoff threshold (PX4 _checkTakeoff)
FORWARD_STICK_X = 0.6
ALTCTL_CLIMB_Z = 0.75             # throttle 0.5
MANUAL_SPEED_TOLERANCE = 0.15     # measured truth velocity within 15 % of the shaped stick command
CENTRED_SPEED_M_S = 0.3           # centred sticks: stopped below 0.3 m/s (MPC_HOLD_MAX_XY 0.8 locks the position)
ALT_HOLD_M = 0.3                  # centred throttle: height within 0.3 m over the hold window


def shaped(stick: float, expo_e: float, dz: float) -> float:
    """PX4's deadzone-then-expo of one stick (autopilot.navigator.stick_shaping: the same closed form)."""
    from autopilot.navigator.stick_shaping import expo_deadzone
    return expo_deadzone(stick, expo_e, dz)


def test_mavsdk_manual_control_plugin_position_and_altitude_control(stack):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.manual_control import ManualControl, ManualControlError, ManualControlResult
    from mavsdk.plugins.param import Param
    from mavsdk.plugins.telemetry import FlightMode, Telemetry

    running, truth = stack
    with mavsdk_system(running.config.ports.api_base) as system:
        telemetry, action, manual, param = Telemetry(system), Action(system), ManualControl(system), Param(system)
        wait_for("MAVSDK health all ok", telemetry.health_all_ok, status=lambda: str(telemetry.health()))
        with pytest.raises(ManualControlError) as refused:
            manual.start_position_control()                  # MAVSDK itself: no input set yet
        assert refused.value.result == ManualControlResult.INPUT_NOT_SET, refused.value
        p = {name: param.get_param_float(name) for name in
             ("MPC_VEL_MANUAL", "MPC_XY_MAN_EXPO", "MPC_Z_MAN_EXPO", "MPC_HOLD_DZ", "MPC_Z_VEL_MAX_UP")}
        sticks = StickStream(manual)
        try:
            wait_for("the first stick inputs sent", lambda: sticks.sent >= 3)
            manual.start_position_control()                  # disarmed: accepted (PX4)
            wait_for("POSCTL in MAVSDK", lambda: telemetry.flight_mode() == FlightMode.POSCTL)
            action.arm()                                     # centred throttle: PX4 allows arming in POSCTL
            wait_for("armed", telemetry.armed)

            sticks.set(z=CLIMB_STICK_Z)
            wait_for("6 m climbed on the throttle", lambda: -truth.pos_ned_m[2] > 6.0, lambda: f"at {truth.pos_ned_m}")
            climb_expected = shaped(2 * CLIMB_STICK_Z - 1, p["MPC_Z_MAN_EXPO"], p["MPC_HOLD_DZ"]) * p["MPC_Z_VEL_MAX_UP"]
            climb = -mean_velocity(truth, 1.0)[2]                 # steady: the climb began 4 m below
            print(f"POSCTL throttle {2 * CLIMB_STICK_Z - 1:.1f}: climb {climb:.3f} m/s for {climb_expected:.3f} commanded")
            assert abs(climb - climb_expected) <= MANUAL_SPEED_TOLERANCE * climb_expected, (climb, climb_expected)
            sticks.set()
            sleep_sim(truth, 3.0)

            sticks.set(x=FORWARD_STICK_X)
            sleep_sim(truth, 6.0)
            v = mean_velocity(truth, 1.0)
            speed = shaped(FORWARD_STICK_X, p["MPC_XY_MAN_EXPO"], p["MPC_HOLD_DZ"]) * p["MPC_VEL_MANUAL"]
            q = truth.latest().q_wxyz
            yaw = math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2))
            v_expected = speed * np.array([math.cos(yaw), math.sin(yaw)])        # forward: the heading frame
            print(f"POSCTL pitch stick {FORWARD_STICK_X}: truth velocity {v} for {v_expected} m/s "
                  f"(heading {math.degrees(yaw):.1f} deg)")
            assert np.linalg.norm(v[:2] - v_expected) <= MANUAL_SPEED_TOLERANCE * speed, (v, v_expected)
            sticks.set()
            sleep_sim(truth, 6.0)
            v = mean_velocity(truth, 1.0)
            print(f"POSCTL centred 6 s later: truth velocity {v}")
            assert np.linalg.norm(v[:2]) < CENTRED_SPEED_M_S, v

            manual.start_altitude_control()
            wait_for("ALTCTL in MAVSDK", lambda: telemetry.flight_mode() == FlightMode.ALTCTL)
            sticks.set(z=ALTCTL_CLIMB_Z)
            sleep_sim(truth, STICK_SETTLE_SIM_S + 2.0)
            climb = -mean_velocity(truth, 2.0)[2]
            climb_expected = shaped(2 * ALTCTL_CLIMB_Z - 1, p["MPC_Z_MAN_EXPO"], p["MPC_HOLD_DZ"]) * p["MPC_Z_VEL_MAX_UP"]
            print(f"ALTCTL throttle {2 * ALTCTL_CLIMB_Z - 1:.1f}: climb {climb:.3f} m/s for {climb_expected:.3f} commanded")
            assert abs(climb - climb_expected) <= MANUAL_SPEED_TOLERANCE * climb_expected, (climb, climb_expected)
            sticks.set()
            sleep_sim(truth, 2.0)                            # braking, then the altitude locks
            sleep_sim(truth, 4.0)
            heights = [-r.pos_ned_m[2] for r in truth.since(truth.t_s - 4.0)]
            print(f"ALTCTL centred throttle: height {min(heights):.2f}..{max(heights):.2f} m over 4 s")
            assert max(heights) - min(heights) <= ALT_HOLD_M, (min(heights), max(heights))

            action.land()
            wait_for("disarm after landing", lambda: not telemetry.armed(), status=lambda: f"at {truth.pos_ned_m}")
            assert telemetry.flight_mode() != FlightMode.RETURN_TO_LAUNCH, "the stick stream read as lost"
        finally:
            sticks.close()
        print(f"{sticks.sent} MANUAL_CONTROL sent at {1 / STICK_PERIOD_WALL_S:g} Hz wall")
        assert sticks.error is None, sticks.error


GPS_OFF_TAKEOFF_M = 8.0
# Descend is level by the estimate, with no horizontal control (PX4 FlightTaskDescend): the vehicle keeps the
# velocity the dead reckoning left it and drifts with the attitude estimate's tilt error; in process, seeds 0-5,
# it landed 1.7-7.6 m from the point (docs/faults.md "Reactions"); 10 m bounds it against a fly-away
GPS_OFF_LANDING_M = 10.0
GPS_OFF_DESCEND_S = (5.5, 8.0)    # EKF2_NOAID_TOUT 5 s + COM_POS_FS_DELAY 1 s, and the client's wall time at --speed 0


def test_mavsdk_failure_plugin_gps_off_descends_and_lands_near_the_point(stack):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.failure import Failure, FailureType, FailureUnit
    from mavsdk.plugins.param import Param
    from mavsdk.plugins.telemetry import FlightMode, Telemetry

    running, truth = stack
    with mavsdk_system(running.config.ports.api_base) as system:
        telemetry, action, param = Telemetry(system), Action(system), Param(system)
        wait_for("MAVSDK health all ok", telemetry.health_all_ok, status=lambda: str(telemetry.health()))
        param.set_param_int("SYS_FAILURE_EN", 1)
        failure = Failure(system)         # after the parameter: the plugin reads SYS_FAILURE_EN when it starts
        # the manual-control test before this one stopped its stick stream: let the vehicle see the signal
        # lost before arming, so that it is not a loss in flight (PX4: lost at arming, ignored); the signal
        # counts as present within COM_RC_LOSS_T (0.5 s) on the sim clock or on the wall clock
        # (commander/manual_signal.py), so wait for both
        time.sleep(1.0)
        sleep_sim(truth, 1.0)
        action.set_takeoff_altitude(GPS_OFF_TAKEOFF_M)
        action.arm()
        action.takeoff()
        wait_for("hold after takeoff", lambda: telemetry.flight_mode() == FlightMode.HOLD
                 and -truth.pos_ned_m[2] > GPS_OFF_TAKEOFF_M - 0.5, status=lambda: f"at {truth.pos_ned_m}")
        sleep_sim(truth, 2.0)
        point, t_fault = truth.pos_ned_m.copy(), truth.t_s
        failure.inject(FailureUnit.SENSOR_GPS, FailureType.OFF, 0)
        wait_for("Descend (AUTO.LAND) after the GPS loss", lambda: telemetry.flight_mode() == FlightMode.LAND,
                 status=lambda: f"{telemetry.flight_mode()} at {truth.pos_ned_m}")
        descend_s = truth.t_s - t_fault
        wait_for("disarmed after the Descend", lambda: not telemetry.armed(), status=lambda: f"at {truth.pos_ned_m}")
        end = truth.pos_ned_m.copy()
        off_m = float(np.hypot(*(end - point)[:2]))
        print(f"GPS off: Descend {descend_s:.2f} s of simulation time after the injection; landed {off_m:.2f} m "
              f"from the point of the failure (truth), at {end}")
        failure.inject(FailureUnit.SENSOR_GPS, FailureType.OK, 0)
        param.set_param_int("SYS_FAILURE_EN", 0)
        assert GPS_OFF_DESCEND_S[0] <= descend_s <= GPS_OFF_DESCEND_S[1], descend_s
        assert off_m <= GPS_OFF_LANDING_M, (point, end)
        assert -end[2] < 0.5, f"not on the ground: {end}"
