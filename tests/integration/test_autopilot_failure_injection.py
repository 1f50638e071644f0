"""`autopilot run` against a scripted simulator, failures injected over MAVLink as MAVSDK's failure
plugin sends them (MAV_CMD_INJECT_FAILURE): a stopped motor's output goes to 0 in
HIL_ACTUATOR_CONTROLS, a GPS switched off disappears from GPS_RAW_INT and from the health bits, a
magnetometer switched off turns its health bit off, and OK brings each back."""
from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from autopilot_process import Processes, free_port
from contract.hil_timing import SENSOR_PERIOD_US
from scripted_sim import ScriptedGcs, ScriptedSim

S = mavlink
GPS_EVERY = 25            # HIL_GPS at 10 Hz of the 250 Hz sensor steps


class Run:
    """The scripted vehicle at rest, stepped in lockstep, the ground station serviced every 0.1 s."""

    def __init__(self, sim: ScriptedSim, gcs: ScriptedGcs) -> None:
        self.sim, self.gcs, self.k, self.reply = sim, gcs, 0, None
        self.gps_on = True

    def steps(self, n: int, until=None) -> bool:
        for _ in range(n):
            self.k += 1
            t_us = self.k * SENSOR_PERIOD_US
            msgs = [self.sim.sensor(t_us)]
            if self.gps_on and self.k % GPS_EVERY == 0:
                msgs.append(self.sim.gps(t_us))
            self.reply = self.sim.step(t_us, *msgs)
            if self.k % GPS_EVERY == 0:
                self.gcs.service()
                if self.gcs.peer is not None:
                    self.gcs.send_heartbeat()
                if until is not None and until():
                    return True
        return until is None

    def command(self, command: int, *params: float, within_steps: int = 250) -> int:
        self.gcs.command(command, *params)
        assert self.steps(within_steps, lambda: command in self.gcs.acks), f"no COMMAND_ACK for {command}"
        return self.gcs.acks[command]

    def health(self) -> int:
        return self.gcs.latest["SYS_STATUS"].onboard_control_sensors_health


def test_injected_motor_gps_and_mag_failures_reach_the_outputs_and_the_health_bits():
    sim, gcs = ScriptedSim(), ScriptedGcs()
    try:
        with Processes() as procs:
            ap = procs.autopilot("--hil", f"udp:127.0.0.1:{sim.port}", "--no-zenoh", "--airframe", "quad_x",
                                 "--gcs-remote-port", str(gcs.port), "--gcs-bind-port", str(free_port()),
                                 "--api-remote-port", str(free_port()), "--api-bind-port", str(free_port()))
            sim.wait_for("HEARTBEAT", 20.0)
            run = Run(sim, gcs)
            assert run.steps(500, lambda: gcs.peer is not None), "no GCS traffic from the autopilot"
            inject = S.MAV_CMD_INJECT_FAILURE
            denied = run.command(inject, S.FAILURE_UNIT_SENSOR_GPS, S.FAILURE_TYPE_OFF, 0)
            assert denied == S.MAV_RESULT_DENIED, f"ack {denied} while SYS_FAILURE_EN is 0; texts {gcs.texts}"
            gcs.set_int_param("SYS_FAILURE_EN", 1)
            run.steps(50)
            # 14 s of sim time: past EKF2_REQ_GPS_H, the checks pass and it arms (idle on the ground)
            assert run.steps(3500, lambda: run.command(S.MAV_CMD_COMPONENT_ARM_DISARM, 1) == S.MAV_RESULT_ACCEPTED), \
                f"never armed: {gcs.texts[-5:]}"
            run.steps(50)
            idle = list(run.reply.controls[:4])
            assert min(idle) > 0.0, f"armed idle outputs {idle}"
            assert run.command(inject, S.FAILURE_UNIT_SYSTEM_MOTOR, S.FAILURE_TYPE_OFF, 2) == S.MAV_RESULT_ACCEPTED
            run.steps(5)
            stopped = list(run.reply.controls[:4])
            assert stopped[1] == 0.0 and min(stopped[0], stopped[2], stopped[3]) > 0.0, \
                f"motor 2 off: outputs {stopped} (idle {idle})"
            assert run.command(inject, S.FAILURE_UNIT_SYSTEM_MOTOR, S.FAILURE_TYPE_OK, 0) == S.MAV_RESULT_ACCEPTED
            run.steps(5)
            assert run.reply.controls[1] > 0.0, list(run.reply.controls[:4])

            healthy = lambda: bool(run.health() & S.MAV_SYS_STATUS_SENSOR_GPS       # noqa: E731
                                   and run.health() & S.MAV_SYS_STATUS_SENSOR_3D_MAG)
            assert run.steps(750, healthy), f"GPS and mag never healthy: {run.health():#x}, {gcs.texts[-4:]}"
            assert run.command(inject, S.FAILURE_UNIT_SENSOR_GPS, S.FAILURE_TYPE_OFF, 0) == S.MAV_RESULT_ACCEPTED
            assert run.command(inject, S.FAILURE_UNIT_SENSOR_MAG, S.FAILURE_TYPE_OFF, 0) == S.MAV_RESULT_ACCEPTED
            run.steps(500)                                  # 2 s: past the estimator's 1 s sensor timeout
            raw = gcs.latest["GPS_RAW_INT"]
            assert raw.fix_type == S.GPS_FIX_TYPE_NO_GPS, raw
            health = run.health()
            assert not health & S.MAV_SYS_STATUS_SENSOR_GPS and not health & S.MAV_SYS_STATUS_SENSOR_3D_MAG, \
                f"health bits {health:#x} with GPS and mag off"
            assert "Failure injected: GPS off" in gcs.texts and "Failure injected: mag off" in gcs.texts, gcs.texts
            assert run.command(inject, S.FAILURE_UNIT_SENSOR_GPS, S.FAILURE_TYPE_OK, 0) == S.MAV_RESULT_ACCEPTED
            assert run.command(inject, S.FAILURE_UNIT_SENSOR_MAG, S.FAILURE_TYPE_OK, 0) == S.MAV_RESULT_ACCEPTED
            assert run.steps(2500, healthy), f"health {run.health():#x} did not come back after OK"
            assert ap.stop() == 0, ap.text()
    finally:
        sim.close()
        gcs.close()
