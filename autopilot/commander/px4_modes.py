"""PX4's flight-mode encoding on MAVLink.

HEARTBEAT.custom_mode carries PX4's main mode in bits 16-23 and its sub mode in bits 24-31
(bits 0-15 reserved, zero). Source: PX4 src/modules/commander/px4_custom_mode.h (union
px4_custom_mode: uint16 reserved, uint8 main_mode, uint8 sub_mode, little endian).
HEARTBEAT.base_mode carries MAV_MODE_FLAG bits, set per mode as PX4's mavlink module does
(get_mavlink_navigation_mode in src/modules/mavlink/mavlink_messages.cpp).
"""
from __future__ import annotations

from typing import NamedTuple

# PX4_CUSTOM_MAIN_MODE (px4_custom_mode.h)
MAIN_MANUAL = 1
MAIN_ALTCTL = 2
MAIN_POSCTL = 3
MAIN_AUTO = 4
MAIN_ACRO = 5
MAIN_OFFBOARD = 6
MAIN_STABILIZED = 7
MAIN_RATTITUDE_LEGACY = 8
MAIN_SIMPLE = 9        # reserved by PX4, never used
MAIN_TERMINATION = 10

# PX4_CUSTOM_SUB_MODE_AUTO (px4_custom_mode.h)
SUB_AUTO_READY = 1
SUB_AUTO_TAKEOFF = 2
SUB_AUTO_LOITER = 3
SUB_AUTO_MISSION = 4
SUB_AUTO_RTL = 5
SUB_AUTO_LAND = 6
# 7 was RTGS, deleted in PX4 (2020-03-05)
SUB_AUTO_FOLLOW_TARGET = 8
SUB_AUTO_PRECLAND = 9
SUB_AUTO_VTOL_TAKEOFF = 10

# PX4_CUSTOM_SUB_MODE_POSCTL
SUB_POSCTL_POSCTL = 0
SUB_POSCTL_ORBIT = 1

# MAV_MODE_FLAG (MAVLink common.xml)
FLAG_CUSTOM_MODE_ENABLED = 1
FLAG_TEST_ENABLED = 2
FLAG_AUTO_ENABLED = 4
FLAG_GUIDED_ENABLED = 8
FLAG_STABILIZE_ENABLED = 16
FLAG_HIL_ENABLED = 32
FLAG_MANUAL_INPUT_ENABLED = 64
FLAG_SAFETY_ARMED = 128

_AUTO_FLAGS = FLAG_AUTO_ENABLED | FLAG_STABILIZE_ENABLED | FLAG_GUIDED_ENABLED  # PX4 auto_mode_flags

MAIN_MODE_NAMES = {
    MAIN_MANUAL: "MANUAL", MAIN_ALTCTL: "ALTCTL", MAIN_POSCTL: "POSCTL", MAIN_AUTO: "AUTO",
    MAIN_ACRO: "ACRO", MAIN_OFFBOARD: "OFFBOARD", MAIN_STABILIZED: "STABILIZED",
    MAIN_RATTITUDE_LEGACY: "RATTITUDE", MAIN_TERMINATION: "TERMINATION",
}
AUTO_SUB_MODE_NAMES = {
    SUB_AUTO_READY: "READY", SUB_AUTO_TAKEOFF: "TAKEOFF", SUB_AUTO_LOITER: "LOITER",
    SUB_AUTO_MISSION: "MISSION", SUB_AUTO_RTL: "RTL", SUB_AUTO_LAND: "LAND",
    SUB_AUTO_FOLLOW_TARGET: "FOLLOW_TARGET", SUB_AUTO_PRECLAND: "PRECLAND",
    SUB_AUTO_VTOL_TAKEOFF: "VTOL_TAKEOFF",
}


class Px4Mode(NamedTuple):
    main_mode: int
    sub_mode: int


def encode_custom_mode(main_mode: int, sub_mode: int = 0) -> int:
    """PX4 custom_mode word: main mode in bits 16-23, sub mode in bits 24-31."""
    if not (0 <= main_mode <= 255 and 0 <= sub_mode <= 255):
        raise ValueError(f"PX4 main/sub mode must be 0..255, got {main_mode}/{sub_mode}")
    return (main_mode << 16) | (sub_mode << 24)


def decode_custom_mode(custom_mode: int) -> Px4Mode:
    return Px4Mode((custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF)


def mode_name(main_mode: int, sub_mode: int) -> str:
    """Readable name, e.g. 'POSCTL', 'AUTO.LOITER'; 'UNKNOWN(m/s)' for modes PX4 does not have."""
    main = MAIN_MODE_NAMES.get(main_mode)
    if main is None:
        return f"UNKNOWN({main_mode}/{sub_mode})"
    if main_mode == MAIN_AUTO:
        sub = AUTO_SUB_MODE_NAMES.get(sub_mode)
        return f"AUTO.{sub}" if sub else f"AUTO.UNKNOWN({sub_mode})"
    if main_mode == MAIN_POSCTL and sub_mode == SUB_POSCTL_ORBIT:
        return "POSCTL.ORBIT"
    return main


def normalize_requested_mode(main_mode: int, sub_mode: int) -> Px4Mode | None:
    """The PX4 mode a DO_SET_MODE / SET_MODE request names, or None if PX4 has no such mode.

    As PX4's commander does: AUTO with sub mode 0 means AUTO.MISSION; main modes other than
    AUTO and POSCTL have no sub modes, so their sub mode field is ignored.
    """
    if main_mode not in MAIN_MODE_NAMES:
        return None
    if main_mode == MAIN_AUTO:
        if sub_mode == 0:
            return Px4Mode(MAIN_AUTO, SUB_AUTO_MISSION)
        return Px4Mode(main_mode, sub_mode) if sub_mode in AUTO_SUB_MODE_NAMES else None
    if main_mode == MAIN_POSCTL:
        return Px4Mode(main_mode, sub_mode) if sub_mode in (SUB_POSCTL_POSCTL, SUB_POSCTL_ORBIT) else None
    return Px4Mode(main_mode, 0)


def base_mode_flags(main_mode: int, sub_mode: int, armed: bool, multicopter: bool = True) -> int:
    """HEARTBEAT.base_mode for a PX4 mode, as PX4 fills it (HIL flag never set: this is SITL)."""
    flags = FLAG_CUSTOM_MODE_ENABLED
    if armed:
        flags |= FLAG_SAFETY_ARMED
    if main_mode == MAIN_MANUAL:
        flags |= FLAG_MANUAL_INPUT_ENABLED | (FLAG_STABILIZE_ENABLED if multicopter else 0)
    elif main_mode in (MAIN_ACRO, MAIN_RATTITUDE_LEGACY, MAIN_TERMINATION):
        flags |= FLAG_MANUAL_INPUT_ENABLED
    elif main_mode in (MAIN_STABILIZED, MAIN_ALTCTL):
        flags |= FLAG_MANUAL_INPUT_ENABLED | FLAG_STABILIZE_ENABLED
    elif main_mode == MAIN_POSCTL:
        flags |= FLAG_MANUAL_INPUT_ENABLED | FLAG_STABILIZE_ENABLED | FLAG_GUIDED_ENABLED
    elif main_mode in (MAIN_AUTO, MAIN_OFFBOARD):
        flags |= _AUTO_FLAGS
    return flags
