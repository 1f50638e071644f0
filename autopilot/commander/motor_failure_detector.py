"""A model-based motor-failure detector: a stopped motor the autopilot is not told about (no ESC
report; the simulator's `motor:I` fault), found from the gyro.

PX4 has no such detector (it learns a motor failure from the ESC current: FailureDetector
FD_ACT_MOT_THR / FD_ACT_MOT_TOUT); this one is ours. At each commander step (50 Hz):

    tau_measured = I dw/dt + w x (I w)            body FRD, N m; w the estimated body rates
    tau_expected = B_tau eta                      the allocation's torque rows times the thrust
                                                  fractions it commanded over the interval
    r            = tau_measured - tau_expected    low-passed with RESIDUAL_TAU_S

A motor k that gives no thrust leaves r = -B_tau[:, k] eta_k: the residual lies along motor k's
column, pointing against it. Its missing thrust fraction is s_k = -(r . b_k) / |b_k|^2; motor k
is named failed when s_k is at least FD_MOT_RES_THR (a fraction of its maximum thrust), the
column explains at least EXPLAINED_SHARE of the residual's length, and both held for
FD_MOT_RES_TTRI seconds. The verdict latches (a stopped motor is removed from the allocation and
stays removed), and it names one motor only: after a failure the vehicle may spin (a quad gives up
yaw) and the model (no rotor gyroscopics, no aerodynamic torques) no longer holds, so a second
verdict would be a false one; PX4's CA_FAILURE_MODE 1 also removes the first failed motor only. Only while flying at least MIN_HEIGHT_M above home: on the ground, and in the
last moments of a landing in wind, when a leg touches before the land detector sees the contact,
the ground makes torques the model has not got. NaN rates (a failed gyro) skip the step: no verdict, nothing kept.
"""
from __future__ import annotations

import math

import numpy as np

RESIDUAL_TAU_S = 0.06          # low-pass of the residual torque, s (our choice: three 50 Hz steps)
EXPLAINED_SHARE = 0.8          # |r projected on b_k| / |r| needed to name motor k (our choice)
MAX_STEP_S = 0.1               # a longer gap between steps restarts the derivative
MIN_HEIGHT_M = 1.0             # above home; lower, no verdict (our choice: legs touch in a windy landing)


class MotorFailureDetector:
    """See the module docstring. torque_columns: (3, n) N m per unit thrust fraction (body FRD, the
    allocation's B[0:3, :n_rotors]); inertia_frd_kg_m2: (3, 3)."""

    def __init__(self, torque_columns, inertia_frd_kg_m2) -> None:
        self._b = np.array(torque_columns, dtype=float)
        self._inertia = np.array(inertia_frd_kg_m2, dtype=float)
        self._inertia_rows = tuple(tuple(row) for row in self._inertia.tolist())
        self._b_norm2 = np.maximum(np.einsum("ij,ij->j", self._b, self._b), 1e-12)
        self.n_motors = self._b.shape[1]
        self._prev_omega = np.full(3, math.nan)
        self._prev_t_us = -1
        self._prev_eta = np.zeros(self.n_motors)
        self.residual_frd_nm = np.zeros(3)
        self.missing_fraction = np.zeros(self.n_motors)   # s_k of the last step
        self._suspect = -1
        self._suspect_since_us = -1
        self.failed_mask = 0                # latched: bit k = motor k named failed

    def reset(self) -> None:
        """Forget the derivative and the suspect (landed, disarmed, a gap); the verdict stays."""
        self._prev_omega[:] = math.nan
        self._prev_t_us = -1
        self.residual_frd_nm[:] = 0.0
        self._suspect = -1

    def update(self, t_us: int, omega_frd_rad_s, eta, flying: bool, threshold: float, trigger_s: float) -> int:
        """One step; eta: the thrust fractions commanded now (used for the next interval).
        Returns failed_mask."""
        wx, wy, wz = (float(v) for v in omega_frd_rad_s)   # 3-vectors in scalars: 50 Hz, every flight
        eta = np.asarray(eta, dtype=float)
        if not flying or not math.isfinite(wx + wy + wz + sum(eta.tolist())):
            self.reset()
            return self.failed_mask
        dt_s = (t_us - self._prev_t_us) * 1e-6
        px, py, pz = self._prev_omega.tolist()
        if self._prev_t_us < 0 or not 0.0 < dt_s <= MAX_STEP_S or not math.isfinite(px + py + pz):
            self._remember(t_us, (wx, wy, wz), eta)
            return self.failed_mask
        (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = self._inertia_rows
        ax, ay, az = (wx - px) / dt_s, (wy - py) / dt_s, (wz - pz) / dt_s
        hx = i00 * wx + i01 * wy + i02 * wz          # I w, kg m^2/s
        hy = i10 * wx + i11 * wy + i12 * wz
        hz = i20 * wx + i21 * wy + i22 * wz
        measured = (i00 * ax + i01 * ay + i02 * az + wy * hz - wz * hy,
                    i10 * ax + i11 * ay + i12 * az + wz * hx - wx * hz,
                    i20 * ax + i21 * ay + i22 * az + wx * hy - wy * hx)
        expected = (self._b @ self._prev_eta).tolist()
        k = 1.0 - math.exp(-dt_s / RESIDUAL_TAU_S)
        r = self.residual_frd_nm
        for axis in range(3):
            r[axis] += k * (measured[axis] - expected[axis] - r[axis])
        self._remember(t_us, (wx, wy, wz), eta)
        self._judge(t_us, threshold, trigger_s)
        return self.failed_mask

    def _remember(self, t_us: int, omega, eta) -> None:
        self._prev_omega[:] = omega
        self._prev_t_us = int(t_us)
        self._prev_eta[:] = eta

    def _judge(self, t_us: int, threshold: float, trigger_s: float) -> None:
        r = self.residual_frd_nm
        self.missing_fraction[:] = -(r @ self._b) / self._b_norm2
        k = int(self.missing_fraction.argmax())
        s = float(self.missing_fraction[k])
        r_norm = math.hypot(*r.tolist())
        explained = s * math.sqrt(self._b_norm2[k]) / r_norm if r_norm > 0.0 else 0.0
        if self.failed_mask or s < threshold or explained < EXPLAINED_SHARE:
            self._suspect = -1
            return
        if k != self._suspect:
            self._suspect, self._suspect_since_us = k, int(t_us)
        if t_us - self._suspect_since_us >= trigger_s * 1_000_000:
            self.failed_mask |= 1 << k
