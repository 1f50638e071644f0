"""`sitl plot` of a .tlog: the series read from a synthetic tlog (TlogWriter + pymavlink's
encoders) equal what was written, other systems and components are ignored, corrupt and
truncated files plot what decodes and count the skipped bytes exactly, a tlog without the
vehicle's position or attitude is a clear PlotError, and the CLI's exit codes."""

import random
import subprocess
import sys

import numpy as np
import pytest

from fleet.recording.flight_data import PlotError
from fleet.recording.plot import FIGURE_DPI, FIGURE_SIZE_IN, draw_flight
from fleet.recording.reader import RecordingError
from fleet.recording.series import euler_from_q_wxyz
from fleet.recording.tlog_reader import flight_from_tlog, scan_tlog
import tlog_synthetic as synth

STEPS = 200
FLOAT32_ABS = 1e-5      # MAVLink floats are float32: the values written come back this close


@pytest.fixture
def flight_tlog(tmp_path):
    path = tmp_path / "flight.tlog"
    records = synth.write_flight_tlog(path, STEPS)
    return path, records


def expected(fn, steps=range(STEPS)):
    return np.array([fn(k) for k in steps], dtype=float)


def test_series_equal_what_was_written(flight_tlog):
    path, _records = flight_tlog
    flight = flight_from_tlog(path, instance=0)
    boot_s = (synth.BOOT_MS0 + synth.STEP_MS * np.arange(STEPS)) / 1000.0

    pos = flight.actual.pos_ned_m
    assert len(pos) == STEPS, f"{len(pos)} LOCAL_POSITION_NED samples, wrote {STEPS}"
    assert np.array_equal(pos.t_s, boot_s), (pos.t_s[:3], boot_s[:3])
    err_m = np.max(np.abs(pos.values - expected(synth.position_m)))
    assert err_m < FLOAT32_ABS, f"position off by {err_m} m"

    att = flight.actual.euler_rad
    err_rad = np.max(np.abs(att.values - expected(synth.euler_rad)))
    assert len(att) == STEPS and err_rad < FLOAT32_ABS, (len(att), err_rad)
    assert flight.actual.label == "estimate" and flight.estimate is None, flight.actual.label

    armed_steps = range(0, STEPS, synth.HEARTBEAT_EVERY)
    assert list(flight.armed.values) == [k >= synth.ARM_STEP for k in armed_steps], (
        flight.armed.values)
    # a HEARTBEAT (sent first in its step) takes the time of the vehicle's latest timed message
    # before it (the previous step's), the first one the first time in the file
    want_s = [boot_s[0]] + [boot_s[k - 1] for k in armed_steps[1:]]
    assert np.allclose(flight.armed.t_s, want_s), (flight.armed.t_s[:3], want_s[:3])


def test_setpoints_follow_type_masks_and_quaternions(flight_tlog):
    path, _records = flight_tlog
    flight = flight_from_tlog(path, instance=0)
    sp = flight.pos_sp_ned_m.values
    before = sp[:synth.POSITION_CONTROL_STEP]
    after = sp[synth.POSITION_CONTROL_STEP:]
    assert np.isnan(before).all(), f"ignored axes should be NaN: {before[:2]}"
    err_m = np.max(np.abs(after - expected(synth.target_m,
                                           range(synth.POSITION_CONTROL_STEP, STEPS))))
    assert len(sp) == STEPS and err_m < FLOAT32_ABS, (len(sp), err_m)
    err_rad = np.max(np.abs(flight.euler_sp_rad.values - expected(synth.euler_sp_rad)))
    assert err_rad < 1e-5, f"attitude setpoint off by {err_rad} rad"


def test_servo_outputs_are_the_used_channels_in_us(flight_tlog):
    path, _records = flight_tlog
    commands = flight_from_tlog(path, instance=0).motor_commands
    assert commands.labels == ["servo1", "servo2", "servo3", "servo4"], commands.labels
    want = np.array([[synth.pwm_us(k, c) for c in range(4)] for k in range(STEPS)], dtype=float)
    assert np.array_equal(commands.values.values, want), commands.values.values[:2]
    assert "PWM (us)" in commands.unit, commands.unit


def test_servo_time_unwraps_past_uint32(tmp_path):
    path = tmp_path / "wrap.tlog"
    start_us = (1 << 32) - 1_000_000            # wraps after 1 s, at step 50
    synth.write_flight_tlog(path, 100, servo_time_us0=start_us)
    t_s = flight_from_tlog(path).motor_commands.values.t_s
    want_s = (start_us + synth.STEP_MS * 1000 * np.arange(100)) / 1e6
    assert np.allclose(t_s, want_s, atol=1e-9), (t_s[48:53], want_s[48:53])


def test_instance_selects_the_system_and_other_components_are_ignored(flight_tlog):
    path, _records = flight_tlog
    other = flight_from_tlog(path, instance=1)          # system 2
    x_m = other.actual.pos_ned_m.values[:, 0]
    assert len(x_m) == STEPS and np.allclose(x_m, 100.0 + np.arange(STEPS)), x_m[:3]
    assert len(other.pos_sp_ned_m) == 0 and other.motor_commands is None
    # system 1 component 100 sent roll = 1 rad: never in the vehicle's attitude
    roll = flight_from_tlog(path, instance=0).actual.euler_rad.values[:, 0]
    assert np.max(np.abs(roll)) < 0.11, np.max(np.abs(roll))


def test_plot_of_a_tlog_is_a_png_of_the_figure_size(flight_tlog, tmp_path):
    import matplotlib.image

    path, _records = flight_tlog
    out = draw_flight(flight_from_tlog(path), tmp_path / "tlog.png")
    image = matplotlib.image.imread(out)
    expected_hw = (round(FIGURE_SIZE_IN[1] * FIGURE_DPI), round(FIGURE_SIZE_IN[0] * FIGURE_DPI))
    assert image.shape[:2] == expected_hw, (image.shape, expected_hw)
    non_white = float(np.mean(image[:, :, :3].min(axis=2) < 0.9))
    assert non_white > 0.02, f"only {non_white:.3%} of pixels are drawn"


@pytest.mark.parametrize("garbage", [b"\x00" * 7, b"\x55" * 333, b"\xfd" * 40, b"\xfe\x05" * 9])
def test_garbage_between_records_is_skipped_exactly(flight_tlog, tmp_path, garbage):
    path, records = flight_tlog
    data = path.read_bytes()
    at = records[37][0]                         # a record boundary
    corrupt = tmp_path / "corrupt.tlog"
    corrupt.write_bytes(data[:at] + garbage + data[at:])
    scan = scan_tlog(corrupt, 1)
    assert scan.skipped_bytes == len(garbage), (scan.skipped_bytes, len(garbage))
    assert len(scan.rows["LOCAL_POSITION_NED"]) == STEPS, len(scan.rows["LOCAL_POSITION_NED"])


def test_garbage_inside_a_record_costs_that_record_only(flight_tlog, tmp_path):
    path, records = flight_tlog
    data = path.read_bytes()
    offset, length = records[100]
    corrupt = tmp_path / "corrupt.tlog"
    corrupt.write_bytes(data[:offset + 12] + b"\x13" * 25 + data[offset + 12:])
    scan = scan_tlog(corrupt, 1)
    assert scan.skipped_bytes == 25 + length, (scan.skipped_bytes, 25 + length)
    assert scan.parsed_bytes == len(data) - length, (scan.parsed_bytes, len(data) - length)


def test_half_a_frame_at_the_end_is_skipped_and_reported(flight_tlog, tmp_path):
    path, records = flight_tlog
    data = path.read_bytes()
    offset, length = records[-1]
    cut = tmp_path / "cut.tlog"
    cut.write_bytes(data[:offset + length // 2])
    flight = flight_from_tlog(cut)
    assert flight.warnings == [f"{length // 2} of {offset + length // 2} bytes skipped "
                               "(not a parseable record)"], flight.warnings
    assert len(flight.actual.pos_ned_m) == STEPS, len(flight.actual.pos_ned_m)


def test_non_finite_position_is_skipped_and_counted(tmp_path):
    path = tmp_path / "nan.tlog"
    synth.write_flight_tlog(path, 50, lpos_nan_steps=(3, 9, 27))
    scan = scan_tlog(path, 1)
    assert scan.unusable == {"LOCAL_POSITION_NED x": 3}, scan.unusable
    flight = flight_from_tlog(path)
    assert len(flight.actual.pos_ned_m) == 50, len(flight.actual.pos_ned_m)
    assert any("3 LOCAL_POSITION_NED x unusable" in line for line in flight.notes), flight.notes


def test_tlog_without_the_vehicles_position_or_attitude_names_what_it_found(tmp_path):
    from autopilot.mavlink.tlog import TlogWriter

    path = tmp_path / "other.tlog"
    vehicle, other = synth.Sender(1, 1), synth.Sender(2, 1)
    with TlogWriter.open(path) as writer:
        for k in range(5):
            writer.write(synth.START_US + k, vehicle.frame(lambda e: e.heartbeat_encode(
                2, 12, 0, 0, 4)))
            writer.write(synth.START_US + k, other.frame(lambda e: e.attitude_encode(
                k, 0, 0, 0, 0, 0, 0)))
    with pytest.raises(PlotError) as info:
        flight_from_tlog(path, instance=0)
    message = str(info.value)
    for part in ("no LOCAL_POSITION_NED or ATTITUDE of system 1", "HEARTBEAT x5 from 1/1",
                 "ATTITUDE x5 from 2/1", "0 of"):
        assert part in message, message


def test_missing_or_empty_tlog_is_a_recording_error(tmp_path):
    with pytest.raises(RecordingError, match="no such file"):
        flight_from_tlog(tmp_path / "none.tlog")
    (tmp_path / "empty.tlog").write_bytes(b"")
    with pytest.raises(RecordingError, match="is empty"):
        flight_from_tlog(tmp_path / "empty.tlog")


def test_random_damage_never_escapes_as_another_exception(flight_tlog, tmp_path):
    """40 damaged files (garbage, byte flips, cuts): each plots or is a PlotError."""
    path, _records = flight_tlog
    data = bytearray(path.read_bytes())
    rng = random.Random(7)
    outcomes = {"plotted": 0, "PlotError": 0}
    for trial in range(40):
        if trial < 10:
            damaged = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 3000)))
        else:
            damaged = bytearray(data)
            for _ in range(rng.randrange(1, 200)):
                damaged[rng.randrange(len(damaged))] = rng.randrange(256)
            damaged = bytes(damaged[:rng.randrange(1, len(damaged) + 1)])
        target = tmp_path / f"damaged{trial}.tlog"
        target.write_bytes(damaged)
        try:
            flight = flight_from_tlog(target)
        except PlotError:
            outcomes["PlotError"] += 1
            continue
        scan = scan_tlog(target, 1)
        assert 0 <= scan.skipped_bytes <= len(damaged), (trial, scan.skipped_bytes, len(damaged))
        assert len(flight.actual.pos_ned_m) + len(flight.actual.euler_rad) >= 2, trial
        outcomes["plotted"] += 1
    assert outcomes["PlotError"] >= 10 and outcomes["plotted"] >= 20, outcomes


def test_euler_of_the_quaternion_helper_round_trips():
    for k in (0, 17, 123):
        q = np.array(synth.q_from_euler(*synth.euler_sp_rad(k)))
        back = euler_from_q_wxyz(q)[0]
        assert np.allclose(back, synth.euler_sp_rad(k), atol=1e-12), (back, synth.euler_sp_rad(k))


def run_sitl_plot(*args):
    return subprocess.run([sys.executable, "-m", "fleet", "plot", *args], capture_output=True,
                          text=True, timeout=180)


@pytest.mark.timeout(400)
def test_cli_plots_a_tlog_and_reports_skipped_bytes_and_corrupt_files(flight_tlog, tmp_path):
    path, records = flight_tlog
    data = path.read_bytes()
    damaged = tmp_path / "damaged.tlog"
    damaged.write_bytes(data[:records[5][0]] + b"\x00" * 11 + data[records[5][0]:])
    png = tmp_path / "x.png"
    result = run_sitl_plot(str(damaged), "--out", str(png))
    assert result.returncode == 0, f"exit {result.returncode}: {result.stdout}{result.stderr}"
    assert "11 of" in result.stdout and "bytes skipped" in result.stdout, result.stdout
    assert png.stat().st_size > 20_000, png.stat().st_size

    garbage = tmp_path / "garbage.tlog"
    garbage.write_bytes(bytes(random.Random(1).randrange(256) for _ in range(5000)))
    result = run_sitl_plot(str(garbage), "--out", str(tmp_path / "g.png"))
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1, (result.returncode, result.stderr)
    assert lines[0].startswith("sitl plot: error:") and "no LOCAL_POSITION_NED" in lines[0], lines
    assert not (tmp_path / "g.png").exists()
