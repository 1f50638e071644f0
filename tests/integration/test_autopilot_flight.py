"""`autopilot run` + `sitl run --speed 4`, driven over the GCS MAVLink link: arm, takeoff, hold,
HIL outage mid-air (simulator frozen, GCS still served, flight continues), GCS-link-loss
failsafe (the ground station falls silent), land, auto-disarm, back to Hold."""
from __future__ import annotations

import math
import os
import signal
import struct
import time

from pymavlink.dialects.v20 import common as mavlink

from autopilot.commander.px4_modes import decode_custom_mode, mode_name
from autopilot_process import Processes, free_port

# The simulator runs at 4x real time. The GCS-loss timeout needs COM_DL_LOSS_T of silence on the
# wall clock and in sim time both (a live ground station is never lost at any --speed), so at 4x
# the failsafe comes COM_DL_LOSS_T wall seconds after the station falls silent.
SIM_SPEED = "4"
HEARTBEAT_PERIOD_S = 0.1   # wall


class Gcs:
    """A minimal ground station on the autopilot's GCS remote port (pymavlink, no auto-heartbeat)."""

    def __init__(self, port: int) -> None:
        import socket
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.2)
        self.mav = mavlink.MAVLink(None, 255, 190)
        self.parser = mavlink.MAVLink(None)
        self.parser.robust_parsing = True
        self.vehicle = None
        self.texts: list[str] = []
        self.heartbeat = None
        self.heartbeat_count = 0
        self.position = None      # last GLOBAL_POSITION_INT
        self.sys_time_ms = 0      # time_boot_ms of the last ATTITUDE (the autopilot's sim-time clock)
        self.text_times_ms: list[int] = []
        self.acks: dict[int, int] = {}
        self.params: dict[str, float] = {}
        self.send_heartbeats = True
        self.last_hb_wall_s = 0.0           # wall time of the last heartbeat sent
        self.last_hb_sys_time_ms = 0  # and the vehicle's time then

    def pump(self, duration_s: float) -> None:
        deadline = time.monotonic() + duration_s
        while time.monotonic() < deadline:
            if self.send_heartbeats and self.vehicle and time.monotonic() - self.last_hb_wall_s > HEARTBEAT_PERIOD_S:
                self.last_hb_wall_s, self.last_hb_sys_time_ms = time.monotonic(), self.sys_time_ms
                self._send(self.mav.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0))
            try:
                data, addr = self.sock.recvfrom(65536)
            except OSError:
                continue
            self.vehicle = addr
            for msg in self.parser.parse_buffer(data) or []:
                kind = msg.get_type()
                if kind == "HEARTBEAT":
                    self.heartbeat = msg
                    self.heartbeat_count += 1
                elif kind == "STATUSTEXT":
                    self.texts.append(msg.text)
                    self.text_times_ms.append(self.sys_time_ms)
                elif kind == "GLOBAL_POSITION_INT":
                    self.position = msg
                elif kind == "ATTITUDE":          # 15 Hz: the vehicle's time, finely
                    self.sys_time_ms = msg.time_boot_ms
                elif kind == "COMMAND_ACK":
                    self.acks[msg.command] = msg.result
                elif kind == "PARAM_VALUE":
                    self.params[msg.param_id] = msg.param_value

    def _send(self, msg) -> None:
        self.sock.sendto(msg.pack(self.mav), self.vehicle)

    def command(self, command: int, *params: float) -> int:
        p = list(params) + [0.0] * (7 - len(params))
        self.acks.pop(command, None)
        self._send(self.mav.command_long_encode(1, 1, command, 0, *p))
        deadline = time.monotonic() + 5.0
        while command not in self.acks and time.monotonic() < deadline:
            self.pump(0.05)
        assert command in self.acks, f"no COMMAND_ACK for {command}; texts {self.texts[-5:]}"
        return self.acks[command]

    def set_param(self, name: str, value: int) -> None:
        """PARAM_SET of an INT32 parameter, bytewise in the float field as PX4 expects; waits for the echo."""
        as_float = struct.unpack("<f", struct.pack("<i", int(value)))[0]
        self.params.pop(name, None)
        self._send(self.mav.param_set_encode(1, 1, name.encode(), as_float, mavlink.MAV_PARAM_TYPE_INT32))
        self.wait(lambda: name in self.params, 5.0, f"PARAM_VALUE echo of {name}")
        echoed = struct.unpack("<i", struct.pack("<f", self.params[name]))[0]
        assert echoed == value, f"{name} echoed {echoed}, set {value}"

    @property
    def mode(self) -> str:
        return mode_name(*decode_custom_mode(self.heartbeat.custom_mode)) if self.heartbeat else "?"

    @property
    def armed(self) -> bool:
        return bool(self.heartbeat and self.heartbeat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    @property
    def rel_alt_m(self) -> float:
        return self.position.relative_alt / 1000.0 if self.position else math.nan

    def wait(self, predicate, timeout_s: float, what: str) -> float:
        start = time.monotonic()
        while not predicate():
            if time.monotonic() - start > timeout_s:
                raise AssertionError(f"{what}: not within {timeout_s} s wall; mode {self.mode}, armed "
                                     f"{self.armed}, alt {self.rel_alt_m:.2f} m, texts {self.texts[-8:]}")
            self.pump(0.05)
        return time.monotonic() - start

    def close(self) -> None:
        self.sock.close()


def test_takeoff_hold_hil_outage_gcs_loss_failsafe_land_and_auto_disarm():
    hil, gcs_port = free_port(), free_port()
    ports = ["--gcs-remote-port", str(gcs_port), "--gcs-bind-port", str(free_port()),
             "--api-remote-port", str(free_port()), "--api-bind-port", str(free_port())]
    gcs = Gcs(gcs_port)
    try:
        with Processes() as procs:
            sim = procs.sitl("--speed", SIM_SPEED, "--no-zenoh", "--hil-port", str(hil))
            ap = procs.autopilot("--hil", f"udp:127.0.0.1:{hil}", "--no-zenoh", *ports)
            gcs.wait(lambda: gcs.heartbeat is not None, 30.0, "first heartbeat")
            assert gcs.mode == "AUTO.LOITER", gcs.mode
            gcs.set_param("NAV_DLL_ACT", 3)      # GCS loss -> Land
            gcs.set_param("COM_DL_LOSS_T", 5)
            gcs.wait(lambda: gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0, 60.0, "arming")
            gcs.wait(lambda: gcs.armed, 5.0, "armed in the HEARTBEAT")
            home_amsl_m = gcs.position.alt / 1000.0 - gcs.rel_alt_m
            assert gcs.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan,
                               home_amsl_m + 5.0) == 0
            gcs.wait(lambda: gcs.mode == "AUTO.LOITER" and gcs.rel_alt_m > 4.0, 60.0, "takeoff complete")
            gcs.pump(1.0)
            assert abs(gcs.rel_alt_m - 5.0) < 0.6, f"holding at {gcs.rel_alt_m:.2f} m, want 5 m"

            # the simulator freezes mid-air: the HIL link is lost, the GCS link stays alive
            mark = ap.line_count
            os.kill(sim.proc.pid, signal.SIGSTOP)
            try:
                ap.wait_for_line(r"HIL link lost: .*\(armed, in the air\)", 10.0, after=mark)
                beats_before = gcs.heartbeat_count
                gcs.pump(2.5)
                assert gcs.heartbeat_count - beats_before >= 2, "no GCS heartbeats while the HIL link was down"
            finally:
                os.kill(sim.proc.pid, signal.SIGCONT)
            ap.wait_for_line(r"HIL link back after .*continuing the flight", 10.0, after=mark)
            gcs.pump(2.0)
            assert gcs.armed and gcs.mode == "AUTO.LOITER", (gcs.armed, gcs.mode)
            assert abs(gcs.rel_alt_m - 5.0) < 0.6, f"after the outage holding at {gcs.rel_alt_m:.2f} m"

            gcs.send_heartbeats = False                       # the ground station goes quiet
            # silence counts from the last heartbeat sent (on a loaded machine this process may
            # not have run for a while before this line)
            t_silent_ms, t_silent_wall_s = gcs.last_hb_sys_time_ms, gcs.last_hb_wall_s
            failsafe_text = "Failsafe: GCS link lost, landing"
            gcs.wait(lambda: failsafe_text in gcs.texts, 60.0, "GCS-loss failsafe")
            wall_s = time.monotonic() - t_silent_wall_s
            elapsed_s = (gcs.text_times_ms[gcs.texts.index(failsafe_text)] - t_silent_ms) / 1000.0
            # the last heartbeat left up to one period (0.1 s wall) before the silence; the loss is
            # seen at the first commander step with 5 s behind on both clocks, so whichever clock
            # passed 5 s last did so just before (the text reaches this station within its polls)
            late = 5.0 + 1.5
            assert wall_s > 5.0 - HEARTBEAT_PERIOD_S and elapsed_s > 5.0 - HEARTBEAT_PERIOD_S * float(SIM_SPEED), (
                f"failsafe {wall_s:.2f} s wall, {elapsed_s:.2f} s sim after the silence: before COM_DL_LOSS_T 5 s")
            assert wall_s < late or elapsed_s < late, (
                f"failsafe {wall_s:.2f} s wall, {elapsed_s:.2f} s sim after the silence: late on both clocks")
            gcs.wait(lambda: gcs.mode == "AUTO.LAND", 5.0, "Land mode in the HEARTBEAT")

            gcs.wait(lambda: not gcs.armed, 90.0, "auto-disarm after landing")
            gcs.pump(1.0)
            assert gcs.mode == "AUTO.LOITER", f"after an auto-disarm in Land: {gcs.mode}"
            assert abs(gcs.rel_alt_m) < 0.6, f"disarmed at {gcs.rel_alt_m:.2f} m"
            texts = " | ".join(gcs.texts)
            order = [texts.find(t) for t in ("Landing detected", "Disarmed (auto: landed)")]
            assert -1 not in order and order == sorted(order), texts
            assert ap.stop() == 0
    finally:
        gcs.close()
