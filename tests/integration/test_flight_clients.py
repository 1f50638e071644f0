"""Third-party clients fly the stack unchanged: MAVSDK (native core), pymavlink mavutil, MAVProxy.

MAVProxy is in the test extra (it pulls in opencv, matplotlib, vtk); a missing `mavproxy.py`
fails its test rather than skipping it.

Each test starts its own --speed 0 stack on its own ports and watches the flight in the
simulator's ground truth (Zenoh), so what is checked is what the vehicle did, not what the
client believes. Each client flies another airframe, so that with `sitl demo` (quad_x,
test_stack_demo) every airframe flies once through the whole stack; how well each one flies is
measured in process, calm and windy (tests/closed_loop/test_takeoff_hover_land_closed_loop.py).
"""

import threading

import pytest

from mavproxy_console import MavproxyConsole
import client_waits
from stack_support import fast_stack_config
from fleet.stack import Stack
from fleet.truth_recorder import TruthRecorder

CLIENT_WALL_S = 60.0  # wall bound on each waiting step at --speed 0


def altitude_m(truth: TruthRecorder) -> float:
    latest = truth.latest()
    return float("nan") if latest is None else -latest[1][2]


def sim_time_s(truth: TruthRecorder) -> float:
    latest = truth.latest()
    return float("nan") if latest is None else latest[0] / 1e6


def wait_for(what: str, condition, timeout_s: float = CLIENT_WALL_S, status=lambda: ""):
    return client_waits.wait_for(what, condition, timeout_s, status)


def sleep_sim(truth: TruthRecorder, duration_s: float) -> None:
    end_s = sim_time_s(truth) + duration_s
    wait_for(f"{duration_s} s of simulation time", lambda: sim_time_s(truth) >= end_s)


@pytest.fixture
def stack(request, port_slot, tmp_path):
    airframe = request.param
    with Stack(fast_stack_config(port_slot, tmp_path, airframe=airframe), progress=print) as running:
        truth = TruthRecorder(running.session, 0)
        try:
            yield running, truth
        finally:
            truth.close()


@pytest.mark.parametrize("stack", ["hex_x"], indirect=True)
def test_mavsdk_health_arm_takeoff_hold_land(stack):
    import mavsdk
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.telemetry import Telemetry

    running, truth = stack
    api_port = running.config.ports.api_base
    sdk = mavsdk.Mavsdk(mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.GROUND_STATION))
    try:
        result = sdk.add_any_connection(f"udpin://127.0.0.1:{api_port}")
        assert result == mavsdk.ConnectionResult.SUCCESS, result
        system = sdk.first_autopilot(30.0)
        assert system is not None, "MAVSDK discovered no autopilot on the API port within 30 s"
        telemetry, action = Telemetry(system), Action(system)
        wait_for("MAVSDK health all ok", telemetry.health_all_ok, status=lambda: str(telemetry.health()))
        # back to back, as a user script does: the echoed MIS_TAKEOFF_ALT applies to the takeoff
        action.set_takeoff_altitude(5.0)
        action.arm()
        action.takeoff()
        wait_for("armed", telemetry.armed)
        wait_for("4.7 m in ground truth", lambda: altitude_m(truth) > 4.7, status=lambda: f"alt {altitude_m(truth):.2f} m")
        sleep_sim(truth, 5.0)
        held_m = altitude_m(truth)
        assert abs(held_m - 5.0) < 0.5, f"holding at {held_m:.2f} m instead of 5 m"
        assert telemetry.in_air(), "MAVSDK says not in air while hovering"
        action.land()
        wait_for("disarm after landing", lambda: not telemetry.armed(), status=lambda: f"alt {altitude_m(truth):.2f} m")
        assert altitude_m(truth) < 0.3, f"disarmed at {altitude_m(truth):.2f} m above ground"
    finally:
        sdk.destroy()


@pytest.mark.parametrize("stack", ["tri"], indirect=True)
def test_pymavlink_mavutil_arm_mode_takeoff_land(stack):
    from pymavlink import mavutil

    running, truth = stack
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{running.config.ports.api_base}", source_system=255)
    try:
        hb = conn.wait_heartbeat(timeout=30)
        assert hb is not None and hb.autopilot == mavutil.mavlink.MAV_AUTOPILOT_PX4, hb
        conn.set_mode_px4("TAKEOFF", None, None)  # PX4 AUTO.TAKEOFF (pymavlink's px4_map)
        conn.arducopter_arm()

        def bounded(fn, what):
            worker = threading.Thread(target=fn, daemon=True)  # mavutil's waits have no timeout
            worker.start()
            worker.join(CLIENT_WALL_S)
            assert not worker.is_alive(), f"{what} did not return within {CLIENT_WALL_S} s"

        bounded(conn.motors_armed_wait, "motors_armed_wait")
        wait_for("a climb above 2 m", lambda: altitude_m(truth) > 2.0, status=lambda: f"alt {altitude_m(truth):.2f} m")
        conn.set_mode_px4("LAND", None, None)
        bounded(conn.motors_disarmed_wait, "motors_disarmed_wait")
        assert altitude_m(truth) < 0.3, f"disarmed at {altitude_m(truth):.2f} m above ground"
    finally:
        conn.close()


@pytest.mark.parametrize("stack", ["tcopter"], indirect=True)
def test_mavproxy_mode_arm_takeoff_land(stack):
    running, truth = stack
    console = MavproxyConsole(f"udpin:127.0.0.1:{running.config.ports.gcs}")
    try:
        wait_for("MAVProxy to see the vehicle", lambda: console.saw("online system 1"), status=lambda: console.lines[-5:])
        # MAVProxy's `mode NAME` hands pymavlink's PX4 mode tuple to set_mode(), which fails for
        # PX4, so the mode goes as a raw command: DO_SET_MODE base 1 (custom), main 4 (AUTO),
        # sub 2 (TAKEOFF), as PX4 users of MAVProxy do.
        console.type("long DO_SET_MODE 1 4 2")
        wait_for("DO_SET_MODE accepted", lambda: console.saw("DO_SET_MODE: ACCEPTED"), status=lambda: console.lines[-5:])
        console.type("arm throttle")
        wait_for("arming accepted", lambda: console.saw("COMPONENT_ARM_DISARM: ACCEPTED"), status=lambda: console.lines[-5:])
        wait_for("a climb above 2 m", lambda: altitude_m(truth) > 2.0, status=lambda: f"alt {altitude_m(truth):.2f} m")
        console.type("long DO_SET_MODE 1 4 6")  # main 4 (AUTO), sub 6 (LAND)
        wait_for("touchdown and disarm", lambda: altitude_m(truth) < 0.3 and console.saw("Disarmed"),
                 status=lambda: f"alt {altitude_m(truth):.2f} m; {console.lines[-3:]}")
    finally:
        print(console.close())
