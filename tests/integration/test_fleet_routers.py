"""A fleet across two linked Zenoh routers: stack A embeds a router; stack B embeds its own,
linked to A's (`sitl up --zenoh-listen B --zenoh-connect A`), with vehicle instance 1 behind it.
A monitor joined to router A sees both vehicles at their full telemetry rates."""

import json
import subprocess
import sys
from pathlib import Path

from fleet.stack import Stack
from fleet.zenoh_router import free_tcp_endpoint
from stack_support import fast_stack_config

REPO = Path(__file__).resolve().parents[2]
SPEED = 2.0            # sim s per wall s: the start-up (GPS checks) takes half as long
RATE_TOLERANCE = 0.2    # relative: two stacks on a loaded 2-core machine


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
    for i, vehicle in by_instance.items():
        for source, hz in {"sitl/truth": 50.0 * SPEED, "autopilot/status": 10.0 * SPEED}.items():
            rate = vehicle["rates_hz"].get(source)
            assert rate is not None and abs(rate - hz) < RATE_TOLERANCE * hz, (
                f"vehicle {i} {source} through router A: {rate} Hz, expected {hz} +- {RATE_TOLERANCE:.0%}")
        assert vehicle["mode"], f"vehicle {i}: no mode {vehicle}"
