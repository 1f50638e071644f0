"""fleet.monitor.render: every line fits 80 columns, numbers and flags shown."""

import json

from fleet.monitor.model import Fleet
from fleet.monitor.render import WIDTH, render


def busy_fleet() -> Fleet:
    fleet = Fleet()
    for k in range(150):
        fleet.ingest("sitl/0/truth", json.dumps({"pos_ned_m": [-12345.6, 23456.7, -3456.7],
                                                 "vel_ned_m_s": [3, 4, 0], "alt_m": 99999.9}).encode(), k / 50)
    fleet.ingest("autopilot/0/status", b'{"armed": true, "mode": "AUTO.PRECLAND.EXTRA.LONG"}', 2.98)
    fleet.ingest("autopilot/0/battery", b'{"remaining": 0.5}', 2.98)
    for k in range(12):
        fleet.ingest(f"autopilot/0/custom_key_with_a_long_name_{k}", b"{}", 2.98)
    fleet.ingest("autopilot/7/status", b"{oops", 2.98)
    return fleet


def test_lines_fit_and_show_state():
    text = render(busy_fleet().snapshot(3.0), "sitl monitor  " + "x" * 100)
    print(text)
    lines = text.splitlines()
    widest = max(len(line) for line in lines)
    assert widest <= WIDTH, f"widest line {widest} columns:\n{text}"
    vehicle0 = next(line for line in lines if line.startswith("  0 "))
    for shown in ("AUTO.PRECLAN", "ARM", "-12345.6", "23456.7", "99999.9", "5.0", "50%"):
        assert shown in vehicle0, f"{shown!r} missing from {vehicle0!r}"
    assert "truth 50.0Hz" in text and "custom_key_with_a_long_name_11 0.0Hz" in text, text
    assert any(line.startswith("  7 ") for line in lines), text
    assert "ap 0.0Hz! bad 1" in text, text


def test_empty_fleet_says_so():
    text = render(Fleet().snapshot(0.0), "t")
    assert "no vehicle seen yet" in text, text


def test_tiny_negative_numbers_show_without_sign():
    fleet = Fleet()
    fleet.ingest("sitl/0/truth", b'{"pos_ned_m": [1.9e-17, -5.5e-17, -0.04], "vel_ned_m_s": [0, 0, 0]}', 0.0)
    line = render(fleet.snapshot(0.0), "t").splitlines()[2]
    assert "-0.0" not in line and line.count(" 0.0") == 4, line
