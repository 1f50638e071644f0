"""Index layout of the flat float64 arrays shared by the numba kernels and `Vehicle`.

The kernels take plain arrays so that they compile once (numba cache) and run without Python
objects. Every array has a fixed meaning per slot, named here once.
"""

# ---- state vector: rigid body (integrated by RK4), then rotor speeds and servo angles
S_POS = 0  # 3: position of the centre of mass, NED, m
S_VEL = 3  # 3: velocity of the centre of mass, body FRD, m/s
S_QUAT = 6  # 4: q_ned_frd [w, x, y, z]
S_OMEGA = 10  # 3: body rates, FRD, rad/s
N_RIGID = 13  # rotor speeds (rad/s) follow at N_RIGID, then servo angles (rad)

# ---- body parameters
B_MASS = 0  # kg
B_INV_MASS = 1  # 1/kg
B_INERTIA = 2  # 9: row-major 3x3, kg m^2
B_INV_INERTIA = 11  # 9: row-major 3x3, 1/(kg m^2)
B_DRAG_LIN = 20  # 3: N/(m/s) per body axis
B_DRAG_QUAD = 23  # 3: N/(m/s)^2 per body axis
B_GRAVITY = 26  # m/s^2, down along NED z
B_FRICTION = 27  # Coulomb friction coefficient at the contact points
B_GROUND_ON = 28  # 1.0: ground plane z = 0 NED present
B_GYRO_ON = 29  # 1.0: rotor angular momentum on (gyroscopic torque, and -dh/dt with B_ROTOR_REACTION_ON)
B_DRAG_ON = 30  # 1.0: body drag on
B_CONTACT_RADIUS = 31  # m, largest distance of a contact point from the centre of mass
B_ROTOR_REACTION_ON = 32  # 1.0: the rotors' -dh/dt reaction reaches the body (needs B_GYRO_ON)
B_HOME_ALT_M = 33  # m above mean sea level of NED z = 0: the altitude of the air density body drag sees
N_BODY = 34

# ---- rotor table, one row per rotor
R_POS = 0  # 3: hub position, FRD, m
R_AXIS = 3  # 3: thrust axis at servo angle 0, FRD unit vector
R_SPIN = 6  # +1 / -1 (docs/architecture.md rotor convention)
R_KF = 7  # N/(rad/s)^2
R_KM = 8  # N m/(rad/s)^2
R_W_MAX = 9  # rad/s
R_TAU_UP = 10  # s
R_TAU_DOWN = 11  # s
R_INERTIA = 12  # kg m^2 about the spin axis
R_SERVO = 13  # servo index, or -1 for a fixed rotor
R_INPLANE_DRAG = 14  # N/((m/s)(rad/s)): in-plane drag -c |w| v_perp at the hub
R_DRAG_UNIT = 15  # 27: the W_DRAG_* matrices of this rotor at c |w| = 1 and servo angle 0
N_ROTOR_COLS = 42

# ---- servo table, one row per servo
V_AXIS = 0  # 3: tilt axis, FRD unit vector
V_MIN = 3  # rad
V_MAX = 4  # rad
V_RATE = 5  # rad/s
N_SERVO_COLS = 6

# ---- per-step outputs
O_SPECIFIC_FORCE = 0  # 3: non-gravitational force / mass, FRD, m/s^2 (ground reaction included)
O_ON_GROUND = 3  # 1.0 when a contact point carried load during the last step
O_CONTACT_IMPULSE = 4  # 3: ground impulse over the last step, NED, N s
O_MEAN_SPECIFIC_FORCE = 7  # 3: mean specific force over the last step_vehicle call, FRD, m/s^2
O_MEAN_OMEGA = 10  # 3: mean body rate over the last step_vehicle call, FRD, rad/s
N_OUT = 13

# ---- stage table: rotor wrench at the RK4 times t, t + dt/2, t + dt
W_FORCE = 0  # 3: total rotor force, FRD, N
W_MOMENT = 3  # 3: total rotor moment about the centre of mass, FRD, N m
W_MOMENTUM = 6  # 3: total rotor angular momentum, FRD, N m s
# In-plane rotor drag is linear in the air-relative velocity va (FRD, m/s) and the body rate
# omega (FRD, rad/s); the rotor speeds and axes at the stage time fix three 3x3 matrices
# (row-major) with  F = -(A va + B omega)  and  M = -(B^T va + D omega)  (FRD, N and N m):
W_DRAG_F_VEL = 9  # 9: A, N/(m/s)
W_DRAG_F_RATE = 18  # 9: B, N/(rad/s); its transpose is the moment per va, N m/(m/s)
W_DRAG_M_RATE = 27  # 9: D, N m/(rad/s)
N_DRAG_MATRIX = 27  # A, B, D in a row from W_DRAG_F_VEL
W_DRAG_ACTIVE = 36  # 1.0 if any rotor adds in-plane drag at this stage (else A, B, D are zero)
N_WRENCH = 37
N_STAGES = 3

# ---- kernel status codes (0 = ok)
OK = 0
ERR_SHAPE_W_CMD = 1
ERR_SHAPE_SERVO_CMD = 2
ERR_SHAPE_WIND = 3
ERR_NONFINITE_INPUT = 4
ERR_BAD_DT = 5
ERR_NONFINITE_STATE = 6

ERROR_TEXT = {
    ERR_SHAPE_W_CMD: "w_cmd_rad_s must have one value per rotor",
    ERR_SHAPE_SERVO_CMD: "servo_cmd_rad must have one value per servo",
    ERR_SHAPE_WIND: "wind_ned_m_s must have 3 values",
    ERR_NONFINITE_INPUT: "commands and wind must be finite (sanitise them with ActuatorMap)",
    ERR_BAD_DT: "dt_s must be finite, positive and at most MAX_DT_S",
    ERR_NONFINITE_STATE: "the step produced a non-finite state; the state was left unchanged",
}

# ---- truth buffer (Vehicle.truth_view / truth): the state as the loop and sensors read it
T_POS = 0  # 3: position of the centre of mass, NED, m
T_VEL_NED = 3  # 3: velocity of the centre of mass, NED, m/s
T_QUAT = 6  # 4: q_ned_frd [w, x, y, z]
T_OMEGA = 10  # 3: body rates, FRD, rad/s
T_SPECIFIC_FORCE = 13  # 3: end-of-step specific force, FRD, m/s^2
T_MEAN_SPECIFIC_FORCE = 16  # 3: mean specific force over the last step call, FRD, m/s^2
T_MEAN_OMEGA = 19  # 3: mean body rate over the last step call, FRD, rad/s
T_ROTORS = 22  # n_rotors rotor speeds (rad/s), then the servo angles (rad)
