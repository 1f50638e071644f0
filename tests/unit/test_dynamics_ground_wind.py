"""Every airframe resting on the ground in wind stays put (sitl.dynamics with sitl.environment).

Regression: a disarmed hex_x in `sitl run --wind 5,0,0` turned over within 2 s and slid
0.95 m, because the rotors' in-plane drag was a constant body coefficient taken at hover speed
(and 10x the x500's for the Typhoon figures), so stopped rotors felt ~18 N of wind. The wind and
its turbulence are built from `sitl run`'s own parsed defaults, stepped as `sitl run` steps
them: 1 kHz physics, wind advanced and held every 4 ms sensor period.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sitl.airframe import AIRFRAME_DIR, load_airframe
from sitl.cli import build_parser
from sitl.dynamics import Vehicle
from sitl.environment import Wind
from contract.hil_timing import SENSOR_RATE_HZ
from sitl.lockstep import substeps_per_sensor_step

AIRFRAMES = sorted(p.stem for p in AIRFRAME_DIR.glob("*.toml"))
WIND_ARGS = [  # extra `sitl run` arguments
    ("--wind", "5,0,0"),
    ("--wind", "10,0,0"),
    ("--wind", "0,10,0"),  # from the side: the narrow base of the tripods and skids
    ("--wind", "10,0,0", "--turbulence", "2"),
]
ROTOR_FRACTIONS = [0.0, 0.3]  # of w_max: disarmed (stopped) and spinning at an idle-ish speed
DURATION_S = 10.0  # s
MAX_TILT_DEG = 1.0  # deg; the bug turned the vehicle over (180 deg)
MAX_YAW_DEG = 1.0  # deg
MAX_SLIDE_M = 0.01  # m; the bug slid it 0.95 m


def run_args(name: str, wind_args: tuple[str, ...]):
    return build_parser().parse_args(["run", "--airframe", name, *wind_args])


def tilt_deg(q) -> float:
    """Angle between the body z axis and NED down, deg."""
    _, x, y, _ = q
    return math.degrees(math.acos(min(1.0, max(-1.0, 1.0 - 2.0 * (x * x + y * y)))))


def yaw_deg(q) -> float:
    w, x, y, z = q
    return math.degrees(math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


@pytest.mark.parametrize("fraction", ROTOR_FRACTIONS, ids=lambda f: f"rotors{f:.0%}")
@pytest.mark.parametrize("wind_args", WIND_ARGS, ids=lambda a: "_".join(a).replace("--", ""))
@pytest.mark.parametrize("name", AIRFRAMES)
def test_resting_vehicle_stays_upright_and_put_in_wind(name, wind_args, fraction):
    args = run_args(name, wind_args)
    airframe = load_airframe(args.airframe)
    wind = Wind(args.wind, args.turbulence, seed=args.seed)  # as sitl.commands.run.build
    dt_s = 1.0 / args.physics_hz
    substeps = substeps_per_sensor_step(args.physics_hz)  # the wind is held over them
    vehicle = Vehicle(airframe)
    w_cmd_rad_s = np.array([fraction * r.w_max_rad_s for r in airframe.rotors])
    servo_cmd_rad = np.zeros(len(airframe.servos))
    start = vehicle.truth()
    worst_tilt_deg = worst_yaw_deg = worst_slide_m = 0.0
    for _ in range(int(round(DURATION_S * SENSOR_RATE_HZ))):
        vehicle.step_n(substeps, dt_s, w_cmd_rad_s, servo_cmd_rad,
                       wind.advance(1.0 / SENSOR_RATE_HZ))
        truth = vehicle.truth()
        worst_tilt_deg = max(worst_tilt_deg, tilt_deg(truth.q_ned_frd))
        worst_yaw_deg = max(worst_yaw_deg, abs(yaw_deg(truth.q_ned_frd)))
        worst_slide_m = max(worst_slide_m,
                            float(np.linalg.norm(truth.pos_ned_m[:2] - start.pos_ned_m[:2])))
    end = vehicle.truth()
    figures = (f"{name}, wind {args.wind} m/s NED, turbulence {args.turbulence} m/s, "
               f"{args.physics_hz} Hz physics, rotors at "
               f"{fraction:.0%} of w_max, {DURATION_S:g} s: max tilt {worst_tilt_deg:.2e} deg, "
               f"max yaw {worst_yaw_deg:.2e} deg, max slide {worst_slide_m * 1e3:.2e} mm, "
               f"end q {np.round(end.q_ned_frd, 6).tolist()}, on ground {end.on_ground}")
    print(figures)
    assert worst_tilt_deg < MAX_TILT_DEG, figures
    assert worst_yaw_deg < MAX_YAW_DEG, figures
    assert worst_slide_m < MAX_SLIDE_M, figures
    assert end.on_ground, figures

