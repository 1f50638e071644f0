"""Who the autopilot says it is: AUTOPILOT_VERSION contents."""
from __future__ import annotations

import hashlib
from importlib import metadata

from pymavlink.dialects.v20 import common as mavlink

# Only what this implementation really supports: MAVLink 2 framing, COMMAND_INT, and
# PX4's bytewise encoding of integer parameters in PARAM_VALUE/PARAM_SET. No missions,
# no offboard setpoints, no FTP, no terrain, no fence or rally points.
CAPABILITIES = (
    mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
)

FIRMWARE_VERSION_TYPE_DEV = 0  # MAVLink FIRMWARE_VERSION_TYPE_DEV


def package_version() -> str:
    try:
        return metadata.version("mavsitl")
    except metadata.PackageNotFoundError:
        return "0.0.0"


def flight_sw_version(version: str | None = None, release_type: int = FIRMWARE_VERSION_TYPE_DEV) -> int:
    """PX4's layout: major << 24 | minor << 16 | patch << 8 | FIRMWARE_VERSION_TYPE.

    The version is this project's own (a development build), not a PX4 release number.
    """
    parts = (version or package_version()).split("+")[0].split(".")
    nums = []
    for p in (parts + ["0", "0", "0"])[:3]:
        digits = "".join(ch for ch in p if ch.isdigit())
        nums.append(min(255, int(digits)) if digits else 0)
    major, minor, patch = nums
    return (major << 24) | (minor << 16) | (patch << 8) | (release_type & 0xFF)


def vehicle_uid(system_id: int) -> int:
    """A stable 64-bit id per instance (MAVLink requires a unique non-zero uid per vehicle)."""
    digest = hashlib.blake2b(f"mavsitl autopilot system {system_id}".encode(), digest_size=8).digest()
    return int.from_bytes(digest, "little") or 1
