"""fleet.readiness: what an autopilot status payload says about readiness."""

from fleet.readiness import instance_of_key, status_summary


def test_ready_only_when_checks_ok_and_every_check_passes():
    ok = [{"name": "estimator", "ok": True, "message": ""}, {"name": "home position", "ok": True, "message": ""}]
    assert status_summary({"checks_ok": True, "checks": ok}) == (True, "ready")
    failing = [ok[0], {"name": "home position", "ok": False, "message": "no home"}]
    assert status_summary({"checks_ok": False, "checks": failing}) == (False, "waiting for home position")
    # a flag contradicting the list, or no checks at all, is not ready
    assert status_summary({"checks_ok": True, "checks": failing})[0] is False
    assert status_summary({"checks_ok": True, "checks": []}) == (False, "no preflight checks reported yet")
    assert status_summary({}) == (False, "no preflight checks reported yet")


def test_instance_number_from_the_key():
    assert instance_of_key("autopilot/3/status") == 3
    assert instance_of_key("autopilot/x/status") is None
    assert instance_of_key("autopilot/3/status/extra") is None
