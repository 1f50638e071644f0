"""PX4 custom_mode encoding and base_mode flags (px4_custom_mode.h, mavlink_messages.cpp)."""
from pymavlink import mavutil

from autopilot.commander import px4_modes as pm


def test_custom_mode_bit_layout_main_16_23_sub_24_31():
    word = pm.encode_custom_mode(pm.MAIN_AUTO, pm.SUB_AUTO_LOITER)
    assert word == (4 << 16) | (3 << 24) == 0x03040000, hex(word)
    assert word & 0xFFFF == 0, hex(word)
    assert pm.decode_custom_mode(word) == (pm.MAIN_AUTO, pm.SUB_AUTO_LOITER)


def test_every_mode_round_trips_and_pymavlink_names_it_like_px4():
    expected = {
        (pm.MAIN_MANUAL, 0): "MANUAL", (pm.MAIN_ALTCTL, 0): "ALTCTL", (pm.MAIN_POSCTL, 0): "POSCTL",
        (pm.MAIN_AUTO, pm.SUB_AUTO_MISSION): "MISSION", (pm.MAIN_AUTO, pm.SUB_AUTO_LOITER): "LOITER",
        (pm.MAIN_AUTO, pm.SUB_AUTO_RTL): "RTL", (pm.MAIN_AUTO, pm.SUB_AUTO_LAND): "LAND",
        (pm.MAIN_AUTO, pm.SUB_AUTO_TAKEOFF): "TAKEOFF", (pm.MAIN_OFFBOARD, 0): "OFFBOARD",
        (pm.MAIN_STABILIZED, 0): "STABILIZED", (pm.MAIN_ACRO, 0): "ACRO",
    }
    for (main, sub), name in expected.items():
        word = pm.encode_custom_mode(main, sub)
        assert pm.decode_custom_mode(word) == (main, sub)
        got = mavutil.interpret_px4_mode(pm.base_mode_flags(main, sub, armed=False), word)
        assert got == name, f"{main}/{sub}: pymavlink reads {got!r}, expected {name!r}"


def test_pymavlink_set_mode_table_matches_our_flags_for_auto_modes():
    # pymavlink's px4_map holds (base_mode, main, sub) it sends in DO_SET_MODE
    for name in ("LOITER", "RTL", "LAND", "TAKEOFF", "MISSION"):
        base, main, sub = mavutil.px4_map[name]
        assert base == pm.base_mode_flags(main, sub, armed=False), (name, base)
        assert pm.normalize_requested_mode(main, sub) == (main, sub), name


def test_base_mode_flags_armed_bit_and_custom_bit_always():
    for main in pm.MAIN_MODE_NAMES:
        for armed in (False, True):
            flags = pm.base_mode_flags(main, 0, armed)
            assert flags & pm.FLAG_CUSTOM_MODE_ENABLED, (main, flags)
            assert bool(flags & pm.FLAG_SAFETY_ARMED) == armed, (main, armed, flags)
            assert not flags & pm.FLAG_HIL_ENABLED, (main, flags)
    assert pm.base_mode_flags(pm.MAIN_POSCTL, 0, True) == 128 | 64 | 16 | 8 | 1
    assert pm.base_mode_flags(pm.MAIN_AUTO, pm.SUB_AUTO_LOITER, False) == 4 | 16 | 8 | 1


def test_normalize_rejects_modes_px4_does_not_have():
    assert pm.normalize_requested_mode(99, 0) is None
    assert pm.normalize_requested_mode(0, 0) is None
    assert pm.normalize_requested_mode(pm.MAIN_AUTO, 7) is None        # RTGS, deleted from PX4
    assert pm.normalize_requested_mode(pm.MAIN_AUTO, 42) is None
    assert pm.normalize_requested_mode(pm.MAIN_AUTO, 0) == (pm.MAIN_AUTO, pm.SUB_AUTO_MISSION)
    assert pm.normalize_requested_mode(pm.MAIN_ALTCTL, 5) == (pm.MAIN_ALTCTL, 0)
    assert pm.mode_name(pm.MAIN_AUTO, pm.SUB_AUTO_RTL) == "AUTO.RTL"
    assert pm.mode_name(99, 1) == "UNKNOWN(99/1)"
