"""Compare our dynamics with RotorPy's `Multirotor` on the same vehicle and rotor commands.

RotorPy is a bench-only extra (`pip install rotorpy`; the `bench` extra of pyproject.toml).
Both simulators fly RotorPy's AscTec Hummingbird (rotorpy.vehicles.hummingbird_params
`quad_params`, aerodynamics off, ground off) through the same 5 s scripted sequence of rotor
speed commands, held for each 1 ms step. Our vehicle is built from the same parameters as an
in-memory airframe. Printed: the position difference at the end (expected below 1 cm) and the
step rates of both. Exit status 2 when RotorPy is not installed.

Frames: RotorPy uses a z-up world, an FLU body and [x, y, z, w] quaternions; ours NED / FRD /
[w, x, y, z]. Both pairs are related by a half turn about x: p_ned = (x, -y, -z),
q_ned_frd = (w, x, -y, -z); a RotorPy rotor direction d becomes spin = -d.

    python bench/rotorpy_compare.py
"""

from __future__ import annotations

import copy
import sys
import time

import numpy as np

try:
    from rotorpy.vehicles.hummingbird_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor
except ImportError as exc:  # pragma: no cover - depends on the optional extra
    print(f"rotorpy is not installed ({exc}); install it with `pip install rotorpy` "
          "(the `bench` extra) to run this comparison", file=sys.stderr)
    raise SystemExit(2)

from sitl.airframe import airframe_from_dict
from sitl.dynamics import PhysicsParams, Vehicle

DT_S = 0.001  # s, one step of both simulators
DURATION_S = 5.0
ROTORPY_G_M_S2 = 9.81  # m/s^2, RotorPy Multirotor.g
TIGHT = {"method": "RK45", "rtol": 1e-10, "atol": 1e-12}  # RotorPy integrator for accuracy


def hummingbird_airframe(params: dict):
    """Our airframe for RotorPy's parameters (FLU -> FRD: y and z negated)."""
    flip = np.diag([1.0, -1.0, -1.0])
    inertia_flu = np.array([[params["Ixx"], params["Ixy"], params["Ixz"]],
                            [params["Ixy"], params["Iyy"], params["Iyz"]],
                            [params["Ixz"], params["Iyz"], params["Izz"]]])
    rotors = []
    for (name, pos_flu), direction in zip(params["rotor_pos"].items(), params["rotor_directions"]):
        rotors.append({"name": name, "position_frd_m": (flip @ pos_flu).tolist(),
                       "spin": int(-direction)})
    arm = float(np.max(np.abs(np.array(list(params["rotor_pos"].values())))))
    return airframe_from_dict({
        "name": "hummingbird",
        "description": "RotorPy AscTec Hummingbird parameters",
        "mav_type": "QUADROTOR",
        "body": {"mass_kg": params["mass"],
                 "inertia_frd_kg_m2": (flip @ inertia_flu @ flip).tolist(),
                 "drag_linear_n_s_m": [0.0, 0.0, 0.0],
                 "drag_quadratic_n_s2_m2": [0.0, 0.0, 0.0]},
        "ground": {"friction_coefficient": 1.0,
                   "contact_points_frd_m": [[arm, arm, 0.05], [arm, -arm, 0.05],
                                            [-arm, arm, 0.05], [-arm, -arm, 0.05]]},
        "rotor_defaults": {"axis_frd": [0.0, 0.0, -1.0], "kf_n_s2": params["k_eta"],
                           "km_nm_s2": params["k_m"], "w_max_rad_s": params["rotor_speed_max"],
                           "tau_up_s": params["tau_m"], "tau_down_s": params["tau_m"],
                           "inertia_kg_m2": 0.0},
        "rotors": rotors,
        "channels": [{"index": i, "kind": "motor", "target": i} for i in range(len(rotors))],
    }, source="<rotorpy hummingbird>")


def scripted_commands(hover_rad_s: float) -> np.ndarray:
    """(steps, 4) rotor speed commands: hover, roll, pitch and yaw doublets, a climb."""
    steps = int(round(DURATION_S / DT_S))
    t = np.arange(steps) * DT_S
    cmd = np.full((steps, 4), hover_rad_s)
    # RotorPy rotor order: r1 front-left, r2 front-right, r3 rear-right, r4 rear-left (FLU)
    roll = np.array([1.0, -1.0, -1.0, 1.0])
    pitch = np.array([-1.0, -1.0, 1.0, 1.0])
    yaw = np.array([1.0, -1.0, 1.0, -1.0])
    for start, pattern, size in ((1.0, roll, 8.0), (2.0, pitch, 8.0), (3.0, yaw, 30.0)):
        first = (t >= start) & (t < start + 0.2)
        second = (t >= start + 0.2) & (t < start + 0.4)
        cmd[first] += size * pattern
        cmd[second] -= size * pattern
    cmd[t >= 3.8] *= 1.05
    return cmd


def run_rotorpy(params: dict, commands: np.ndarray, hover: float, integrator) -> tuple:
    quad = Multirotor(copy.deepcopy(params), control_abstraction="cmd_motor_speeds", aero=False,
                      enable_ground=False, integrator_kwargs=integrator)
    state = {"x": np.zeros(3), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]),
             "w": np.zeros(3), "wind": np.zeros(3), "rotor_speeds": np.full(4, hover)}
    start = time.perf_counter()
    for cmd in commands:
        state = quad.step(state, {"cmd_motor_speeds": cmd}, DT_S)
    elapsed = time.perf_counter() - start
    return state, len(commands) / elapsed


def run_ours(params: dict, commands: np.ndarray, hover: float) -> tuple:
    airframe = hummingbird_airframe(params)
    physics = PhysicsParams(gravity_m_s2=ROTORPY_G_M_S2, ground=False, drag=False,
                            gyroscopic=False)
    vehicle = Vehicle(airframe, physics)
    vehicle.reset(rotor_w_rad_s=np.full(4, hover), pos_ned_m=(0.0, 0.0, 0.0))
    vehicle.step(DT_S, np.full(4, hover))  # compile/load the kernels outside the timing
    vehicle.reset(rotor_w_rad_s=np.full(4, hover), pos_ned_m=(0.0, 0.0, 0.0))
    rows = np.ascontiguousarray(commands)
    start = time.perf_counter()
    for cmd in rows:
        vehicle.step(DT_S, cmd)
    elapsed = time.perf_counter() - start
    return vehicle.truth(), len(commands) / elapsed


def main() -> int:
    params = copy.deepcopy(quad_params)
    hover = float(np.sqrt(params["mass"] * ROTORPY_G_M_S2 / (4 * params["k_eta"])))
    commands = scripted_commands(hover)
    print(f"vehicle: RotorPy hummingbird, {params['mass']} kg, hover {hover:.1f} rad/s; "
          f"{DURATION_S} s at {DT_S * 1e3:.0f} ms steps, aero and ground off")
    ours, our_rate = run_ours(params, commands, hover)
    ref_state, _ = run_rotorpy(params, commands, hover, TIGHT)
    default_state, rotorpy_rate = run_rotorpy(params, commands, hover, None)
    flip = np.array([1.0, -1.0, -1.0])
    for label, state in (("RotorPy RK45 rtol 1e-10", ref_state),
                         ("RotorPy RK45 default tolerances", default_state)):
        p_ned = flip * state["x"]
        q = state["q"]
        q_ned = np.array([q[3], q[0], -q[1], -q[2]])
        diff_m = float(np.linalg.norm(ours.pos_ned_m - p_ned))
        q_err = float(min(np.linalg.norm(ours.q_ned_frd - q_ned),
                          np.linalg.norm(ours.q_ned_frd + q_ned)))
        print(f"  vs {label}: end position difference {diff_m:.3e} m "
              f"(travelled {np.linalg.norm(p_ned):.3f} m), quaternion difference {q_err:.2e}")
    print(f"  our end position NED {np.round(ours.pos_ned_m, 4).tolist()} m")
    print(f"step rates: ours {our_rate:,.0f} steps/s (Vehicle.step), "
          f"RotorPy {rotorpy_rate:,.0f} steps/s (Multirotor.step, default RK45): "
          f"{our_rate / rotorpy_rate:,.0f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
