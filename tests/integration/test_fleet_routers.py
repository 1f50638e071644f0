"""A fleet across two linked Zenoh routers: stack A embeds a router; stack B embeds its own,
linked to A's (`sitl up --zenoh-listen B --zenoh-connect A`), with vehicle instance 1 behind it.
A monitor joined to router A sees both vehicles at their full telemetry rates.

The rates are wall-clock Hz, and how fast two stacks at --speed 2 really run depends on what else
the 2 cores are doing (a CI run saw 49 and 56 Hz of truth where 100 were nominal); what the routers
decide is whether every sample gets through. So each vehicle's rates are checked against its own
pace: truth (50 Hz of sim time, put only while a subscriber matches) and status (10 Hz, always put)
keep their 5:1 ratio through the routers, for the vehicle behind router B as for the one on A."""

import json
import subprocess
import sys
from pathlib import Path

from fleet.stack import Stack
from fleet.zenoh_router import free_tcp_endpoint
from stack_support import fast_stack_config

REPO = Path(__file__).resolve().parents[2]
SPEED = 2.0            # sim s per wall s: the start-up (GPS checks) takes half as long
RATE_TOLERANCE = 0.2    # relative, of one rate against another measured in the same window
TRUTH_HZ, STATUS_HZ = 50.0, 10.0   # per sim s (sitl/{i}/truth, autopilot/{i}/status)


def test_monitor_on_one_router_sees_the_vehicle_behind_the_other(tmp_path, port_slots):
    a_config = fast_stack_config(port_slots(), tmp_path / "a", speed=SPEED)
    b_config = fast_stack_config(port_slots(), tmp_path / "b", speed=SPEED, first_instance=1,
                                 zenoh_listen=free_tcp_endpoint(), zenoh_connect=a_config.zenoh_endpoint)
    assert b_config.embeds_router and b_config.zenoh_endpoint != a_config.zenoh_endpoint
    with Stack(a_config, progress=print), Stack(b_config, progress=print) as b_stack:
        print(b_stack.ready_line())
        done = subprocess.run([sys.executable, "-m", "fleet", "monitor", "--zenoh-connect", a_config.zenoh_endpoint,
                               "--once", "--json", "--wait", "3"], cwd=REPO, capture_output=True, text=True,
                              timeout=60)
    assert done.returncode == 0, f"monitor exit {done.returncode}: {done.stderr}"
    by_instance = {v["instance"]: v for v in json.loads(done.stdout)["vehicles"]}
    assert sorted(by_instance) == [0, 1], f"monitor on router A saw instances {sorted(by_instance)}"
    rates = {i: (v["rates_hz"].get("sitl/truth"), v["rates_hz"].get("autopilot/status"))
             for i, v in by_instance.items()}
    print(f"wall Hz (truth, status) by instance: {rates}")
    for i, (truth_hz, status_hz) in rates.items():
        assert truth_hz is not None and status_hz is not None and status_hz > 0, f"vehicle {i}: {rates}"
        ratio = truth_hz / status_hz
        assert abs(ratio - TRUTH_HZ / STATUS_HZ) < RATE_TOLERANCE * TRUTH_HZ / STATUS_HZ, (
            f"vehicle {i}: truth/status {ratio:.2f}, expected {TRUTH_HZ / STATUS_HZ:.0f} +- {RATE_TOLERANCE:.0%}: {rates}")
    for i, vehicle in by_instance.items():
        assert vehicle["mode"], f"vehicle {i}: no mode {vehicle}"
