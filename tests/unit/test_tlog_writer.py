"""TlogWriter: .tlog files pymavlink's mavutil and mavlogdump read back, flush timing, file
naming, and write errors that are counted instead of raised."""

import logging
import os
import subprocess
import sys

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.tlog import (BUFFER_LIMIT_BYTES, FLUSH_PERIOD_S, TIMESTAMP_BYTES,
                                    TlogError, TlogWriter, tlog_path)

START_US = 1_767_225_600_000_000        # 2026-01-01 00:00:00 UTC, microseconds since the epoch
STEP_US = 20_000                         # 50 Hz


class FakeClock:
    """Writer clock (s) the test moves by hand."""

    def __init__(self) -> None:
        self.now_s = 100.0

    def __call__(self) -> float:
        return self.now_s


def frames_of_a_short_flight(count: int):
    """(timestamp_us, frame bytes, kind, values) of alternating HEARTBEAT / ATTITUDE / LOCAL_
    POSITION_NED frames of system 1, component 1, built with pymavlink's MAVLink 2 encoder."""
    enc = mavlink.MAVLink(None, 1, 1)
    out = []
    for k in range(count):
        t_us = START_US + k * STEP_US + 3   # odd microseconds: the low bits must survive
        kind = k % 3
        if kind == 0:
            msg = enc.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4,
                                       mavlink.MAV_MODE_FLAG_SAFETY_ARMED, k, 4)
            values = {"custom_mode": k, "base_mode": mavlink.MAV_MODE_FLAG_SAFETY_ARMED}
        elif kind == 1:
            msg = enc.attitude_encode(k * 20, 0.01 * k, -0.02 * k, 0.5, 0.0, 0.0, 0.0)
            values = {"time_boot_ms": k * 20, "roll": 0.01 * k, "pitch": -0.02 * k}
        else:
            msg = enc.local_position_ned_encode(k * 20, 0.1 * k, -0.1 * k, -2.0, 0, 0, 0)
            values = {"time_boot_ms": k * 20, "x": 0.1 * k, "y": -0.1 * k, "z": -2.0}
        frame = msg.pack(enc)
        enc.seq = (enc.seq + 1) & 0xFF
        out.append((t_us, frame, msg.get_type(), values))
    return out


def read_back(path):
    connection = mavutil.mavlink_connection(str(path))
    messages = []
    try:
        while (msg := connection.recv_msg()) is not None:
            messages.append(msg)
    finally:
        connection.close()
    return messages


def test_frames_read_back_by_mavutil_with_types_values_and_timestamps(tmp_path):
    path = tmp_path / "flight.tlog"
    frames = frames_of_a_short_flight(60)
    with TlogWriter.open(path) as writer:
        for t_us, frame, _kind, _values in frames:
            writer.write(t_us, frame)
    expected_bytes = sum(TIMESTAMP_BYTES + len(f) for _t, f, _k, _v in frames)
    assert (writer.records, writer.bytes) == (60, expected_bytes), (writer.records, writer.bytes)
    assert path.stat().st_size == expected_bytes, (path.stat().st_size, expected_bytes)
    messages = read_back(path)
    assert len(messages) == len(frames), f"{len(messages)} messages read, {len(frames)} written"
    worst_dt_s = 0.0
    for msg, (t_us, _frame, kind, values) in zip(messages, frames):
        assert msg.get_type() == kind, (msg.get_type(), kind)
        assert (msg.get_srcSystem(), msg.get_srcComponent()) == (1, 1), msg
        for name, value in values.items():
            assert getattr(msg, name) == pytest.approx(value, abs=1e-6), (kind, name, msg)
        worst_dt_s = max(worst_dt_s, abs(msg._timestamp - t_us / 1e6))
    assert worst_dt_s <= 1e-6, f"timestamps off by up to {worst_dt_s * 1e6:.3f} us"


def test_mavlogdump_lists_every_message(tmp_path):
    path = tmp_path / "flight.tlog"
    frames = frames_of_a_short_flight(30)
    with TlogWriter.open(path) as writer:
        for t_us, frame, _kind, _values in frames:
            writer.write(t_us, frame)
    result = subprocess.run([sys.executable, "-m", "pymavlink.tools.mavlogdump", str(path)],
                            capture_output=True, text=True, timeout=120,
                            env=dict(os.environ, TZ="UTC"))
    assert result.returncode == 0, f"exit {result.returncode}: {result.stderr[-500:]}"
    lines = result.stdout.splitlines()
    counts = {kind: sum(f" {kind} {{" in line for line in lines)
              for kind in ("HEARTBEAT", "ATTITUDE", "LOCAL_POSITION_NED")}
    assert counts == {"HEARTBEAT": 10, "ATTITUDE": 10, "LOCAL_POSITION_NED": 10}, (
        counts, result.stdout[:500])
    # each line starts with the record's time (local time, here UTC): 50 Hz from START_US
    assert lines[0].startswith("2026-01-01 00:00:00.00:") and lines[-1].startswith(
        "2026-01-01 00:00:00.58:"), (lines[0], lines[-1])


def test_write_is_buffered_until_the_flush_period_or_maybe_flush(tmp_path):
    clock = FakeClock()
    path = tmp_path / "buffered.tlog"
    writer = TlogWriter.open(path, clock=clock)
    t_us, frame, _kind, _values = frames_of_a_short_flight(1)[0]
    record_bytes = TIMESTAMP_BYTES + len(frame)
    for _ in range(10):
        writer.write(t_us, frame)
    assert path.stat().st_size == 0 and writer.flushes == 0, (path.stat().st_size, writer.flushes)
    clock.now_s += FLUSH_PERIOD_S * 0.9
    assert not writer.maybe_flush(), "flushed before FLUSH_PERIOD_S had passed"
    assert path.stat().st_size == 0, path.stat().st_size
    clock.now_s += FLUSH_PERIOD_S * 0.2
    writer.write(t_us, frame)                      # the write itself notices the period
    assert path.stat().st_size == 11 * record_bytes, (path.stat().st_size, 11 * record_bytes)
    writer.write(t_us, frame)
    assert writer.maybe_flush(clock.now_s + FLUSH_PERIOD_S), "maybe_flush(now) did not flush"
    assert path.stat().st_size == 12 * record_bytes and writer.flushes == 2, (
        path.stat().st_size, writer.flushes)
    writer.close()
    writer.close()                                 # idempotent
    writer.write(t_us, frame)                      # after close: dropped, no raise
    assert (writer.records, writer.dropped_records, writer.write_errors) == (12, 1, 0), (
        writer.records, writer.dropped_records, writer.write_errors)


def test_a_full_buffer_is_written_before_the_flush_period(tmp_path):
    clock = FakeClock()
    path = tmp_path / "big.tlog"
    writer = TlogWriter.open(path, clock=clock)
    t_us, frame, _kind, _values = frames_of_a_short_flight(1)[0]
    record_bytes = TIMESTAMP_BYTES + len(frame)
    needed = BUFFER_LIMIT_BYTES // record_bytes + 1
    for _ in range(needed):
        writer.write(t_us, frame)
    written = path.stat().st_size
    assert written == needed * record_bytes, (written, needed * record_bytes)
    writer.close()


def test_a_write_error_after_open_is_logged_once_and_counted_never_raised(tmp_path, caplog):
    clock = FakeClock()
    path = tmp_path / "vanishing.tlog"
    writer = TlogWriter.open(path, clock=clock)
    t_us, frame, _kind, _values = frames_of_a_short_flight(1)[0]
    for _ in range(5):
        writer.write(t_us, frame)
    os.close(writer._file.fileno())               # the file descriptor disappears under it
    caplog.set_level(logging.ERROR, logger="autopilot.mavlink.tlog")
    clock.now_s += FLUSH_PERIOD_S
    writer.write(t_us, frame)                     # triggers the flush that fails
    for _ in range(20):
        clock.now_s += FLUSH_PERIOD_S
        writer.write(t_us, frame)
        writer.maybe_flush()
    writer.close()
    writer.close()
    errors = [r for r in caplog.records if r.name == "autopilot.mavlink.tlog"]
    assert writer.write_errors == 1 and len(errors) == 1, (writer.write_errors, caplog.text)
    assert str(path) in errors[0].getMessage(), errors[0].getMessage()
    assert not writer.enabled, "writer still enabled after a failed write"
    assert (writer.records, writer.dropped_records) == (6, 26), (writer.records,
                                                                 writer.dropped_records)


def test_a_full_disk_is_counted_not_raised(tmp_path):
    """/dev/full (Linux) fails every write with ENOSPC."""
    writer = TlogWriter(open("/dev/full", "wb", buffering=0), tmp_path / "full.tlog")
    t_us, frame, _kind, _values = frames_of_a_short_flight(1)[0]
    writer.write(t_us, frame)
    writer.flush()
    writer.write(t_us, frame)
    writer.close()
    assert (writer.write_errors, writer.dropped_records) == (1, 2), (writer.write_errors,
                                                                     writer.dropped_records)


def test_bad_records_are_skipped_and_counted(tmp_path):
    path = tmp_path / "bad.tlog"
    t_us, frame, _kind, _values = frames_of_a_short_flight(1)[0]
    with TlogWriter.open(path) as writer:
        writer.write(-1, frame)
        writer.write(1 << 64, frame)
        writer.write(1.5, frame)
        writer.write(t_us, "not bytes")
        writer.write(t_us, b"")
        writer.write(t_us, frame)
    assert (writer.rejected_records, writer.records) == (5, 1), (writer.rejected_records,
                                                                 writer.records)
    assert path.stat().st_size == TIMESTAMP_BYTES + len(frame), path.stat().st_size


def test_missing_directory_is_a_clear_error(tmp_path):
    path = tmp_path / "no" / "such" / "dir" / "x.tlog"
    with pytest.raises(TlogError, match="does not exist") as info:
        TlogWriter.open(path)
    assert str(path) in str(info.value) and "create it" in str(info.value), str(info.value)


def test_parent_that_is_a_file_or_path_that_exists_is_a_clear_error(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_bytes(b"x")
    with pytest.raises(TlogError, match="not a directory"):
        TlogWriter.open(blocker / "x.tlog")
    with pytest.raises(TlogError, match="exists"):
        TlogWriter.open(blocker)
    assert blocker.read_bytes() == b"x", "an existing file was overwritten"


def test_permission_denied_is_a_clear_error(tmp_path, monkeypatch):
    """EACCES from the kernel (what a read-only directory gives a non-root user; root is never
    refused, so the refusal is injected at the module's open)."""
    import errno

    import autopilot.mavlink.tlog as tlog_module

    def refuse(path, *args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied", str(path))

    monkeypatch.setattr(tlog_module, "open", refuse, raising=False)
    target = tmp_path / "x.tlog"
    with pytest.raises(TlogError, match="(?i)permission denied") as info:
        TlogWriter.open(target)
    assert str(target) in str(info.value), str(info.value)


def test_tlog_path_names_by_instance_link_and_utc_time_and_never_overwrites(tmp_path):
    start_unix_s = 1_767_225_600 + 13 * 3600 + 4 * 60 + 5.9   # 2026-01-01 13:04:05.9 UTC
    first = tlog_path(tmp_path, 2, "gcs", start_unix_s)
    assert first == tmp_path / "autopilot2-gcs-20260101-130405.tlog", first
    first.write_bytes(b"")
    second = tlog_path(tmp_path, 2, "gcs", start_unix_s)
    assert second.name == "autopilot2-gcs-20260101-130405-2.tlog", second
    second.write_bytes(b"")
    assert tlog_path(tmp_path, 2, "gcs", start_unix_s).name.endswith("-3.tlog")
    assert tlog_path(tmp_path, 0, "api/offboard 1", 0.0).name == (
        "autopilot0-api_offboard_1-19700101-000000.tlog")
