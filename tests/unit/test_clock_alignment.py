"""sitl.clock_alignment recovers a known shift between two samplings of one trajectory."""

import numpy as np
import pytest

from sitl.clock_alignment import AlignmentError, clock_offset_s


def trajectory(t_s: np.ndarray) -> np.ndarray:
    """Rest, climb 2 m/s to 10 m, hover with a small wobble, descend: NED positions."""
    z = -np.clip(2.0 * (t_s - 5.0), 0.0, 10.0) + np.clip(0.7 * (t_s - 25.0), 0.0, 10.0)
    x = 0.1 * np.sin(0.5 * t_s)
    y = 0.05 * np.cos(0.3 * t_s)
    return np.column_stack([x, y, z])


@pytest.mark.parametrize("true_offset_s", [0.0, 1.0347, -2.5, 37.2])
def test_recovers_the_offset_to_a_millisecond(true_offset_s):
    ref_t = np.arange(0.0, 45.0, 0.02)  # 50 Hz on the reference clock
    probe_ref_t = np.arange(3.013, 40.0, 0.02)  # another phase, same trajectory
    rng = np.random.default_rng(1)
    probe_pos = trajectory(probe_ref_t).astype(np.float32) + rng.normal(0, 1e-3, (probe_ref_t.size, 3))
    offset, rms = clock_offset_s(probe_ref_t + true_offset_s, probe_pos, ref_t, trajectory(ref_t), 60.0)
    assert abs(offset - true_offset_s) < 1e-3, (offset, true_offset_s)
    assert rms < 0.01, rms


def test_a_still_probe_is_refused():
    t = np.arange(0.0, 10.0, 0.02)
    still = np.zeros((t.size, 3))
    with pytest.raises(AlignmentError, match="ambiguous"):
        clock_offset_s(t, still, t, still, 5.0)


def test_series_that_never_overlap_are_refused():
    t = np.arange(0.0, 30.0, 0.02)
    with pytest.raises(AlignmentError, match="never overlap"):
        clock_offset_s(t + 100.0, trajectory(t), t, trajectory(t), 5.0)
