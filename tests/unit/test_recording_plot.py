"""sitl plot's figure from a synthetic recording: a PNG matplotlib reads back; errors."""

import json
import math

import numpy as np
import pytest

from fleet.recording.plot import FIGURE_DPI, FIGURE_SIZE_IN, PlotError, plot_flight
from fleet.recording.reader import read_recording
from fleet.recording.series import euler_from_q_wxyz
from fleet.recording.writer import RecordingWriter


def q_from_yaw(yaw_rad: float) -> list[float]:
    return [math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2)]


def write_climb(path, samples: int = 200) -> None:
    """A 4 s climb to 5 m while yawing, truth at 50 Hz with an estimate slightly off."""
    with RecordingWriter(path, ["sitl/**", "autopilot/**"]) as writer:
        for k in range(samples):
            t_us = k * 20_000
            up_m = 5.0 * k / samples
            yaw_rad = 0.5 * k / samples
            truth = {"seq": k, "time_usec": t_us, "pos_ned_m": [0.1 * k / samples, 0.0, -up_m],
                     "q_wxyz": q_from_yaw(yaw_rad), "rotor_rad_s": [800.0, 810.0, 805.0, 795.0],
                     "armed": True}
            estimate = dict(truth, pos_ned_m=[0.1 * k / samples, 0.02, -up_m + 0.05])
            del estimate["rotor_rad_s"], estimate["armed"]
            writer.write("sitl/0/truth", t_us / 1e6, json.dumps(truth).encode())
            writer.write("autopilot/0/estimate", t_us / 1e6, json.dumps(estimate).encode())


def test_plot_of_a_synthetic_climb_is_a_png_of_the_figure_size(tmp_path):
    import matplotlib.image

    path = tmp_path / "rec.jsonl"
    write_climb(path)
    out = plot_flight(read_recording(path), tmp_path / "flight.png", instance=0)
    size_bytes = out.stat().st_size
    image = matplotlib.image.imread(out)
    expected_hw = (round(FIGURE_SIZE_IN[1] * FIGURE_DPI), round(FIGURE_SIZE_IN[0] * FIGURE_DPI))
    assert image.shape[:2] == expected_hw, (image.shape, expected_hw)
    assert size_bytes > 20_000, f"PNG of {size_bytes} bytes: too small to hold six panels"
    # not a blank page: a good share of the pixels differ from white
    non_white = float(np.mean(image[:, :, :3].min(axis=2) < 0.9))
    assert non_white > 0.02, f"only {non_white:.3%} of pixels are drawn"


def test_plot_without_truth_of_the_instance_is_a_clear_error(tmp_path):
    path = tmp_path / "rec.jsonl"
    write_climb(path, samples=10)
    with pytest.raises(PlotError, match="sitl/3/truth"):
        plot_flight(read_recording(path), tmp_path / "flight.png", instance=3)
    assert not (tmp_path / "flight.png").exists()


def test_euler_from_quaternion_matches_known_rotations():
    half = math.sqrt(0.5)
    c30, s30 = math.cos(math.radians(15)), math.sin(math.radians(15))   # half of 30 deg
    q = np.array([[1, 0, 0, 0], [half, half, 0, 0], [c30, 0, s30, 0], [half, 0, 0, half]])
    euler_deg = np.degrees(euler_from_q_wxyz(q))
    expected_deg = np.array([[0, 0, 0], [90, 0, 0], [0, 30, 0], [0, 0, 90]])
    assert np.allclose(euler_deg, expected_deg, atol=1e-6), euler_deg
