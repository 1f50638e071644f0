"""A synthetic .tlog of a short flight, written with TlogWriter and pymavlink's encoders, and
the values it holds, for the tlog reader and plot tests."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.tlog import TlogWriter

START_US = 1_767_225_600_000_000     # record time of step 0: 2026-01-01 00:00:00 UTC, us
BOOT_MS0 = 1000                      # vehicle clock at step 0, ms
STEP_MS = 20                         # 50 Hz
ARM_STEP = 50                        # HEARTBEAT says armed from this step on
HEARTBEAT_EVERY = 10                 # steps
POSITION_CONTROL_STEP = 60           # POSITION_TARGET_LOCAL_NED ignores x, y, z (NaN) before this
SERVO_CHANNELS_USED = 4


def position_m(k: int) -> tuple[float, float, float]:
    return 0.01 * k, -0.02 * k, -0.05 * min(k, 100)


def euler_rad(k: int) -> tuple[float, float, float]:
    return 0.1 * math.sin(0.05 * k), -0.05 * math.cos(0.05 * k), 0.002 * k


def target_m(k: int) -> tuple[float, float, float]:
    return 0.5, -1.0, -5.0 + 0.001 * k


def euler_sp_rad(k: int) -> tuple[float, float, float]:
    return 0.08 * math.sin(0.05 * k), -0.04, 0.3


def pwm_us(k: int, channel: int) -> int:
    return 1000 + 5 * k + 10 * channel


def q_from_euler(roll: float, pitch: float, yaw: float) -> list[float]:
    """ZYX Euler -> [w, x, y, z] (body FRD -> NED)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy]


@dataclass
class Sender:
    system_id: int
    component_id: int
    encoder: mavlink.MAVLink = field(init=False)

    def __post_init__(self) -> None:
        self.encoder = mavlink.MAVLink(None, self.system_id, self.component_id)

    def frame(self, build) -> bytes:
        enc = self.encoder
        data = build(enc).pack(enc)
        enc.seq = (enc.seq + 1) & 0xFF
        return data


def vehicle_frames(k: int, sender: Sender, servo_time_us0: int) -> list[bytes]:
    boot_ms = BOOT_MS0 + STEP_MS * k
    frames = []
    if k % HEARTBEAT_EVERY == 0:
        base_mode = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if k >= ARM_STEP:
            base_mode |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        frames.append(sender.frame(lambda e: e.heartbeat_encode(
            mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, base_mode, 0, 4)))
    roll, pitch, yaw = euler_rad(k)
    frames.append(sender.frame(lambda e: e.attitude_encode(boot_ms, roll, pitch, yaw, 0, 0, 0)))
    x, y, z = position_m(k)
    frames.append(sender.frame(lambda e: e.local_position_ned_encode(boot_ms, x, y, z, 0, 0, 0)))
    ignore = 0 if k >= POSITION_CONTROL_STEP else 0b111
    # ignored axes carry NaN, as PX4 sends them
    tx, ty, tz = target_m(k) if not ignore else (math.nan,) * 3
    frames.append(sender.frame(lambda e: e.position_target_local_ned_encode(
        boot_ms, mavlink.MAV_FRAME_LOCAL_NED, ignore, tx, ty, tz, 0, 0, 0, 0, 0, 0, 0, 0)))
    q = q_from_euler(*euler_sp_rad(k))
    frames.append(sender.frame(lambda e: e.attitude_target_encode(boot_ms, 0, q, 0, 0, 0, 0.5)))
    servo_us = (servo_time_us0 + STEP_MS * 1000 * k) & 0xFFFFFFFF
    pwm = [pwm_us(k, c) if c < SERVO_CHANNELS_USED else 0 for c in range(16)]
    frames.append(sender.frame(lambda e: e.servo_output_raw_encode(servo_us, 0, *pwm)))
    return frames


def write_flight_tlog(path, steps: int = 200, servo_time_us0: int = BOOT_MS0 * 1000,
                      lpos_nan_steps: tuple[int, ...] = ()) -> list[tuple[int, int]]:
    """System 1 / component 1 flies (all six message kinds); system 2 sends positions with
    x = 100 + k m; a GCS (255/190) its heartbeat; system 1 component 100 an ATTITUDE that the
    reader must ignore. LOCAL_POSITION_NED of system 1 carries NaN x at lpos_nan_steps.
    Returns the (offset, length) of every record, in file order."""
    vehicle, other = Sender(1, 1), Sender(2, 1)
    gcs, camera = Sender(255, 190), Sender(1, 100)
    records = []
    offset = 0
    with TlogWriter.open(path) as writer:
        for k in range(steps):
            t_us = START_US + STEP_MS * 1000 * k
            frames = vehicle_frames(k, vehicle, servo_time_us0)
            if k in lpos_nan_steps:
                frames.append(vehicle.frame(lambda e: e.local_position_ned_encode(
                    BOOT_MS0 + STEP_MS * k, math.nan, 0, 0, 0, 0, 0)))
            frames.append(other.frame(lambda e: e.local_position_ned_encode(
                BOOT_MS0 + STEP_MS * k, 100.0 + k, 0, -1, 0, 0, 0)))
            frames.append(other.frame(lambda e: e.attitude_encode(
                BOOT_MS0 + STEP_MS * k, 0.0, 0.0, 1.0, 0, 0, 0)))
            frames.append(camera.frame(lambda e: e.attitude_encode(
                BOOT_MS0 + STEP_MS * k, 1.0, 1.0, 1.0, 0, 0, 0)))
            if k % HEARTBEAT_EVERY == 0:
                frames.append(gcs.frame(lambda e: e.heartbeat_encode(
                    mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)))
            for frame in frames:
                writer.write(t_us, frame)
                records.append((offset, 8 + len(frame)))
                offset += 8 + len(frame)
    return records
