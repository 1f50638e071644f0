"""Navigator setpoints: takeoff climb, hold stopping point, landing profile, RTL altitudes."""
from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.commander.params import CommanderConfig, DefaultParams
from autopilot.navigator.carrot import CARROT_LEAD_M, stopping_point
from autopilot.navigator.land import land_descent_speed_m_s
from autopilot.navigator.navigator import Navigator

DT_US = 4000
HOME = (0.0, 0.0, 0.0)
NAN3 = (math.nan, math.nan, math.nan)


def _update(nav, t_us, pos, vel=(0.0, 0.0, 0.0), yaw=0.0, landed=False, contact=False, maybe=False, armed=True):
    return nav.update(t_us, armed, pos, vel, yaw, HOME, landed, contact, maybe)


def test_idle_when_disarmed_whatever_the_task():
    nav = Navigator()
    nav.start_takeoff(10.0)
    sp = _update(nav, 0, (0.0, 0.0, 0.0), armed=False)
    assert sp.idle and np.all(np.isnan(sp.pos_ned_m)) and math.isnan(nav.vz_setpoint_down_m_s), sp


def test_takeoff_carrot_climbs_at_mpc_tko_speed_and_holds_xy():
    cfg = CommanderConfig.defaults()
    nav = Navigator(cfg)
    nav.start_takeoff(5.0)
    pos = [1.0, 2.0, 0.0]
    t = 0
    for _ in range(250):                           # 1 s, vehicle tracking the carrot exactly
        sp = _update(nav, t, tuple(pos))
        pos[2] = sp.pos_ned_m[2]
        t += DT_US
    climbed = -pos[2]
    assert abs(climbed - cfg.mpc_tko_speed * 1.0) < 0.02, f"carrot climbed {climbed:.3f} m in 1 s"
    assert tuple(sp.pos_ned_m[:2]) == (1.0, 2.0) and sp.vel_ned_m_s[2] == -cfg.mpc_tko_speed, sp
    assert sp.max_climb_m_s == cfg.mpc_tko_speed and not nav.takeoff_done
    for _ in range(2000):
        sp = _update(nav, t, tuple(pos))
        pos[2] = sp.pos_ned_m[2]
        t += DT_US
    assert sp.pos_ned_m[2] == -5.0 and sp.vel_ned_m_s[2] == 0.0 and nav.takeoff_done, sp


def test_takeoff_carrot_never_runs_more_than_the_lead_ahead():
    nav = Navigator()
    nav.start_takeoff(20.0)
    sp = None
    for k in range(1000):                          # the vehicle does not move at all
        sp = _update(nav, k * DT_US, (0.0, 0.0, 0.0))
    assert abs(-sp.pos_ned_m[2] - CARROT_LEAD_M) < 1e-9, sp.pos_ned_m


def test_hold_captures_the_stopping_point():
    # braking at MPC_ACC_HOR (3 m/s^2): v^2 / (2 a)
    assert stopping_point((0.0, 0.0, -10.0), (3.0, -3.0, 0.0), 3.0) == (1.5, -1.5, -10.0)
    nav = Navigator()
    nav.start_hold((0.0, 0.0, -10.0), (3.0, 0.0, 0.0), 0.3)
    sp = _update(nav, 0, (0.5, 0.0, -10.0), (2.0, 0.0, 0.0))
    assert tuple(sp.pos_ned_m) == (1.5, 0.0, -10.0) and tuple(sp.vel_ned_m_s) == (0.0, 0.0, 0.0), sp
    assert sp.yaw_rad == 0.3 and nav.vz_setpoint_down_m_s == 0.0
    assert _update(nav, DT_US, (0.0, 0.0, 0.0), landed=True).idle, "hold on the ground is idle"


def test_land_descent_profile_follows_mpc_land_alt1_alt2():
    cfg = CommanderConfig.from_params(DefaultParams({"MPC_Z_V_AUTO_DN": 1.5, "MPC_LAND_SPEED": 0.7}))
    assert land_descent_speed_m_s(20.0, cfg) == 1.5
    assert abs(land_descent_speed_m_s(7.5, cfg) - 1.1) < 1e-12     # halfway between ALT2 5 m and ALT1 10 m
    assert land_descent_speed_m_s(3.0, cfg) == 0.7
    assert land_descent_speed_m_s(math.nan, cfg) == 0.7


def test_land_holds_xy_then_idles_at_ground_contact():
    cfg = CommanderConfig.defaults()
    nav = Navigator(cfg)
    nav.start_land((4.0, -2.0, -3.0), (0.0, 0.0, 0.0), 0.0)
    sp = _update(nav, 0, (4.0, -2.0, -3.0))
    assert tuple(sp.pos_ned_m[:2]) == (4.0, -2.0) and math.isnan(sp.pos_ned_m[2]), sp
    assert sp.vel_ned_m_s[2] == cfg.mpc_land_speed and nav.vz_setpoint_down_m_s == cfg.mpc_land_speed
    assert nav.is_landing
    sp = _update(nav, DT_US, (4.0, -2.0, 0.0), contact=True)     # PX4 v1.10: thrust off at contact
    assert sp.idle and math.isnan(nav.vz_setpoint_down_m_s), sp
    assert _update(nav, 2 * DT_US, (4.0, -2.0, 0.0), contact=True, maybe=True).idle
    sp = _update(nav, 3 * DT_US, (4.0, -2.0, -0.5))               # contact dropped: the descent resumes
    assert not sp.idle and sp.vel_ned_m_s[2] == cfg.mpc_land_speed, sp


def _fly_on_the_setpoint(nav, pos, seconds, dt_us=20_000):
    """The vehicle sits on the navigator's position setpoint; rows of (phase, setpoint copy)."""
    rows, t_us = [], 0
    for _ in range(int(seconds * 1e6 / dt_us)):
        t_us += dt_us
        sp = _update(nav, t_us, tuple(pos))
        rows.append((nav.phase, sp.pos_ned_m.copy(), sp.vel_ned_m_s.copy(), sp.acc_ned_m_s2.copy(), sp.max_climb_m_s))
        pos[:] = [float(x) for x in sp.pos_ned_m]
    return rows


def test_reposition_flies_a_smooth_path_to_the_point_then_holds():
    cfg = CommanderConfig.defaults()
    nav = Navigator(cfg)
    start, target = (0.0, 0.0, -5.0), (15.0, 0.0, math.nan)      # altitude NaN: keep it
    nav.start_reposition(start, (0.0, 0.0, 0.0), 0.0, target, 5.0)
    assert nav.phase == "reposition" and nav.target_ned_m == (15.0, 0.0, -5.0), nav.target_ned_m
    rows = _fly_on_the_setpoint(nav, list(start), 12.0)
    flying = [r for r in rows if r[0] == "reposition"]
    speeds = [float(np.hypot(r[2][0], r[2][1])) for r in flying]
    acc = np.array([r[3] for r in flying])
    assert rows[-1][0] == "hold" and nav.target_ned_m == (15.0, 0.0, -5.0), (rows[-1][0], nav.target_ned_m)
    assert 4.9 <= max(speeds) <= 5.0 + 0.02 and np.max(np.abs(acc)) <= cfg.mpc_acc_hor + 1e-9, (max(speeds), acc)
    assert all(r[1][2] == -5.0 for r in flying) and max(r[1][0] for r in rows) <= 15.0 + 1e-6, "no overshoot"
    # 15 m from rest to rest: accelerate (2.4 s), a short cruise, PX4's early braking and its tail into
    # the point (handed to the hold within 0.3 m): under 8 s
    assert len(flying) * 0.02 < 8.0, f"{len(flying) * 0.02:.2f} s"
    assert np.allclose(rows[-1][1], (15.0, 0.0, -5.0)) and np.all(np.isnan(rows[-1][3])), "the hold holds the point"


def test_reposition_climbs_at_the_auto_climb_rate():
    cfg = CommanderConfig.defaults()
    nav = Navigator(cfg)
    nav.start_reposition((0.0, 0.0, -5.0), (0.0, 0.0, 0.0), 0.0, (0.0, 0.0, -25.0), 5.0)
    rows = _fly_on_the_setpoint(nav, [0.0, 0.0, -5.0], 6.0)
    vd = [r[2][2] for r in rows if r[0] == "reposition"]
    assert min(vd) == pytest.approx(-cfg.mpc_z_v_auto_up, abs=0.02), min(vd)
    assert max(-r[3][2] for r in rows if r[0] == "reposition") <= cfg.mpc_acc_up_max + 1e-9
    assert rows[0][4] == pytest.approx(1.2 * cfg.mpc_z_v_auto_up), "PX4 leaves 20 % above MPC_Z_V_AUTO_UP"


def test_idle_clears_the_acceleration_feed_forward():
    nav = Navigator()
    nav.start_reposition((0.0, 0.0, -5.0), (0.0, 0.0, 0.0), 0.0, (30.0, 0.0, math.nan), 5.0)
    rows = _fly_on_the_setpoint(nav, [0.0, 0.0, -5.0], 1.0)
    assert rows[-1][3][0] > 1.0, rows[-1]                   # accelerating north
    sp = _update(nav, 1_020_000, (5.0, 0.0, -5.0), armed=False)
    assert sp.idle and np.all(np.isnan(sp.acc_ned_m_s2)), sp


def test_a_new_reposition_goes_on_from_the_path_being_flown():
    nav = Navigator()
    nav.start_reposition((0.0, 0.0, -5.0), (0.0, 0.0, 0.0), 0.0, (30.0, 0.0, math.nan), 5.0)
    rows = _fly_on_the_setpoint(nav, [0.0, 0.0, -5.0], 3.0)
    moving = rows[-1][2].copy()
    nav.start_reposition(tuple(rows[-1][1]), (0.0, 0.0, 0.0), 0.0, (30.0, 10.0, math.nan), 5.0)
    sp = _update(nav, 3_020_000, tuple(rows[-1][1]))
    assert np.linalg.norm(sp.vel_ned_m_s - moving) < 0.1, "the new path starts at the old path's velocity"


def test_rtl_return_altitude_far_and_near_home():
    cfg = CommanderConfig.defaults()       # RTL_RETURN_ALT 60 m, RTL_MIN_DIST 10 m
    nav = Navigator(cfg)
    nav.start_rtl((100.0, 0.0, -20.0), (0.0, 0.0, 0.0), 0.0, HOME)
    assert nav.phase == "rtl_climb" and nav.target_ned_m == (100.0, 0.0, -60.0), nav.target_ned_m
    nav.start_rtl((100.0, 0.0, -80.0), (0.0, 0.0, 0.0), 0.0, HOME)
    assert nav.phase == "rtl_return" and nav.target_ned_m[2] == -80.0, "already higher: no climb"
    nav.start_rtl((3.0, 4.0, -7.0), (0.0, 0.0, 0.0), 0.0, HOME)
    assert nav.phase == "rtl_return" and nav.target_ned_m[2] == -7.0, "inside RTL_MIN_DIST: current altitude"


def test_rtl_return_flies_at_cruise_speed_toward_home_with_yaw_to_home():
    cfg = CommanderConfig.defaults()
    nav = Navigator(cfg)
    pos = [0.0, 100.0, -60.0]
    nav.start_rtl(tuple(pos), (0.0, 0.0, 0.0), 0.0, HOME)
    rows = _fly_on_the_setpoint(nav, pos, 6.0)      # vehicle on the path
    sp = _update(nav, 6_020_000, tuple(pos))
    # from rest at MPC_ACC_HOR (jerk MPC_JERK_AUTO): cruise after 5/3 + 3/4 = 2.4 s, 6 m
    assert nav.phase == "rtl_return" and sp.vel_ned_m_s[1] == pytest.approx(-cfg.mpc_xy_cruise, abs=0.02), sp
    assert abs(sp.vel_ned_m_s[0]) < 1e-9 and max(abs(r[3][1]) for r in rows) <= cfg.mpc_acc_hor + 1e-9
    assert 100.0 - pos[1] == pytest.approx(6.0 * 5.0 - 2.5 * (5.0 / 3.0 + 0.75), abs=0.2), pos
    assert abs(sp.yaw_rad - (-math.pi / 2)) < 1e-9, f"yaw {sp.yaw_rad} should point west, to home"


def test_a_parameter_change_reaches_the_smooth_paths():
    nav = Navigator()
    nav.apply_config(CommanderConfig.from_params(DefaultParams({"MPC_ACC_HOR": 2.0, "MPC_JERK_AUTO": 2.0})))
    nav.start_reposition((0.0, 0.0, -5.0), (0.0, 0.0, 0.0), 0.0, (30.0, 0.0, math.nan), 5.0)
    rows = _fly_on_the_setpoint(nav, [0.0, 0.0, -5.0], 4.0)
    acc = np.array([r[3][0] for r in rows])
    assert 1.9 < np.max(acc) <= 2.0 + 1e-9, np.max(acc)
    assert np.max(np.abs(np.diff(acc))) / 0.02 <= 2.0 + 1e-6
