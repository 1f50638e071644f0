"""`sitl record` across a router restart, with malformed payloads on a recorded key.

A router opened here on a free loopback endpoint; a publisher session joins it as the stack's
publishers do (a Zenoh peer connecting to the router) and puts JSON with seq numbers on
autopilot/0/status and garbage on autopilot/0/estimate. `python -m fleet record` runs as a
subprocess; the router is closed, left down, reopened on the same endpoint, closed again, and
the recorder stopped with SIGINT. Checks: exit 0, one file with samples from before and after
the restart, every malformed payload counted by kind, the reconnect on stdout, in the summary
and in the file.
"""

import json
import queue
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from contract.zenoh_session import LOOPBACK_ANY_PORT, close_session, session_config
from fleet.recording.reader import read_recording
from fleet.recording.writer import LINK_KEY, MAX_PAYLOAD_BYTES, SUMMARY_KEY
from fleet.zenoh_router import free_tcp_endpoint, open_router

REPO = Path(__file__).resolve().parents[2]
STATUS_KEY, GARBAGE_KEY = "autopilot/0/status", "autopilot/0/estimate"
STATUS_PERIOD_S = 0.02     # wall s between status puts: 50 Hz
GARBAGE_PERIOD_S = 0.1     # wall s between garbage puts, cycling through GARBAGE
PHASE_S = 3.0              # wall s of publishing with the router up, before and after the restart
ROUTER_DOWN_S = 3.0        # wall s the router stays closed
LINE_WAIT_S = 20.0         # wall s to wait for a line of the recorder (loaded 2-core machine)
MIN_SHARE = 0.4            # of the status puts of a phase that must be on file (start-up, load)
# (payload, what the recording's summary calls it)
GARBAGE = [
    (b"\xff\xfe\x00 not utf-8", "as_text"),
    (b'{"armed": tru', "as_text"),
    (b"[1, 2, 3]", "not_object"),
    (b"[" * 5000 + b"]" * 5000, "as_text"),          # deeper than json's recursion limit
    (b"[" * 200 + b"]" * 200, "as_text"),            # parses, but deeper than the writer keeps
    (b"x" * (MAX_PAYLOAD_BYTES + 1), "oversize"),
]


class Publisher:
    """A peer session of the router putting status (seq 0, 1, 2 ...) and garbage on threads."""

    def __init__(self, endpoint: str):
        import zenoh

        self.session = zenoh.open(session_config("peer", listen=[LOOPBACK_ANY_PORT],
                                                 connect=[endpoint]))
        self.seq = 0
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._status, daemon=True),
                         threading.Thread(target=self._garbage, daemon=True)]
        for thread in self._threads:
            thread.start()

    def _status(self) -> None:
        while not self._stop.wait(STATUS_PERIOD_S):
            self.session.put(STATUS_KEY, json.dumps({"seq": self.seq, "armed": False}))
            self.seq += 1

    def _garbage(self) -> None:
        index = 0
        while not self._stop.wait(GARBAGE_PERIOD_S):
            self.session.put(GARBAGE_KEY, GARBAGE[index % len(GARBAGE)][0])
            index += 1

    def wait_for_router(self, timeout_s: float) -> bool:
        """True once the session is connected to a router again (zenoh retries on its own)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if list(self.session.info.routers_zid()):
                return True
            time.sleep(0.05)
        return False

    def close(self) -> None:
        self._stop.set()
        for thread in self._threads:
            thread.join(timeout=5)
        close_session(self.session)


class LineWatch:
    """stdout lines of a process, read on a thread; wait_for(pattern) within a timeout."""

    def __init__(self, proc: subprocess.Popen):
        self.seen: list[str] = []
        self._lines: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, args=(proc.stdout,), daemon=True).start()

    def _read(self, stream) -> None:
        for line in stream:
            self._lines.put(line.rstrip("\n"))
        self._lines.put(None)

    def wait_for(self, pattern: str, timeout_s: float = LINE_WAIT_S) -> str | None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                line = self._lines.get(timeout=0.2)
            except queue.Empty:
                continue
            if line is None:
                return None
            self.seen.append(line)
            if re.search(pattern, line):
                return line
        return None

    def rest(self, timeout_s: float = LINE_WAIT_S) -> list[str]:
        """Every further line until the process closes its stdout."""
        self.wait_for(r"(?!)", timeout_s)
        return self.seen


def status_seqs(recording) -> list[int]:
    return [p["seq"] for p in recording.payloads(STATUS_KEY)]


@pytest.mark.timeout(180)
def test_recorder_survives_router_restart_and_counts_malformed_payloads(tmp_path):
    endpoint = free_tcp_endpoint()
    out = tmp_path / "rec.jsonl"
    router = open_router(endpoint)
    publisher = Publisher(endpoint)
    recorder = subprocess.Popen([sys.executable, "-m", "fleet", "record", "--out", str(out),
                                 "--zenoh-connect", endpoint], cwd=REPO, text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    watch = LineWatch(recorder)
    try:
        assert watch.wait_for(r"recording .* to "), f"no start line: {watch.seen}; {recorder.poll()}"
        time.sleep(PHASE_S)
        close_session(router)
        seq_at_close = publisher.seq
        lost = watch.wait_for(r"link to the router .* lost")
        assert lost and recorder.poll() is None, f"no link-lost line: {watch.seen}"
        time.sleep(ROUTER_DOWN_S)
        seq_at_reopen = publisher.seq
        router = open_router(endpoint)
        back = watch.wait_for(r"link to the router .* back")
        assert back and "(reconnect 1)" in back, f"no link-back line: {watch.seen}"
        assert publisher.wait_for_router(LINE_WAIT_S), "the publisher did not rejoin the router"
        seq_at_rejoin = publisher.seq
        time.sleep(PHASE_S)
        close_session(router)       # gone again when the recorder stops: it must still exit 0
        router = None
        assert watch.wait_for(r"link to the router .* lost"), f"no second link-lost: {watch.seen}"
    finally:
        publisher.close()
        if recorder.poll() is None:
            recorder.send_signal(signal.SIGINT)
        try:
            lines = watch.rest()
            recorder.wait(timeout=LINE_WAIT_S)
        except subprocess.TimeoutExpired:
            recorder.kill()
            recorder.wait(timeout=5)
            lines = watch.seen
        close_session(router)
    stdout = "\n".join(lines)
    stderr = recorder.stderr.read()
    assert recorder.returncode == 0, f"exit {recorder.returncode}; stdout {stdout}; stderr {stderr}"
    summary = next((l for l in lines if "SIGINT received" in l), None)
    assert summary and "reconnects 1" in summary, f"summary: {summary!r}\n{stdout}"

    recording = read_recording(out)
    assert not recording.truncated_last_line
    seqs = status_seqs(recording)
    before = [s for s in seqs if s < seq_at_close]
    after = [s for s in seqs if s >= seq_at_rejoin]
    phase_puts = PHASE_S / STATUS_PERIOD_S
    assert len(before) >= MIN_SHARE * phase_puts and len(after) >= MIN_SHARE * phase_puts, (
        f"{len(before)} status samples before the restart (seq < {seq_at_close}), {len(after)} after "
        f"(seq >= {seq_at_rejoin}), expected >= {MIN_SHARE * phase_puts:.0f} each; {len(seqs)} on file")
    assert seqs == sorted(seqs), "status samples out of order"

    last = recording.samples[-1]
    assert last["key"] == SUMMARY_KEY, f"last line {last}"
    closing = last["payload"]
    assert closing["reconnects"] == 1 and closing["stopped_by"] == "SIGINT received", closing
    links = [s["payload"] for s in recording.samples if s["key"] == LINK_KEY]
    states = [(p["state"], p["reconnects"]) for p in links]
    assert states == [("lost", 0), ("back", 1), ("lost", 1)], f"link lines {links}"
    down_s = links[1]["down_s"]
    assert ROUTER_DOWN_S * 0.9 <= down_s <= ROUTER_DOWN_S + LINE_WAIT_S, f"down {down_s} s"

    status_counts = closing["keys"][STATUS_KEY]
    gap = (max(seqs) - min(seqs) + 1) - len(seqs)
    assert status_counts["samples"] == len(seqs) and status_counts["dropped"] == gap, (
        f"summary {status_counts}; file {len(seqs)} samples, seq gap {gap}")
    assert gap >= 0.5 * (seq_at_reopen - seq_at_close), (
        f"seq gap {gap}, {seq_at_reopen - seq_at_close} puts while the router was down")
    recorded = set(seqs)
    missed_after_rejoin = sum(1 for s in range(seq_at_rejoin, max(seqs) + 1) if s not in recorded)
    assert missed_after_rejoin <= 0.1 * len(after), (
        f"{missed_after_rejoin} status samples missed after the publisher rejoined "
        f"(seq {seq_at_rejoin}..{max(seqs)}), {len(after)} recorded")

    garbage = recording.payloads(GARBAGE_KEY)
    expected_kinds: dict[str, int] = {}
    for _payload, kind in GARBAGE:
        expected_kinds[kind] = expected_kinds.get(kind, 0) + 1
    counted = closing["keys"][GARBAGE_KEY]["malformed"]
    assert sum(counted.values()) == len(garbage) == closing["keys"][GARBAGE_KEY]["samples"], (
        f"malformed {counted}, {len(garbage)} garbage lines on file")
    cycles = len(garbage) / len(GARBAGE)
    for kind, per_cycle in expected_kinds.items():
        assert counted.get(kind, 0) >= per_cycle * (cycles - 1), (
            f"{kind}: {counted.get(kind, 0)} counted, ~{per_cycle * cycles:.0f} expected; {counted}")
    assert cycles >= 2 * PHASE_S / (GARBAGE_PERIOD_S * len(GARBAGE)) * MIN_SHARE, (
        f"{len(garbage)} garbage samples recorded")
    printed = next((l for l in lines if l.strip().startswith(GARBAGE_KEY)), "")
    assert f"oversize {counted['oversize']}" in printed, f"per-key line {printed!r}"
    oversize = [s for s in recording.samples if s.get("oversize_bytes")]
    assert oversize and all(s["oversize_bytes"] == MAX_PAYLOAD_BYTES + 1 for s in oversize), oversize[:2]
