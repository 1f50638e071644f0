"""Recording file: writer/reader round trip, truncated last line, seq gap accounting, errors."""

import json

import pytest

from fleet.recording.reader import RecordingError, read_recording
from fleet.recording.sequence import SequenceTracker
from fleet.recording.writer import RecordingWriter


def truth_bytes(seq: int, t_us: int) -> bytes:
    return json.dumps({"seq": seq, "time_usec": t_us, "pos_ned_m": [0.0, 0.0, -0.1],
                       "q_wxyz": [1.0, 0.0, 0.0, 0.0], "lat_deg": float("nan")}).encode()


def test_round_trip_keeps_keys_times_and_payloads(tmp_path):
    path = tmp_path / "rec.jsonl"
    with RecordingWriter(path, ["sitl/**"]) as writer:
        for seq in range(10):
            writer.write("sitl/0/truth", 1000.0 + seq * 0.02, truth_bytes(seq, seq * 20_000))
        writer.write("sitl/0/status", 1000.5, b'{"phase":"lockstep"}')
    recording = read_recording(path)
    assert recording.header["keys"] == ["sitl/**"], recording.header
    assert not recording.truncated_last_line
    truths = recording.payloads("sitl/0/truth")
    assert [p["seq"] for p in truths] == list(range(10)), truths
    assert truths[3]["time_usec"] == 60_000, truths[3]
    assert recording.samples[5]["recv_wall_s"] == pytest.approx(1000.1, abs=1e-9)
    assert recording.payloads("sitl/0/status") == [{"phase": "lockstep"}]
    assert recording.keys() == ["sitl/0/status", "sitl/0/truth"]


def test_non_json_payload_is_kept_as_text_and_counted(tmp_path):
    path = tmp_path / "rec.jsonl"
    with RecordingWriter(path, ["x/**"]) as writer:
        writer.write("x/a", 1.0, b"not json \xff")
    assert writer.undecodable == 1, writer.undecodable
    assert read_recording(path).payloads("x/a") == ["not json \ufffd"]


def test_truncated_last_line_is_tolerated_and_reported(tmp_path):
    path = tmp_path / "rec.jsonl"
    with RecordingWriter(path, ["sitl/**"]) as writer:
        for seq in range(5):
            writer.write("sitl/0/truth", float(seq), truth_bytes(seq, seq))
    whole = path.read_bytes()
    path.write_bytes(whole[:-25])           # the last line cut in the middle, as a crash would
    recording = read_recording(path)
    assert recording.truncated_last_line
    assert len(recording.samples) == 4, len(recording.samples)


def test_corrupt_line_before_the_end_is_an_error_naming_the_line(tmp_path):
    path = tmp_path / "rec.jsonl"
    with RecordingWriter(path, ["sitl/**"]) as writer:
        writer.write("sitl/0/truth", 1.0, truth_bytes(0, 0))
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0], "{broken", lines[1]]) + "\n")
    with pytest.raises(RecordingError, match="line 2"):
        read_recording(path)


@pytest.mark.parametrize("content, message", [
    (None, "no such file"), (b"", "is empty"), (b"\n \n", "is empty"),
    (b'{"key":"a"}\n', "not a recording"), (b"hello world\n", "not a recording"),
    (b"\x89PNG\r\n\x1a\n", "not a recording"),
])
def test_missing_empty_or_foreign_file_is_a_clear_error(tmp_path, content, message):
    path = tmp_path / "file"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(RecordingError, match=message):
        read_recording(path)


def test_seq_gaps_count_dropped_samples_and_restarts():
    tracker = SequenceTracker()
    for seq in [0, 1, 2, 5, 6, 10, 0, 1]:   # gaps of 2 and 3, then the publisher restarts
        tracker.add("sitl/0/truth", seq)
    for _ in range(3):
        tracker.add("sitl/0/status", None)  # no seq: counted, no gap accounting
    truth = tracker.keys["sitl/0/truth"]
    assert (truth.samples, truth.dropped, truth.seq_restarts) == (8, 5, 1), truth
    status = tracker.keys["sitl/0/status"]
    assert (status.samples, status.with_seq, status.dropped) == (3, 0, 0), status
    assert tracker.total_dropped == 5 and tracker.total_samples == 11
    lines = tracker.summary_lines(elapsed_s=2.0)
    assert "no seq" in lines[0] and "1.5 Hz" in lines[0], lines
    assert "dropped 5, seq restarts 1" in lines[1] and "4.0 Hz" in lines[1], lines


def test_writer_counts_gaps_like_the_reader(tmp_path):
    path = tmp_path / "rec.jsonl"
    with RecordingWriter(path, ["sitl/**"]) as writer:
        for seq in [3, 4, 7, 8, 9, 12]:
            writer.write("sitl/0/truth", float(seq), truth_bytes(seq, seq))
    written = writer.sequences.keys["sitl/0/truth"]
    reread = read_recording(path).sequences().keys["sitl/0/truth"]
    assert written.dropped == reread.dropped == 4, (written, reread)


def test_samples_reach_the_disk_within_the_flush_interval_before_close(tmp_path):
    import time

    from fleet.recording.writer import FLUSH_INTERVAL_S

    path = tmp_path / "rec.jsonl"
    writer = RecordingWriter(path, ["sitl/**"])
    try:
        writer.write("sitl/0/truth", 1.0, truth_bytes(0, 0))
        time.sleep(FLUSH_INTERVAL_S + 0.05)
        writer.write("sitl/0/truth", 2.0, truth_bytes(1, 20_000))   # triggers the due flush
        on_disk = read_recording(path)                              # file still open
        assert len(on_disk.samples) == 2 and not on_disk.truncated_last_line, on_disk.samples
    finally:
        writer.close()
    assert FLUSH_INTERVAL_S <= 1.0, FLUSH_INTERVAL_S
