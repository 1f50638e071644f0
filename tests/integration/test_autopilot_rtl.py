"""Return to launch end to end: a --speed 0 stack (sitl + autopilot + Zenoh router) flown over the
GCS port with pymavlink (gcs_scripts): arm -> take off to 5 m -> MAV_CMD_DO_REPOSITION 15 m north
at 5 m/s -> MAV_CMD_NAV_RETURN_TO_LAUNCH -> climb to RTL_RETURN_ALT, fly home, descend, land,
auto-disarm; checked against the simulator's ground truth (`sitl/0/truth`) and the autopilot's
own estimate (`autopilot/0/estimate`)."""
from __future__ import annotations

import math

import numpy as np
from pymavlink.dialects.v20 import common as MAV

from gcs_scripts import actions
from gcs_scripts.common import connect
from gcs_scripts.param import write_param
from fleet.flight_metrics import CALM_AIR_BOUNDS
from fleet.stack import Stack
from contract import autopilot_keys
from fleet.truth_recorder import PositionRecorder, TruthRecorder
from stack_support import fast_stack_config

TAKEOFF_M = 5.0
NORTH_M = 15.0
SPEED_M_S = 5.0
RETURN_ALT_M = 20.0          # RTL_RETURN_ALT for this test (PX4 default 60 m: the closed-loop test flies it)
DESCEND_ALT_M = 10.0         # RTL_DESCEND_ALT
EARTH_RADIUS_M = 6371000.0   # PX4 lib/geo sphere
LAND_ERROR_M = CALM_AIR_BOUNDS.landing_distance_m   # land within 0.5 m of home
NAV_ERROR_M = 1.5            # truth - estimate drift bound (simulated GPS wander)


def _north_of(lat_deg: float, lon_deg: float, north_m: float) -> tuple[float, float]:
    return lat_deg + math.degrees(north_m / EARTH_RADIUS_M), lon_deg


def test_return_to_launch_over_mavlink_lands_at_home(tmp_path, port_slot):
    config = fast_stack_config(port_slot, tmp_path)
    with Stack(config, progress=print) as stack:
        truth = TruthRecorder(stack.session, 0)
        estimate = PositionRecorder(stack.session, autopilot_keys.estimate_key(0))
        vehicle = connect(f"udpin:127.0.0.1:{config.ports.gcs}", sysid=1)
        try:
            write_param(vehicle, "RTL_RETURN_ALT", str(RETURN_ALT_M))
            write_param(vehicle, "RTL_DESCEND_ALT", str(DESCEND_ALT_M))
            actions.wait_position_estimate(vehicle)
            actions.arm(vehicle)
            armed_us = truth.latest()[0]
            actions.takeoff(vehicle, TAKEOFF_M)
            vehicle.sleep(2.0)
            gpi = vehicle.last["GLOBAL_POSITION_INT"]
            lat, lon = _north_of(gpi.lat * 1e-7, gpi.lon * 1e-7, NORTH_M)
            result = vehicle.command_long(MAV.MAV_CMD_DO_REPOSITION, (
                SPEED_M_S,              # param1: ground speed, m/s
                1,                      # param2: MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
                0,                      # param3: reserved
                math.nan,               # param4: yaw, deg; NaN = autopilot's choice
                lat,                    # param5: latitude, deg
                lon,                    # param6: longitude, deg
                math.nan,               # param7: altitude AMSL, m; NaN = keep
            ), "reposition")
            assert result == MAV.MAV_RESULT_ACCEPTED, (result, list(vehicle.statustexts))
            vehicle.wait("15 m north", lambda: truth.latest()[1][0] > NORTH_M - 1.0, 20.0)
            vehicle.sleep(4.0)
            moved_north_m = truth.latest()[1][0]
            result = vehicle.command_long(MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH, (0, 0, 0, 0, 0, 0, 0), "return")
            assert result == MAV.MAV_RESULT_ACCEPTED, (result, list(vehicle.statustexts))
            vehicle.wait("mode RTL", lambda: vehicle.mode_name == "RTL", 5.0)
            actions.wait_disarmed(vehicle, 150.0)
            texts = list(vehicle.statustexts)
        finally:
            vehicle.conn.close()
            truth.close()
            estimate.close()

    t_truth, p_truth, on_ground = truth.arrays()
    t_est, p_est, _ = estimate.arrays()
    k_arm = int(np.searchsorted(t_truth, armed_us / 1e6))
    home = p_truth[k_arm]
    est_at_arm = np.array([np.interp(t_truth[k_arm], t_est, p_est[:, k]) for k in range(3)])
    offset = home - est_at_arm                                      # truth = estimate + offset
    flight = slice(k_arm, None)
    est_on_truth = np.column_stack([np.interp(t_truth[flight], t_est, p_est[:, k]) for k in range(3)])
    nav = p_truth[flight] - est_on_truth - offset
    max_nav_m = float(np.max(np.hypot(nav[:, 0], nav[:, 1])))
    max_height_m = float(np.max(home[2] - p_truth[flight, 2]))
    land_truth_m = float(np.hypot(*(p_truth[-1] - home)[:2]))
    land_est_m = float(np.hypot(*(p_est[-1] - est_at_arm)[:2]))
    nav_end_m = float(np.hypot(nav[-1, 0], nav[-1, 1]))
    figures = (f"moved {moved_north_m - home[0]:.2f} m north; max height {max_height_m:.2f} m (RTL_RETURN_ALT "
               f"{RETURN_ALT_M} m); landed {land_truth_m:.2f} m from home in truth, {land_est_m:.2f} m in the "
               f"estimate; navigation error max {max_nav_m:.2f} m, {nav_end_m:.2f} m at the end; on ground "
               f"{bool(on_ground[-1])}; texts {texts[-6:]}")
    print(figures)
    assert moved_north_m - home[0] > NORTH_M - 1.0, figures
    assert abs(max_height_m - RETURN_ALT_M) <= 1.0, figures
    assert bool(on_ground[-1]), figures
    assert max_nav_m <= NAV_ERROR_M, figures
    assert land_est_m <= LAND_ERROR_M, figures
    assert land_truth_m <= LAND_ERROR_M + nav_end_m, figures
    assert any(t.startswith("Disarmed (auto: landed)") for t in texts), figures
