"""Navigator setpoints: takeoff climb, hold stopping point, landing profile, RTL altitudes."""
from __future__ import annotations

import math

import numpy as np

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
    assert stopping_point((0.0, 0.0, -10.0), (3.0, -3.0, 0.0)) == (1.5, -1.5, -10.0)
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


def test_reposition_flies_to_the_point_at_its_speed_then_holds():
    cfg = CommanderConfig.defaults()
    nav = Navigator(cfg)
    start, target = (0.0, 0.0, -5.0), (15.0, 0.0, math.nan)      # altitude NaN: keep it
    nav.start_reposition(start, (0.0, 0.0, 0.0), 0.0, target, 5.0)
    assert nav.phase == "reposition" and nav.target_ned_m == (15.0, 0.0, -5.0), nav.target_ned_m
    pos = list(start)
    speeds, t_us = [], 0
    for _ in range(1000):                                         # the vehicle sits on the carrot
        t_us += 20_000
        sp = _update(nav, t_us, tuple(pos))
        if nav.phase != "reposition":
            break
        assert sp.max_speed_xy_m_s == 5.0 and sp.pos_ned_m[2] == -5.0, sp
        speeds.append(float(np.hypot(sp.vel_ned_m_s[0], sp.vel_ned_m_s[1])))
        pos[0] = float(sp.pos_ned_m[0])
    assert nav.phase == "hold" and nav.target_ned_m == (15.0, 0.0, -5.0), (nav.phase, nav.target_ned_m)
    assert max(speeds) == 5.0 and speeds[-1] < 1.0, (max(speeds), speeds[-1])
    # 15 m at 5 m/s with 3 m/s^2 braking: 3 s cruise-equivalent plus the stop, well under 5 s
    assert len(speeds) * 0.02 < 5.0, f"{len(speeds) * 0.02:.2f} s"


def test_reposition_climbs_at_the_auto_climb_rate():
    cfg = CommanderConfig.defaults()
    nav = Navigator(cfg)
    nav.start_reposition((0.0, 0.0, -5.0), (0.0, 0.0, 0.0), 0.0, (0.0, 0.0, -15.0), 5.0)
    sp = _update(nav, 20_000, (0.0, 0.0, -5.0))
    sp = _update(nav, 40_000, (0.0, 0.0, -5.0))
    assert sp.vel_ned_m_s[2] < 0.0 and sp.max_climb_m_s == cfg.mpc_z_v_auto_up, sp
    assert -5.0 - CARROT_LEAD_M <= sp.pos_ned_m[2] < -5.0, sp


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
    sp = None
    for k in range(250):                           # 1 s, vehicle on the carrot
        sp = _update(nav, k * DT_US, tuple(pos))
        pos[0], pos[1] = sp.pos_ned_m[0], sp.pos_ned_m[1]
    assert abs((100.0 - pos[1]) - cfg.mpc_xy_cruise) < 0.05, f"moved {100 - pos[1]:.3f} m in 1 s"
    assert abs(sp.vel_ned_m_s[1] + cfg.mpc_xy_cruise) < 1e-9 and sp.max_speed_xy_m_s == cfg.mpc_xy_cruise, sp
    assert abs(sp.yaw_rad - (-math.pi / 2)) < 1e-9, f"yaw {sp.yaw_rad} should point west, to home"
