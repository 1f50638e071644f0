"""Armed gating and bit-identical determinism, measured on the HIL link itself."""

import time

from scripted_autopilot import ScriptedAutopilot, throttle_script, wobble_script

HOME_ALT_M = 488.0          # PX4's default SITL home altitude AMSL (sitl.geo.DEFAULT_HOME)
STATE_EVERY_STEP_US = 4000  # HIL_STATE_QUATERNION interval asked for: every sensor step


def fly(sitl_process, port: int, script, sim_us: int, *sim_args: str,
        before_reply=None):
    """(sim, autopilot) after one `sitl run` with the scripted autopilot for sim_us;
    HIL_STATE_QUATERNION every step."""
    sim = sitl_process("--hil-port", str(port), "--speed", "0", "--no-zenoh", *sim_args)
    ap = ScriptedAutopilot(port, script)
    ap.before_reply = before_reply
    try:
        ap.send_heartbeat()
        ap.send_set_message_interval(115, STATE_EVERY_STEP_US)   # 115 = HIL_STATE_QUATERNION
        ap.run_until(sim_us, wall_timeout_s=60.0)
    finally:
        ap.close()
    return sim, ap


def altitude_m(state) -> float:
    return state.alt / 1000.0


def test_unarmed_full_throttle_stays_on_the_ground(sitl_process, free_udp_port):
    _, ap = fly(sitl_process, free_udp_port(), throttle_script(1.0, armed=False), 2_000_000)
    states = ap.messages["HIL_STATE_QUATERNION"]
    assert len(states) >= 400, f"only {len(states)} HIL_STATE_QUATERNION in 2 s at 250 Hz"
    climb = max(altitude_m(s) for s in states) - HOME_ALT_M
    assert climb < 0.06, f"disarmed vehicle rose {climb:.3f} m (rests ~0.055 m up on its skids)"
    assert max(abs(s.vz) for s in states) <= 1, "disarmed vehicle moved vertically (cm/s)"


def test_armed_full_throttle_climbs(sitl_process, free_udp_port):
    _, ap = fly(sitl_process, free_udp_port(), throttle_script(1.0, armed=True), 2_000_000)
    final = ap.messages["HIL_STATE_QUATERNION"][-1]
    climb = altitude_m(final) - HOME_ALT_M
    # iris: 4 x 5.84e-6 x 1100^2 = 28.3 N against 15.1 N weight -> ~8.6 m/s^2 up, minus the
    # motor spin-up and drag; well above 5 m after 2 s
    assert climb > 5.0, f"armed full throttle climbed only {climb:.2f} m in 2 s"
    assert final.vz < -300, f"climb rate {-final.vz / 100:.2f} m/s, expected > 3 m/s up"


def recorded(ap: ScriptedAutopilot) -> dict[str, list[bytes]]:
    return {kind: [bytes(m.get_payload()) for m in ap.messages[kind]]
            for kind in ("HIL_SENSOR", "HIL_GPS", "HIL_STATE_QUATERNION")}


SLOW_REPLY_S = 0.05   # wall: 12 real-time sensor periods, so that even a loaded simulator freewheels
FREEWHEEL_ATTEMPTS = 3   # slow-start flights tried until the simulator did freewheel


def slow_start(ap: ScriptedAutopilot, t_us: int) -> None:
    """Answer the first steps late (far more than a real-time sensor period): the sim freewheels."""
    if t_us <= 40_000:
        time.sleep(SLOW_REPLY_S)


# a fault schedule of every kind (docs/faults.md): sim-time driven, so still bit-identical
FAULTS = ("--fault", "gps-jam@t=1+0.5", "--fault", "gps-spoof:2,0,-1:ramp=1@t=2",
          "--fault", "gust:2,1,0:rise=0.5@t=1+1.5", "--fault", "prop:1:0.1@t=2.5")


def test_same_seed_same_inputs_bit_identical(sitl_process, free_udp_port):
    args = ("--seed", "7", "--wind", "2,-1,0", "--turbulence", "0.8", *FAULTS)
    flights = [fly(sitl_process, free_udp_port(), wobble_script(), 3_000_000, *args)]
    for _ in range(FREEWHEEL_ATTEMPTS):    # a starved simulator may not step at all while we wait
        slow = fly(sitl_process, free_udp_port(), wobble_script(), 3_000_000, *args, before_reply=slow_start)
        entered = slow[0].find_line("first actuator message at sim t=")
        if entered is not None and "t=0.004000 s" not in entered:
            break
    assert entered is not None and "t=0.004000 s" not in entered, \
        f"the slow start did not make the sim freewheel past its first step in {FREEWHEEL_ATTEMPTS} runs: {entered}"
    flights.append(slow)
    runs = [recorded(ap) for _, ap in flights]
    _, other = fly(sitl_process, free_udp_port(), wobble_script(), 3_000_000,
                   "--seed", "8", "--wind", "2,-1,0", "--turbulence", "0.8", *FAULTS)
    other_seed = recorded(other)
    for kind in runs[0]:
        a, b = runs[0][kind], runs[1][kind]
        assert len(a) == len(b) > 0, f"{kind}: {len(a)} vs {len(b)} messages"
        diffs = [i for i, (x, y) in enumerate(zip(a, b)) if x != y]
        assert not diffs, f"{kind}: {len(diffs)} of {len(a)} payloads differ, first at index {diffs[0]}"
    # the comparison can fail: another seed changes the sensor noise and the turbulence
    differ = sum(x != y for x, y in zip(runs[0]["HIL_SENSOR"], other_seed["HIL_SENSOR"]))
    assert differ > 0.9 * len(other_seed["HIL_SENSOR"]), f"seed 8 differs in only {differ} sensors"
    # the schedule acted: no fix during the jam
    no_fix = [m.time_usec for m in flights[0][1].messages["HIL_GPS"] if m.fix_type < 3]
    assert no_fix == [1_000_000 + k * 100_000 for k in range(5)], no_fix
    # and the compared trajectory is a flight, not a vehicle resting on the ground
    states = flights[0][1].messages["HIL_STATE_QUATERNION"]
    climb = max(altitude_m(s) for s in states) - HOME_ALT_M
    max_rate = max(abs(s.rollspeed) + abs(s.pitchspeed) for s in states)
    # (about 0.95 m in 3 s since the rotors' in-plane drag scales with their speed)
    assert climb > 0.5 and max_rate > 0.1, f"wobble flight: climb {climb:.2f} m, rates {max_rate:.3f} rad/s"
