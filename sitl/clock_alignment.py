"""The offset between two clocks that stamp samples of the same signal.

The autopilot stamps its MAVLink messages with its interface time (time_boot_ms), which can run
ahead of the simulation time by the wall duration of HIL outages (including the wait for the
simulator at start). Its Zenoh estimate carries the same estimated position stamped in flight
time (= simulation time). Finding the shift that best overlays LOCAL_POSITION_NED on the Zenoh
estimate gives offset = interface time - simulation time, so step times measured in vehicle time
can be placed on the ground-truth trajectory.

Method: least squares over a coarse grid of candidate offsets, then finer grids around the best,
with linear interpolation of the reference; only candidates under which most of the probe
samples fall inside the reference's time span count.
"""

from __future__ import annotations

import numpy as np

GRID_STEPS_S = (0.05, 0.002, 0.0002)  # coarse grid, then finer grids around the previous best
MIN_OVERLAP = 0.9  # share of probe samples that must fall inside the reference span
MIN_MOTION_M = 1.0  # the probe must move this much, else the fit is ambiguous


class AlignmentError(ValueError):
    """The two series cannot be aligned (no overlap, no motion, too few samples)."""


def _cost(offset_s: float, probe_t: np.ndarray, probe_pos: np.ndarray, ref_t: np.ndarray,
          ref_pos: np.ndarray) -> float:
    t = probe_t - offset_s
    inside = (t >= ref_t[0]) & (t <= ref_t[-1])
    if inside.mean() < MIN_OVERLAP:
        return np.inf
    err = np.zeros(int(inside.sum()))
    for axis in range(3):
        err += (probe_pos[inside, axis] - np.interp(t[inside], ref_t, ref_pos[:, axis])) ** 2
    return float(err.mean())


def _best_on_grid(grid: np.ndarray, *series) -> tuple[float, float]:
    costs = np.array([_cost(d, *series) for d in grid])
    k = int(np.argmin(costs))
    return float(grid[k]), float(costs[k])


def clock_offset_s(probe_t_s, probe_pos_m, ref_t_s, ref_pos_m, max_offset_s: float) -> tuple[float, float]:
    """(offset, RMS residual m): probe clock = reference clock + offset, |offset| <= max_offset_s.

    probe: (N,) times and (N, 3) positions on the clock to be mapped; reference: (M,) and (M, 3).
    """
    probe_t = np.asarray(probe_t_s, dtype=float)
    probe_pos = np.asarray(probe_pos_m, dtype=float).reshape(-1, 3)
    ref_t = np.asarray(ref_t_s, dtype=float)
    ref_pos = np.asarray(ref_pos_m, dtype=float).reshape(-1, 3)
    if probe_t.size < 10 or ref_t.size < 10 or probe_t.size != probe_pos.shape[0] or ref_t.size != ref_pos.shape[0]:
        raise AlignmentError(f"need at least 10 samples in each series, got {probe_t.size} and {ref_t.size}")
    order = np.argsort(ref_t, kind="stable")
    ref_t, ref_pos = ref_t[order], ref_pos[order]
    motion_m = float(np.max(np.ptp(probe_pos, axis=0)))
    if motion_m < MIN_MOTION_M:
        raise AlignmentError(f"the probe moves only {motion_m:.2f} m: the offset would be ambiguous")
    series = (probe_t, probe_pos, ref_t, ref_pos)
    step = GRID_STEPS_S[0]
    best, cost = _best_on_grid(np.arange(-max_offset_s, max_offset_s + step / 2, step), *series)
    if not np.isfinite(cost):
        raise AlignmentError(f"the series never overlap within +/- {max_offset_s:g} s")
    for previous, step in zip(GRID_STEPS_S, GRID_STEPS_S[1:]):
        best, cost = _best_on_grid(np.arange(best - previous, best + previous + step / 2, step), *series)
    return best, float(np.sqrt(cost))
