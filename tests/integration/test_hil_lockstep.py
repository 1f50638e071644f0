"""Lockstep over loopback UDP: one sensor period per reply, pause on silence, resume, takeover."""

import time

from scripted_autopilot import ScriptedAutopilot
from sitl.lockstep import MAX_PACE_LAG_S

SENSOR_PERIOD_US = 4000
PAUSE_AFTER_S = 1.0         # wall seconds of silence before the sim declares a pause
RESEND_PERIOD_S = 0.5       # wall seconds between re-sends of the pending HIL_SENSOR
PACED_SIM_S = 2.0           # sim seconds timed at --speed 4


def start(sitl_process, port: int):
    sim = sitl_process("--hil-port", str(port), "--speed", "0", "--no-zenoh")
    return sim, ScriptedAutopilot(port)


def test_each_reply_advances_exactly_one_sensor_period(sitl_process, free_udp_port):
    sim, ap = start(sitl_process, free_udp_port())
    try:
        pending = ap.run_until(400_000, wall_timeout_s=30.0)
        for _ in range(5):
            quiet = ap.listen(0.2, reply=False)       # no reply: the sim must not step
            sensors = [m for m in quiet if m.get_type() == "HIL_SENSOR"]
            assert sensors == [], (f"sim sent {len(sensors)} HIL_SENSOR without a reply, times "
                                   f"{[m.time_usec for m in sensors]} after {pending}")
            ap.reply_pending()
            nxt = ap.wait_for("HIL_SENSOR", wall_timeout_s=5.0, reply=False)
            assert nxt.time_usec == pending + SENSOR_PERIOD_US, \
                f"reply to {pending} us gave HIL_SENSOR at {nxt.time_usec} us"
            pending = nxt.time_usec
    finally:
        ap.close()


def test_silent_autopilot_pauses_and_resumes(sitl_process, free_udp_port):
    sim, ap = start(sitl_process, free_udp_port())
    try:
        pending = ap.run_until(1_000_000, wall_timeout_s=30.0)
        t0 = time.monotonic()
        silent = ap.listen(1.5, reply=False)            # stop replying for 1.5 s wall
        resent = [m for m in silent if m.get_type() == "HIL_SENSOR"]
        assert resent, "no HIL_SENSOR re-sent during 1.5 s of silence"
        assert {m.time_usec for m in resent} == {pending}, \
            f"sim time moved while paused: {[m.time_usec for m in resent]} after {pending}"
        assert len(resent) <= 1 + (1.5 - PAUSE_AFTER_S) / RESEND_PERIOD_S + 1, \
            f"{len(resent)} re-sends in 1.5 s, expected about one per {RESEND_PERIOD_S} s after the pause"
        line = sim.wait_for_line("simulation paused", timeout_s=1.0)
        assert f"sim t={pending / 1e6:.6f} s" in line and "autopilot silent for" in line, line
        seen = len(ap.messages["HIL_SENSOR"])
        ap.run_until(pending + 1_000_000, wall_timeout_s=30.0)   # reply again
        sim.wait_for_line("simulation resumed", timeout_s=2.0)
        # a re-send still in flight when replying resumed is the pending step again: skip it
        after = [m.time_usec for m in ap.messages["HIL_SENSOR"][seen:] if m.time_usec != pending]
        steps = {b - a for a, b in zip(after, after[1:])}
        assert after[0] == pending + SENSOR_PERIOD_US and steps == {SENSOR_PERIOD_US}, \
            f"after resuming: first {after[0]} (pending {pending}), steps {steps}"
        assert time.monotonic() - t0 >= 1.5
    finally:
        ap.close()
    sim.stop()
    assert sim.summary_counters()["pause"] == 1, sim.find_line("sitl stopped")


def test_restarted_autopilot_on_a_new_port_takes_over(sitl_process, free_udp_port):
    port = free_udp_port()
    sim, first = start(sitl_process, port)
    try:
        pending = first.run_until(600_000, wall_timeout_s=30.0)
        mark = sim.line_count
    finally:
        first.close()                                   # the autopilot process "dies"
    sim.wait_for_line(r"simulation paused", timeout_s=10.0, after=mark)   # the sim pauses
    second = ScriptedAutopilot(port)                     # a new process: a new source port
    try:
        second.send_heartbeat()
        msg = second.wait_for("HIL_SENSOR", wall_timeout_s=5.0, reply=False, heartbeat=False)
        assert msg.time_usec == pending, f"new autopilot got {msg.time_usec}, pending was {pending}"
        last = second.run_until(pending + 400_000, wall_timeout_s=30.0)
        assert last == pending + 400_000
    finally:
        second.close()
    sim.wait_for_line("takes over the HIL link", timeout_s=1.0)
    sim.stop()
    counters = sim.summary_counters()
    assert counters["peer_takeover"] == 1 and counters["pause"] == 1, counters


def test_speed_factor_paces_lockstep(sitl_process, free_udp_port):
    port = free_udp_port()
    sitl_process("--hil-port", str(port), "--speed", "4", "--no-zenoh")
    ap = ScriptedAutopilot(port)
    try:
        start_us = ap.run_until(200_000, wall_timeout_s=30.0)
        t0 = time.monotonic()
        ap.run_until(start_us + int(PACED_SIM_S * 1e6), wall_timeout_s=30.0)
        wall_s = time.monotonic() - t0
    finally:
        ap.close()
    # 2 s of sim time at 4x real time: 0.5 s of wall time. Earlier only by the lag the pacer may
    # make up (a sim behind its schedule by up to MAX_PACE_LAG_S races to catch up, beyond that it
    # re-anchors), later only by the machine's load, and well short of the 2 s of real time
    ideal_s = PACED_SIM_S / 4
    assert ideal_s - MAX_PACE_LAG_S <= wall_s <= 3 * ideal_s, (
        f"{PACED_SIM_S:g} sim s at --speed 4 took {wall_s:.3f} s of wall time (ideal {ideal_s:.3f} s, "
        f"catch-up allowance {MAX_PACE_LAG_S} s)")


def test_no_lockstep_runs_free_with_the_latest_actuators(sitl_process, free_udp_port):
    port = free_udp_port()
    sim = sitl_process("--hil-port", str(port), "--speed", "2", "--no-zenoh", "--no-lockstep")
    ap = ScriptedAutopilot(port, lockstep_flag=False)
    try:
        ap.send_heartbeat()
        got = ap.listen(1.0, reply=False)                  # never replying: it must not wait
        ap.send_actuators(0, [1.0] * 4 + [0.0] * 12, armed=True)   # once: held from then on
        ap.listen(1.0, reply=False)
    finally:
        ap.close()
    sensors = [m.time_usec for m in got if m.get_type() == "HIL_SENSOR"]
    steps = {b - a for a, b in zip(sensors, sensors[1:])}
    # --speed 2: 500 sensor steps per wall second (fewer only on a loaded machine; a lockstep
    # sim would send one and wait, an unthrottled one thousands)
    assert 300 <= len(sensors) <= 520 and steps == {SENSOR_PERIOD_US}, \
        f"{len(sensors)} HIL_SENSOR in 1 s wall at 2x, steps {steps}"
    states = ap.messages["HIL_STATE_QUATERNION"]
    climb_m = (states[-1].alt - states[0].alt) / 1000.0
    assert climb_m > 2.0, f"one armed full-throttle message, then {climb_m:.2f} m climbed in ~2 sim s"
    sim.wait_for_line("first actuator message at sim t=.*free running", timeout_s=1.0)
    assert sim.find_line("simulation paused") is None, sim.text()
