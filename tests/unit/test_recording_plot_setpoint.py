"""sitl plot's setpoint panels from synthetic recordings with `autopilot/{i}/setpoint` and
`autopilot/{i}/actuators` (the autopilot's schema): the series equal what was written,
malformed payloads are skipped and counted by field, recordings without these keys still plot
and the panels say so."""

import json
import math

import numpy as np
import pytest

from fleet.recording.flight_data import flight_from_recording
from fleet.recording.plot import FIGURE_DPI, FIGURE_SIZE_IN, draw_flight, plot_flight
from fleet.recording.reader import read_recording
from fleet.recording.setpoint_panels import (NO_SETPOINT, attitude_setpoint_panel, motor_panel,
                                            position_setpoint_panel)
from fleet.recording.setpoint_series import actuator_series, setpoint_series
from fleet.recording.writer import RecordingWriter

SAMPLES = 150               # 3 s at 50 Hz
STEP_US = 20_000
POSITION_CONTROL_FROM = 40  # before: every pos_sp axis null (idle on the ground)
N_ROTORS = 4


def truth(k: int) -> dict:
    up_m = min(k, 100) * 0.05
    return {"seq": k, "time_usec": k * STEP_US, "pos_ned_m": [0.001 * k, 0.0, -up_m],
            "q_wxyz": [1.0, 0.0, 0.0, 0.0], "rotor_rad_s": [700.0 + k] * N_ROTORS, "armed": k > 20}


def setpoint(k: int) -> dict:
    held = k >= POSITION_CONTROL_FROM
    roll_sp, pitch_sp, yaw_sp = 0.01 * math.sin(0.1 * k), -0.02, 0.0
    return {"seq": k, "time_usec": k * STEP_US + 500,
            "control_mode": "flying" if held else "idle",
            "pos_sp_ned_m": [0.2, -0.1, -5.0] if held else [None, None, None],
            "vel_sp_ned_m_s": [0.0, 0.0, -0.5], "accel_sp_ned_m_s2": [0.0, 0.0, 0.1],
            "yaw_sp_rad": yaw_sp if held else None,
            "q_sp_wxyz": q_from_roll_pitch(roll_sp, pitch_sp),
            "euler_sp_rad": [roll_sp, pitch_sp, yaw_sp], "rate_sp_frd_rad_s": [0.0, 0.0, 0.0],
            "thrust_sp_n": 14.7, "collective_thrust": 0.45}


def q_from_roll_pitch(roll: float, pitch: float) -> list[float]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    return [cr * cp, sr * cp, cr * sp, -sr * sp]


def actuators(k: int) -> dict:
    motor_u = [0.4 + 0.001 * k + 0.01 * r for r in range(N_ROTORS)]
    return {"seq": k, "time_usec": k * STEP_US + 700, "armed": k > 20,
            "controls": motor_u + [0.0] * (16 - N_ROTORS), "motor_u": motor_u, "servo_u": [],
            "torque_sp_frd_nm": [0.0, 0.0, 0.0], "torque_achieved_frd_nm": [0.0, 0.0, 0.0],
            "thrust_sp_n": 14.7, "thrust_achieved_n": 14.6,
            "saturated": {"roll_pitch": False, "yaw": k % 10 == 0, "thrust": k % 4 == 0}}


def write_recording(path, samples=SAMPLES, with_setpoints=True, extra=()) -> None:
    """Truth, estimate (= truth + 2 cm north), setpoint and actuators at 50 Hz; `extra`
    (key, payload) lines are written after them."""
    with RecordingWriter(path, ["sitl/**", "autopilot/**"]) as writer:
        for k in range(samples):
            t_s = k * STEP_US / 1e6
            row = truth(k)
            writer.write("sitl/0/truth", t_s, json.dumps(row).encode())
            estimate = {key: row[key] for key in ("seq", "time_usec", "q_wxyz")}
            estimate["pos_ned_m"] = [row["pos_ned_m"][0] + 0.02] + row["pos_ned_m"][1:]
            writer.write("autopilot/0/estimate", t_s, json.dumps(estimate).encode())
            if with_setpoints:
                writer.write("autopilot/0/setpoint", t_s, json.dumps(setpoint(k)).encode())
                writer.write("autopilot/0/actuators", t_s, json.dumps(actuators(k)).encode())
        for key, payload in extra:
            text = payload if isinstance(payload, str) else json.dumps(payload)
            writer.write(key, 10.0, text.encode())


def test_setpoint_series_equal_what_was_written(tmp_path):
    path = tmp_path / "rec.jsonl"
    write_recording(path)
    series = setpoint_series(read_recording(path), 0)
    pos = series.pos_sp_ned_m
    want_t_s = (np.arange(SAMPLES) * STEP_US + 500) / 1e6
    assert len(pos) == SAMPLES and np.allclose(pos.t_s, want_t_s, atol=1e-12), (
        len(pos), pos.t_s[:2])
    assert np.isnan(pos.values[:POSITION_CONTROL_FROM]).all(), pos.values[:2]
    held = pos.values[POSITION_CONTROL_FROM:]
    assert np.array_equal(held, np.tile([0.2, -0.1, -5.0], (len(held), 1))), held[:2]
    want_euler = np.array([setpoint(k)["euler_sp_rad"] for k in range(SAMPLES)])
    assert np.array_equal(series.euler_sp_rad.values, want_euler), series.euler_sp_rad.values[:2]
    assert series.counts.used == SAMPLES and not series.counts.skipped, series.counts


def test_attitude_setpoint_falls_back_to_the_quaternion(tmp_path):
    path = tmp_path / "rec.jsonl"
    payloads = []
    for k in range(5):
        p = setpoint(k)
        del p["euler_sp_rad"]
        payloads.append(("autopilot/0/setpoint", p))
    write_recording(path, samples=3, with_setpoints=False, extra=payloads)
    euler = setpoint_series(read_recording(path), 0).euler_sp_rad.values
    want = np.array([[0.01 * math.sin(0.1 * k), -0.02, 0.0] for k in range(5)])
    assert np.allclose(euler, want, atol=1e-12), (euler, want)


def test_actuator_series_motor_u_and_saturation_shares(tmp_path):
    path = tmp_path / "rec.jsonl"
    write_recording(path)
    series = actuator_series(read_recording(path), 0)
    want = np.array([actuators(k)["motor_u"] for k in range(SAMPLES)])
    assert series.motor_u.values.shape == (SAMPLES, N_ROTORS), series.motor_u.values.shape
    assert np.array_equal(series.motor_u.values, want), series.motor_u.values[:2]
    share = series.saturated_share
    want_share = {"roll_pitch": 0.0, "yaw": 15 / SAMPLES, "thrust": 38 / SAMPLES}
    assert share == pytest.approx(want_share, abs=1e-12), (share, want_share)
    assert series.saturation_samples == SAMPLES, series.saturation_samples


MALFORMED_SETPOINTS = [
    ("time_usec", {"pos_sp_ned_m": [0, 0, -1], "euler_sp_rad": [0, 0, 0]}),
    ("time_usec", {"time_usec": True, "pos_sp_ned_m": [0, 0, -1], "euler_sp_rad": [0, 0, 0]}),
    ("time_usec", {"time_usec": -5, "pos_sp_ned_m": [0, 0, -1], "euler_sp_rad": [0, 0, 0]}),
    ("time_usec", {"time_usec": "12", "pos_sp_ned_m": [0, 0, -1], "euler_sp_rad": [0, 0, 0]}),
    ("pos_sp_ned_m", {"time_usec": 1, "euler_sp_rad": [0, 0, 0]}),
    ("pos_sp_ned_m", {"time_usec": 1, "pos_sp_ned_m": [0, 0], "euler_sp_rad": [0, 0, 0]}),
    ("pos_sp_ned_m", {"time_usec": 1, "pos_sp_ned_m": "0,0,0", "euler_sp_rad": [0, 0, 0]}),
    ("pos_sp_ned_m", {"time_usec": 1, "pos_sp_ned_m": [0, "x", 0], "euler_sp_rad": [0, 0, 0]}),
    ("pos_sp_ned_m", {"time_usec": 1, "pos_sp_ned_m": [0, float("nan"), 0],
                      "euler_sp_rad": [0, 0, 0]}),
    ("pos_sp_ned_m", {"time_usec": 1, "pos_sp_ned_m": [0, True, 0], "euler_sp_rad": [0, 0, 0]}),
    ("euler_sp_rad", {"time_usec": 1, "pos_sp_ned_m": [0, 0, 0], "euler_sp_rad": None}),
    ("euler_sp_rad", {"time_usec": 1, "pos_sp_ned_m": [0, 0, 0],
                      "euler_sp_rad": [0, float("inf"), 0]}),
    ("euler_sp_rad", {"time_usec": 1, "pos_sp_ned_m": [0, 0, 0], "euler_sp_rad": [0, None, 0]}),
    ("q_sp_wxyz", {"time_usec": 1, "pos_sp_ned_m": [0, 0, 0], "q_sp_wxyz": [0, 0, 0, 0]}),
    ("q_sp_wxyz", {"time_usec": 1, "pos_sp_ned_m": [0, 0, 0]}),
    ("not an object", [1, 2, 3]),
    ("not an object", "just text"),
    ("not an object", None),
]


def test_malformed_setpoints_are_skipped_and_counted_by_field(tmp_path):
    path = tmp_path / "rec.jsonl"
    extra = [("autopilot/0/setpoint", payload) for _field, payload in MALFORMED_SETPOINTS]
    extra.append(("autopilot/0/setpoint", "{not json"))      # the writer keeps it as text
    write_recording(path, samples=20, extra=extra)
    counts = setpoint_series(read_recording(path), 0).counts
    want = {}
    for field_name, _payload in MALFORMED_SETPOINTS + [("not an object", None)]:
        want[field_name] = want.get(field_name, 0) + 1
    assert counts.skipped == want, (counts.skipped, want)
    assert counts.used == 20 and counts.seen == 20 + len(extra), (counts.used, counts.seen)


def test_malformed_actuators_and_truth_are_skipped_and_counted(tmp_path):
    path = tmp_path / "rec.jsonl"
    extra = [("autopilot/0/actuators", {"time_usec": 1}),
             ("autopilot/0/actuators", {"time_usec": 1, "motor_u": []}),
             ("autopilot/0/actuators", {"time_usec": 1, "motor_u": [0.5, float("nan")]}),
             ("autopilot/0/actuators", {"time_usec": 2, "motor_u": [0.5], "saturated": "yes"}),
             ("sitl/0/truth", {"time_usec": 1, "pos_ned_m": [0, 0, None], "q_wxyz": [1, 0, 0, 0]}),
             ("sitl/0/truth", {"time_usec": 1, "pos_ned_m": [0, 0, 0], "q_wxyz": [1, 0, 0, 0],
                               "armed": "yes"}),
             ("sitl/0/truth", {"time_usec": 1, "pos_ned_m": [0, 0, 0], "q_wxyz": [0, 0, 0, 0]}),
             ("sitl/0/truth", {"time_usec": 10 ** 400, "pos_ned_m": [0, 0, 0],
                               "q_wxyz": [1, 0, 0, 0]}),
             ("sitl/0/truth", {"time_usec": 1, "pos_ned_m": [10 ** 400, 0, 0],
                               "q_wxyz": [1, 0, 0, 0]})]
    write_recording(path, samples=20, extra=extra)
    recording = read_recording(path)
    act = actuator_series(recording, 0)
    assert act.counts.skipped == {"motor_u": 3}, act.counts.skipped
    # the short row is padded with NaN; its bad `saturated` leaves it out of the shares
    assert act.motor_u.values.shape == (21, N_ROTORS) and act.saturation_samples == 20, (
        act.motor_u.values.shape, act.saturation_samples)
    flight = flight_from_recording(recording, 0)
    assert len(flight.actual.pos_ned_m) == 20, len(flight.actual.pos_ned_m)
    notes = "\n".join(flight.notes)
    assert ("sitl/0/truth: 20 used, 5 skipped (armed 1, pos_ned_m 2, q_wxyz 1, time_usec 1)"
            in notes), notes
    assert "autopilot/0/actuators: 21 used, 3 skipped (motor_u 3)" in notes, notes
    out = draw_flight(flight, tmp_path / "flight.png")
    assert out.stat().st_size > 20_000, out.stat().st_size


def test_plot_with_setpoints_is_a_png_of_the_figure_size(tmp_path):
    import matplotlib.image

    path = tmp_path / "rec.jsonl"
    write_recording(path)
    out = plot_flight(read_recording(path), tmp_path / "flight.png", instance=0)
    image = matplotlib.image.imread(out)
    expected_hw = (round(FIGURE_SIZE_IN[1] * FIGURE_DPI), round(FIGURE_SIZE_IN[0] * FIGURE_DPI))
    assert image.shape[:2] == expected_hw, (image.shape, expected_hw)
    non_white = float(np.mean(image[:, :, :3].min(axis=2) < 0.9))
    assert non_white > 0.03, f"only {non_white:.3%} of pixels are drawn"


def panel_texts(panel, flight):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    try:
        panel(ax, flight)
        return [t.get_text() for t in ax.texts], len(ax.lines), len(fig.axes)
    finally:
        plt.close(fig)


def test_recording_without_setpoints_says_so_and_still_plots(tmp_path):
    path = tmp_path / "old.jsonl"
    write_recording(path, samples=30, with_setpoints=False)
    flight = flight_from_recording(read_recording(path), 0)
    for panel in (position_setpoint_panel, attitude_setpoint_panel):
        texts, lines, _axes = panel_texts(panel, flight)
        assert texts == [NO_SETPOINT] and lines == 0, (panel.__name__, texts, lines)
    texts, lines, axes = panel_texts(motor_panel, flight)
    assert lines == N_ROTORS and axes == 1, (lines, axes)        # speeds only, no twin axis
    out = plot_flight(read_recording(path), tmp_path / "old.png", 0)
    assert out.stat().st_size > 20_000, out.stat().st_size


def test_setpoint_panels_draw_setpoint_against_truth(tmp_path):
    path = tmp_path / "rec.jsonl"
    write_recording(path)
    flight = flight_from_recording(read_recording(path), 0)
    texts, lines, _axes = panel_texts(position_setpoint_panel, flight)
    assert texts == [] and lines == 6, (texts, lines)            # N, E, height x truth, setpoint
    texts, lines, _axes = panel_texts(attitude_setpoint_panel, flight)
    assert texts == [] and lines == 4, (texts, lines)            # roll, pitch x truth, setpoint
    _texts, _lines, axes = panel_texts(motor_panel, flight)
    assert axes == 2, f"{axes} axes: motor_u commands need their own right-hand axis"
    labels = flight.motor_commands.labels
    assert labels == [f"motor_u {k}" for k in range(N_ROTORS)], labels
