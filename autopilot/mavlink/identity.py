"""Who the autopilot says it is: AUTOPILOT_VERSION contents."""
from __future__ import annotations

import hashlib
from importlib import metadata

from pymavlink.dialects.v20 import common as mavlink

# Only what this implementation really supports: MAVLink 2 framing, COMMAND_INT, PX4's bytewise
# encoding of integer parameters in PARAM_VALUE/PARAM_SET, the mission protocol with
# MISSION_ITEM_INT and legacy MISSION_ITEM for missions, geofence and rally points
# (mission_protocol.py), and the offboard setpoint messages (offboard_receiver.py), as PX4
# advertises them (PX4 src/modules/mavlink/mavlink_main.cpp send_autopilot_capabilities:
# MISSION_FLOAT, MISSION_INT, MISSION_FENCE, MISSION_RALLY, SET_ATTITUDE_TARGET,
# SET_POSITION_TARGET_LOCAL_NED; MAVSDK refuses to upload a mission without MISSION_INT).
# SET_POSITION_TARGET_GLOBAL_INT is advertised too: PX4 v1.14 handles the message but leaves the
# bit out. No FTP, no terrain, no actuator targets.
CAPABILITIES = (
    mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
)

FIRMWARE_VERSION_TYPE_DEV = 0  # MAVLink FIRMWARE_VERSION_TYPE_DEV

# The PX4 release whose MAVLink behaviour this interface follows (mode encoding up to
# AUTO.VTOL_TAKEOFF, parameter protocol, command set): reported as flight_sw_version so ground
# stations apply their current-PX4 code paths (QGroundControl warns about "unpredictable
# results" below PX4 1.4.1). Marked as a development build, not a PX4 release; this project's
# own version goes in middleware_sw_version.
PX4_INTERFACE_VERSION = (1, 14, 0)


def package_version() -> str:
    try:
        return metadata.version("mavsitl")
    except metadata.PackageNotFoundError:
        return "0.0.0"


def version_word(major: int, minor: int, patch: int, release_type: int = FIRMWARE_VERSION_TYPE_DEV) -> int:
    """PX4's layout: major << 24 | minor << 16 | patch << 8 | FIRMWARE_VERSION_TYPE."""
    for part in (major, minor, patch):
        if not 0 <= part <= 255:
            raise ValueError(f"version parts must be 0..255, got {major}.{minor}.{patch}")
    return (major << 24) | (minor << 16) | (patch << 8) | (release_type & 0xFF)


def parse_version(version: str) -> tuple[int, int, int]:
    """'0.1.0', '1.2.3rc1+local' -> (major, minor, patch); missing or odd parts count as 0."""
    parts = version.split("+")[0].split(".")
    nums = []
    for p in (parts + ["0", "0", "0"])[:3]:
        digits = ""
        for ch in p:
            if not ch.isdigit():
                break
            digits += ch
        nums.append(min(255, int(digits)) if digits else 0)
    return nums[0], nums[1], nums[2]


def flight_sw_version() -> int:
    return version_word(*PX4_INTERFACE_VERSION)


def middleware_sw_version() -> int:
    """This project's own version, in the same layout."""
    return version_word(*parse_version(package_version()))


def vehicle_uid(system_id: int) -> int:
    """A stable 64-bit id per instance (MAVLink requires a unique non-zero uid per vehicle)."""
    digest = hashlib.blake2b(f"mavsitl autopilot system {system_id}".encode(), digest_size=8).digest()
    return int.from_bytes(digest, "little") or 1
