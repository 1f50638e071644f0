"""MAVSDK (its native core, `mavsdk` 4.x), unchanged, against the interface with a fake app.

The connection sequence MAVSDK runs (AUTOPILOT_VERSION request, message-interval commands,
HOME_POSITION requests, parameter reads) must all be answered the way PX4 answers them.
"""
import math
import socket
import threading
import time

import pytest

from mavsdk import ComponentType, Configuration, Mavsdk   # a test dependency (pyproject [test])
from mavsdk.plugins.action.action import Action
from mavsdk.plugins.info.info import Info, InfoError, InfoResult
from mavsdk.plugins.param.param import Param
from mavsdk.plugins.telemetry.telemetry import Telemetry

from autopilot.mavlink.endpoints import EndpointConfig
from autopilot.mavlink.interface import MavlinkInterface
from autopilot.commander.px4_modes import MAIN_AUTO, SUB_AUTO_LOITER, SUB_AUTO_RTL
from mavlink_fake_app import DT_US, HOME_ALT_M, HOME_LAT_DEG, FakeApp


def free_udp_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


@pytest.fixture
def vehicle():
    port = free_udp_port()
    app = FakeApp()
    iface = MavlinkInterface(app, (EndpointConfig("api", "127.0.0.1", 0, "127.0.0.1", port),), system_id=1)
    stop = threading.Event()

    def run():
        while not stop.is_set():
            app.t_us += DT_US
            iface.poll(app.t_us)
            time.sleep(DT_US / 1e6)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
    system = sdk.first_autopilot(10.0)
    try:
        assert system is not None, "MAVSDK did not discover the autopilot within 10 s"
        yield app, iface, system
    finally:
        sdk.destroy()
        stop.set()
        thread.join(timeout=5)
        iface.close()


def wait_for(predicate, timeout_s=10.0, what="condition"):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"{what} not reached within {timeout_s} s")


def version_or_none(info: Info):
    """MAVSDK's copy of AUTOPILOT_VERSION, None while its request is still being answered (it says
    INFORMATION_NOT_RECEIVED_YET until then; a loaded machine can make that take a moment)."""
    try:
        return info.get_version()
    except InfoError as error:
        if error.result != InfoResult.INFORMATION_NOT_RECEIVED_YET:
            raise
        return None


def test_mavsdk_identity_health_home_and_params(vehicle):
    app, iface, system = vehicle
    info, telem, param = Info(system), Telemetry(system), Param(system)
    version = wait_for(lambda: version_or_none(info), what="AUTOPILOT_VERSION received by MAVSDK")
    assert (version.flight_sw_major, version.flight_sw_minor) == (1, 14), version
    # home (HOME_POSITION) and armable (SYS_STATUS's pre-arm bit) reach MAVSDK in separate messages:
    # wait for both, not for the first one
    health = wait_for(lambda: (h := telem.health()).is_home_position_ok and h.is_armable and h,
                      what="home position ok and armable")
    assert health.is_global_position_ok and health.is_gyrometer_calibration_ok, health
    home = telem.home()
    assert home.latitude_deg == pytest.approx(HOME_LAT_DEG, abs=1e-7)
    assert home.absolute_altitude_m == pytest.approx(HOME_ALT_M, abs=1e-3)
    assert param.get_param_float("MIS_TAKEOFF_ALT") == pytest.approx(2.5)
    assert param.get_param_int("BAT1_N_CELLS") == 3
    param.set_param_int("NEG_INT", -5)               # bytewise INT32 with a NaN bit pattern
    assert app.params.get("NEG_INT") == -5 and param.get_param_int("NEG_INT") == -5
    every = param.get_all_params()
    assert len(every.int_params) + len(every.float_params) == app.params.count, every
    assert iface.stats()["handler_errors"] == 0 and iface.stats()["rx"]["bad_frames"] == 0


def test_mavsdk_actions_reach_the_commander(vehicle):
    app, iface, system = vehicle
    action = Action(system)
    action.arm()
    action.takeoff()
    action.return_to_launch()
    action.hold()
    calls = app.commander.calls
    assert calls[0] == ("arm", False) and calls[1][0] == "takeoff" and math.isnan(calls[1][1]), calls
    assert calls[2:] == [("mode", MAIN_AUTO, SUB_AUTO_RTL), ("mode", MAIN_AUTO, SUB_AUTO_LOITER)], calls
    app.commander.refuse["arm"] = "Arming denied: GPS fix: no GPS data"
    action.disarm()
    with pytest.raises(Exception) as refused:
        action.arm()
    assert "DENIED" in str(refused.value).upper(), refused.value
