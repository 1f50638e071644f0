"""Faults in a real `sitl run`: one scheduled on its command line, two sent at run time with the
`sitl fault` command over a Zenoh router, one bad payload; judged on the HIL messages the
scripted autopilot receives and on the ground truth and status the simulator publishes."""

from __future__ import annotations

import json
import subprocess
import sys
import threading

from child_process import REPO_ROOT
from contract.sitl_keys import fault_key, instance_prefix, reset_key
from fleet.zenoh_router import free_tcp_endpoint, open_router
from scripted_autopilot import ScriptedAutopilot, throttle_script
from zenoh_waits import wait_for_remote_subscriber, wait_until

INSTANCE = 7
S = 1_000_000
CLI_TIMEOUT_S = 60.0        # wall: the command's start-up (imports) and its answers
FAULTS_AT_US = 1_000_000    # the autopilot holds this step's reply while the command runs


class Samples:
    """Every JSON sample under sitl/{INSTANCE}/**, by key suffix."""

    def __init__(self):
        self.lock = threading.Lock()
        self.by_key: dict[str, list[dict]] = {}

    def __call__(self, sample) -> None:
        suffix = str(sample.key_expr).rsplit("/", 1)[1]
        with self.lock:
            self.by_key.setdefault(suffix, []).append(json.loads(sample.payload.to_bytes()))

    def of(self, suffix: str) -> list[dict]:
        with self.lock:
            return list(self.by_key.get(suffix, ()))


def test_faults_scheduled_and_sent_with_sitl_fault_show_in_the_hil_messages(sitl_process, free_udp_port):
    endpoint = free_tcp_endpoint()
    router = open_router(endpoint)
    samples = Samples()
    subscriber = router.declare_subscriber(f"{instance_prefix(INSTANCE)}/**", samples)
    port = free_udp_port()
    ap = None
    try:
        sim = sitl_process("--hil-port", str(port), "--speed", "0", "--instance", str(INSTANCE),
                           "--zenoh-connect", endpoint, "--seed", "3",
                           "--fault", "gust:4,0,0@t=0.5+0.5")
        wait_for_remote_subscriber(router, reset_key(INSTANCE))
        ap = ScriptedAutopilot(port, throttle_script(0.75, armed=True, start_us=200_000))
        ap.run_until(FAULTS_AT_US, wall_timeout_s=30.0)
        bad = [json.loads(r.ok.payload.to_bytes()) for r in
               router.get(fault_key(INSTANCE), payload=b"\xffmotor:1", timeout=5.0) if r.ok is not None]
        done = subprocess.run(
            [sys.executable, "-m", "fleet", "fault", "--zenoh-connect", endpoint, "--instance",
             str(INSTANCE), "gps-jam@+1", "motor:1"],
            cwd=REPO_ROOT, stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=CLI_TIMEOUT_S)
        ap.run_until(3 * S, wall_timeout_s=30.0)
        wait_until(lambda: any(t["time_usec"] > 2_900_000 for t in samples.of("truth")), 5.0,
                   "the truth samples up to 3 s")
    finally:
        if ap is not None:
            ap.close()
        subscriber.undeclare()
        router.close()

    assert len(bad) == 1 and not bad[0]["ok"] and "not UTF-8" in bad[0]["error"], bad
    assert done.returncode == 0 and done.stderr == "", (done.returncode, done.stdout, done.stderr)
    acks = done.stdout.splitlines()
    assert len(acks) == 2, acks
    assert f"instance {INSTANCE} at sim t=1.000 s accepted gps-jam@+1 from the next step to 2.000 s" \
        in acks[0], acks[0]
    assert "accepted motor:1 from the next step until cleared" in acks[1], acks[1]
    assert sim.find_line(r"fault gps-jam@\+1 started at sim t=1.004000 s"), sim.text(last=20)

    # the jam: no fix from the step after the command to 1 s later, a fix before and after
    gps = ap.messages["HIL_GPS"]
    fix = {m.time_usec: (m.fix_type, m.satellites_visible) for m in gps}
    jammed = sorted(t for t, (kind, sats) in fix.items() if kind == 1 and sats == 0)
    print(f"{len(gps)} HIL_GPS; no fix at {[t / S for t in jammed]} s")
    assert jammed == [1_100_000 + k * 100_000 for k in range(10)], jammed
    assert all(fix[t] == (3, 10) for t in fix if t not in jammed), fix

    truth = samples.of("truth")
    rotor_1 = {t["time_usec"]: t["rotor_rad_s"][1] for t in truth}
    wind_n = {t["time_usec"]: t["wind_ned_m_s"][0] for t in truth}
    assert rotor_1[984_000] > 700.0 and rotor_1[1_304_000] < 1.0, (rotor_1[984_000], rotor_1[1_304_000])
    # a truth sample at t shows the wind of the step before it: the gust of 0.5 .. 1 s at 0.504 .. 1 s
    window = {t: w for t, w in wind_n.items() if 400_000 <= t <= 1_100_000}
    assert all(wind_n[t] == 4.0 for t in wind_n if 504_000 <= t <= 1_000_000), window
    assert all(wind_n[t] == 0.0 for t in wind_n if t < 504_000 or t > 1_000_000), window

    status = {s["time_usec"]: s for s in samples.of("status")}
    late = status[2_004_000]
    assert late["fault_requests"] == {"accepted": 2, "rejected": 1}, late["fault_requests"]
    assert [(f["spec"], f["state"]) for f in late["faults"]] == [("motor:1", "active")], late["faults"]
    assert sim.find_line("fault request rejected at sim t=1.000000 s"), sim.text(last=20)
