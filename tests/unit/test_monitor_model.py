"""fleet.monitor.model with synthetic samples: rates, ages, stale links, bad payloads."""

import json

import pytest

from fleet.monitor.model import Fleet, SourceLink, parse_key


def truth_payload(vn_m_s=3.0, ve_m_s=4.0, armed=True) -> bytes:
    return json.dumps({"seq": 1, "time_usec": 0, "pos_ned_m": [1.0, 2.0, -3.0],
                       "vel_ned_m_s": [vn_m_s, ve_m_s, -1.0], "lat_deg": 47.4, "lon_deg": 8.5,
                       "alt_m": 491.0, "armed": armed}).encode()


def feed(fleet: Fleet, key: str, payload: bytes, rate_hz: float, duration_s: float, t0_s=0.0) -> float:
    """Samples every 1/rate_hz from t0_s for duration_s; returns the time of the last one."""
    n = int(round(duration_s * rate_hz))
    for k in range(n):
        fleet.ingest(key, payload, t0_s + k / rate_hz)
    return t0_s + (n - 1) / rate_hz


@pytest.mark.parametrize("rate_hz", [1.0, 10.0, 50.0, 200.0])
def test_rate_of_a_periodic_source(rate_hz):
    fleet = Fleet()
    last_s = feed(fleet, "sitl/0/truth", truth_payload(), rate_hz, 10.0)
    for now_s in (last_s, last_s + 0.5 / rate_hz):
        rate = fleet.snapshot(now_s)["vehicles"][0]["rates_hz"]["sitl/truth"]
        assert abs(rate - rate_hz) < 1e-6 * rate_hz, f"rate {rate} Hz at now {now_s}, expected {rate_hz}"


def test_rate_decays_when_source_falls_silent_and_link_goes_stale():
    fleet = Fleet()
    last_s = feed(fleet, "sitl/0/truth", truth_payload(), 50.0, 5.0)
    fresh = fleet.snapshot(last_s + 0.1)["vehicles"][0]
    later = fleet.snapshot(last_s + 2.0)["vehicles"][0]
    gone = fleet.snapshot(last_s + 3.5)["vehicles"][0]
    assert fresh["stale"] == [] and abs(fresh["rates_hz"]["sitl/truth"] - 50.0 * 3.0 / 3.1) < 0.5, fresh
    assert later["rates_hz"]["sitl/truth"] < 30.0 and later["stale"] == [], later
    assert gone["rates_hz"]["sitl/truth"] == 0.0 and gone["stale"] == ["sitl/truth"], gone
    assert abs(gone["age_s"]["sitl/truth"] - 3.5) < 1e-9, gone["age_s"]


def test_state_fields_from_truth_and_status():
    fleet = Fleet()
    fleet.ingest("sitl/0/truth", truth_payload(), 1.0)
    fleet.ingest("autopilot/0/status", json.dumps(
        {"armed": True, "mode": "AUTO.TAKEOFF", "landed_state_name": "takeoff", "failsafe": None}).encode(), 1.0)
    vehicle = fleet.snapshot(1.0)["vehicles"][0]
    assert vehicle["mode"] == "AUTO.TAKEOFF" and vehicle["armed"] is True and vehicle["landed"] == "takeoff"
    assert vehicle["pos_ned_m"] == [1.0, 2.0, -3.0] and vehicle["alt_m"] == 491.0, vehicle
    assert abs(vehicle["speed_m_s"] - 5.0) < 1e-12, f"ground speed {vehicle['speed_m_s']} m/s, expected 5"
    assert vehicle["position_source"] == "truth" and vehicle["battery"] is None


def test_estimate_used_without_truth_and_battery_when_present():
    fleet = Fleet()
    fleet.ingest("autopilot/2/estimate", json.dumps(
        {"pos_ned_m": [5, 6, -7], "vel_ned_m_s": [0, 2, 0], "lat_deg": float("nan"), "alt_m": 500.0}).encode(), 0.0)
    fleet.ingest("autopilot/2/battery", b'{"voltage_v": 15.1, "remaining": 0.8}', 0.0)
    vehicle = fleet.snapshot(0.0)["vehicles"][0]
    assert vehicle["instance"] == 2 and vehicle["position_source"] == "estimate", vehicle
    assert vehicle["pos_ned_m"] == [5.0, 6.0, -7.0] and vehicle["lat_deg"] is None
    assert vehicle["speed_m_s"] == 2.0 and vehicle["battery"] == {"voltage_v": 15.1, "remaining": 0.8}


@pytest.mark.parametrize("payload", [b"{not json", b"\xff\xfe", b"[1, 2]", b'"text"',
                                     b'{"armed": "yes"}', b'{"mode": 3}',
                                     b'{"armed": true, "mode": "POSCTL", "battery": 5}'])
def test_bad_status_payload_is_counted_and_changes_nothing(payload):
    fleet = Fleet()
    fleet.ingest("autopilot/7/status", b'{"armed": false, "mode": "AUTO.LOITER"}', 0.0)
    assert fleet.ingest("autopilot/7/status", payload, 0.5) is False
    vehicle = fleet.snapshot(1.0)["vehicles"][0]
    assert vehicle["bad"] == {"autopilot/status": 1}, vehicle["bad"]
    assert vehicle["mode"] == "AUTO.LOITER" and vehicle["armed"] is False, vehicle
    assert vehicle["age_s"]["autopilot/status"] == 1.0, "a bad sample must not refresh the age"
    assert vehicle["last_error"]["autopilot/status"], vehicle


@pytest.mark.parametrize("payload", [b'{"pos_ned_m": [1, 2]}', b'{"pos_ned_m": [1, "2", 3]}',
                                     b'{"vel_ned_m_s": 4}', b'{"alt_m": "high"}', b'{"armed": 1}',
                                     b'{"alt_m": true}'])
def test_bad_truth_payload_keeps_last_good_truth(payload):
    fleet = Fleet()
    fleet.ingest("sitl/0/truth", truth_payload(), 0.0)
    fleet.ingest("sitl/0/truth", payload, 0.1)
    vehicle = fleet.snapshot(0.1)["vehicles"][0]
    assert vehicle["bad"] == {"sitl/truth": 1} and vehicle["pos_ned_m"] == [1.0, 2.0, -3.0], vehicle


def test_unknown_vehicle_appears_and_odd_keys_are_counted():
    fleet = Fleet()
    fleet.ingest("autopilot/42/something_new", b"{}", 0.0)
    fleet.ingest("sitl/x/truth", b"{}", 0.0)
    fleet.ingest("other/0/truth", b"{}", 0.0)
    fleet.ingest("sitl/0/reset", b"", 0.0)
    snap = fleet.snapshot(0.0)
    assert [v["instance"] for v in snap["vehicles"]] == [42], snap
    assert snap["unparsed_keys"] == 2 and snap["samples"] == 4, snap


def test_parse_key():
    assert parse_key("sitl/3/truth") == ("sitl/truth", 3)
    assert parse_key("autopilot/12/estimate") == ("autopilot/estimate", 12)
    for key in ("sitl/3", "sitl/-1/truth", "sitl/3/truth/extra", "sitl//truth", "sitl/3/"):
        assert parse_key(key) is None, key


def test_window_of_a_single_sample_has_no_rate():
    link = SourceLink()
    link.note_good(1.0)
    assert link.rate_hz(1.0) == 0.0 and link.age_s(1.5) == 0.5


def test_latest_event_is_kept_and_a_malformed_one_is_counted():
    from fleet.monitor.render import render

    fleet = Fleet()
    first = {"seq": 0, "time_usec": 1_000, "kind": "arming", "severity_name": "info", "text": "Armed"}
    second = {"seq": 1, "time_usec": 2_000, "kind": "refusal", "severity_name": "critical",
              "text": "Mode AUTO.LAND denied: no valid position estimate"}
    fleet.ingest("autopilot/3/events", json.dumps(first).encode(), 1.0)
    fleet.ingest("autopilot/3/events", json.dumps(second).encode(), 2.0)
    assert not fleet.ingest("autopilot/3/events", json.dumps({"text": 42}).encode(), 3.0)
    vehicle = fleet.snapshot(3.0)["vehicles"][0]
    assert vehicle["last_event"] == {"text": second["text"], "kind": "refusal", "severity_name": "critical"}, vehicle
    assert vehicle["bad"] == {"autopilot/events": 1}, vehicle["bad"]
    screen = render(fleet.snapshot(3.0), "t")
    assert "refusal/critical: Mode AUTO.LAND denied" in screen, screen
