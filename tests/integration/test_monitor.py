"""`sitl monitor` against real Zenoh traffic: a 2-vehicle stack, bad payloads, a router restart."""

import json
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path

from stack_support import fast_stack_config
from fleet.stack import Stack
from fleet.zenoh_router import free_tcp_endpoint, open_router

REPO = Path(__file__).resolve().parents[2]
SPEED = 2.0            # sim s per wall s: truth 50 Hz x 2 = 100 Hz of wall time
RATE_TOLERANCE = 0.15  # relative, of rates measured in the same window
BAD_PERIOD_S = 0.1     # wall s between malformed puts on autopilot/7/status


def put_periodically(session, key: str, payload: bytes, period_s: float, stop: threading.Event) -> threading.Thread:
    def loop() -> None:
        while not stop.is_set():
            try:
                session.put(key, payload)
            except Exception:  # the session may be closing under us (router restart)
                return
            stop.wait(period_s)
    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    return thread


def monitor_argv(endpoint: str, *extra: str) -> list[str]:
    return [sys.executable, "-m", "fleet", "monitor", "--zenoh-connect", endpoint, *extra]


def test_once_json_shows_both_vehicles_rates_and_bad_payloads(tmp_path, port_slot):
    config = fast_stack_config(port_slot, tmp_path, vehicles=2, speed=SPEED)
    with Stack(config, progress=lambda _text: None) as stack:
        stop = threading.Event()
        put_periodically(stack.session, "autopilot/7/status", b'{"armed": tru', BAD_PERIOD_S, stop)
        try:
            done = subprocess.run(monitor_argv(config.zenoh_endpoint, "--once", "--json", "--wait", "3"),
                                  cwd=REPO, capture_output=True, text=True, timeout=30)
        finally:
            stop.set()
    assert done.returncode == 0, f"exit {done.returncode}; stderr {done.stderr}"
    snapshot = json.loads(done.stdout)
    by_instance = {v["instance"]: v for v in snapshot["vehicles"]}
    assert sorted(by_instance) == [0, 1, 7], f"instances {sorted(by_instance)}"
    expected_hz = {"sitl/truth": 50.0 * SPEED, "autopilot/estimate": 50.0 * SPEED,
                   "autopilot/status": 10.0 * SPEED}
    for i in (0, 1):
        vehicle = by_instance[i]
        # the monitor's wall-clock rates follow the vehicle's real pace, which a loaded machine
        # may hold well below --speed (a CI run saw half of it): each rate is judged against this
        # vehicle's own truth rate (their sim-time ratios); the truth rate only from above, where
        # the --speed pacer holds it
        rates = vehicle["rates_hz"]
        truth_hz = rates.get("sitl/truth")
        assert truth_hz is not None and 0 < truth_hz <= (1 + RATE_TOLERANCE) * expected_hz["sitl/truth"], (
            f"vehicle {i} sitl/truth: {truth_hz} Hz, expected above 0 and at most {1 + RATE_TOLERANCE} x "
            f"{expected_hz['sitl/truth']} Hz; {rates}")
        pace = truth_hz / expected_hz["sitl/truth"]
        for source, hz in expected_hz.items():
            rate = rates.get(source)
            assert rate is not None and abs(rate - pace * hz) < RATE_TOLERANCE * pace * hz, (
                f"vehicle {i} {source}: {rate} Hz, expected {pace * hz:.1f} (pace {pace:.2f} x {hz}) "
                f"+- {RATE_TOLERANCE:.0%}; {rates}")
        assert isinstance(vehicle["mode"], str) and vehicle["mode"], f"vehicle {i} mode {vehicle['mode']!r}"
        assert vehicle["armed"] is False and vehicle["stale"] == [] and vehicle["bad"] == {}, vehicle
        assert abs(vehicle["pos_ned_m"][2]) < 0.5 and vehicle["speed_m_s"] < 0.1, vehicle
    bad = by_instance[7]["bad"].get("autopilot/status", 0)
    expected_bad = 3.0 / BAD_PERIOD_S
    assert 0.5 * expected_bad < bad <= 1.2 * expected_bad, f"bad count {bad}, ~{expected_bad:.0f} put"
    assert by_instance[7]["mode"] is None and by_instance[7]["rates_hz"] == {"autopilot/status": 0.0}


class LineReader:
    """stdout lines of a process on a thread, read with a timeout."""

    def __init__(self, proc: subprocess.Popen):
        self.lines: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, args=(proc.stdout,), daemon=True).start()

    def _read(self, stream) -> None:
        for line in stream:
            self.lines.put(line)

    def snapshot_where(self, condition, timeout_s: float) -> dict | None:
        """The first JSON snapshot within timeout_s satisfying condition, else None."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.2)
            except queue.Empty:
                continue
            snapshot = json.loads(line)
            if condition(snapshot):
                return snapshot
        return None


def truth_of(snapshot: dict, instance: int) -> dict | None:
    return next((v for v in snapshot["vehicles"] if v["instance"] == instance), None)


def test_live_monitor_survives_bad_payloads_and_router_restart():
    endpoint = free_tcp_endpoint()
    truth = json.dumps({"pos_ned_m": [1.0, 2.0, -3.0], "vel_ned_m_s": [0.0, 1.0, 0.0], "alt_m": 491.0}).encode()
    router = open_router(endpoint)
    stop = threading.Event()
    put_periodically(router, "sitl/3/truth", truth, 0.05, stop)
    put_periodically(router, "autopilot/7/status", b"[not an object]", 0.1, stop)
    proc = subprocess.Popen(monitor_argv(endpoint, "--json", "--refresh", "0.2"), cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        reader = LineReader(proc)

        def fresh(snapshot):
            vehicle = truth_of(snapshot, 3)
            return vehicle is not None and vehicle["age_s"]["sitl/truth"] < 0.5 and \
                abs(vehicle["rates_hz"]["sitl/truth"] - 20.0) < 3.0
        before = reader.snapshot_where(fresh, 10.0)
        assert before is not None, f"no fresh 20 Hz truth of vehicle 3 within 10 s; alive {proc.poll() is None}"
        bad_before = truth_of(before, 7)["bad"]["autopilot/status"]
        assert bad_before >= 1, truth_of(before, 7)

        stop.set()
        router.close()
        gone = reader.snapshot_where(lambda s: truth_of(s, 3)["stale"] == ["sitl/truth"], 6.0)
        assert gone is not None and proc.poll() is None, f"no stale flag after the router stopped; exit {proc.poll()}"

        router = open_router(endpoint)
        stop = threading.Event()
        put_periodically(router, "sitl/3/truth", truth, 0.05, stop)
        put_periodically(router, "autopilot/7/status", b"{", 0.1, stop)
        back = reader.snapshot_where(
            lambda s: truth_of(s, 3)["age_s"]["sitl/truth"] < 0.5
            and truth_of(s, 7)["bad"]["autopilot/status"] > bad_before, 15.0)
        assert back is not None, f"no fresh data within 15 s of the router restart; exit {proc.poll()}"
        assert proc.poll() is None and truth_of(back, 3)["stale"] == [], truth_of(back, 3)
    finally:
        stop.set()
        proc.terminate()
        try:
            _out, err = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            _out, err = proc.communicate(timeout=5)
        router.close()
    assert proc.returncode == 0, f"monitor exit {proc.returncode} on SIGTERM; stderr {err}"
