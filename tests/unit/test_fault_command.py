"""The fault command lines: `sitl run --fault SPEC` refuses a bad spec with one line and exit 2
before opening anything, and schedules good ones at the loop's first step time; `sitl fault`
checks its specs, asks a simulator's queryable (here the simulator's own ZenohTelemetry, in
process, serving a real FaultInbox) and prints its acknowledgement or one error line."""

from __future__ import annotations

import json
import logging
import socket

import pytest

from contract.cli_support import StopRequest
from contract.rate_limited_log import RateLimitedLog
from fleet import cli as fleet_cli
from fleet.zenoh_router import free_tcp_endpoint
from sitl.faults.inbox import FaultInbox
from sitl.lockstep import START_TIME_US


def one_error_line(capsys, *needles: str) -> str:
    out, err = capsys.readouterr()
    assert err.count("\n") == 1 and all(n in err for n in needles), (out, err)
    return err


@pytest.mark.parametrize("spec, message", [
    ("motor:4", "rotor 4 does not exist: this airframe has rotors 0..3"),
    ("gust:1,2@t=5", "expected N,E,D"),
    ("explode@t=1", "unknown fault 'explode'"),
])
def test_sitl_run_refuses_a_bad_fault_with_one_line(spec, message, capsys, monkeypatch):
    monkeypatch.setattr(StopRequest, "install", lambda self: None)   # keep pytest's own handlers
    status = fleet_cli.main(["run", "--no-zenoh", "--fault", "motor:1@t=3", "--fault", spec])
    assert status == 2
    one_error_line(capsys, "sitl run: error: --fault", message)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_sitl_run_schedules_its_faults_at_the_first_step_time(caplog):
    from sitl.commands.run import build

    caplog.set_level(logging.INFO, logger="sitl.faults")
    args = fleet_cli.build_parser().parse_args(["run", "--no-zenoh", "--hil-port", str(free_udp_port()),
                                                "--fault", "gps-jam@+1", "--fault", "motor:1@t=0"])
    _, link, _, _ = build(args)
    link.close()
    lines = [r.getMessage() for r in caplog.records if "scheduled" in r.getMessage()]
    first_s = START_TIME_US / 1e6          # the loop's first step, 0.004 s
    assert lines == [f"fault gps-jam@+1 scheduled: from sim t={first_s:.6f} s to {first_s + 1:.6f} s",
                     f"fault motor:1@t=0 scheduled: from sim t={first_s:.6f} s"], lines


@pytest.mark.parametrize("argv, message", [
    (["fault"], "give a fault SPEC"),
    (["fault", "motor"], "expected motor:I"),
    (["fault", "motor:1", "prop:1:2"], "0 < F <= 1"),
    (["fault", "--zenoh-connect", "udp/1.2.3.4:5", "motor:1"], "udp/1.2.3.4:5"),
])
def test_sitl_fault_refuses_a_bad_request_before_sending(argv, message, capsys):
    assert fleet_cli.main(argv) == 2
    one_error_line(capsys, "sitl fault: error:", message)


def test_sitl_fault_without_a_router_is_one_error_line(capsys):
    endpoint = free_tcp_endpoint()            # nothing listens there
    assert fleet_cli.main(["fault", "--zenoh-connect", endpoint, "--timeout", "0.3", "gps-jam"]) == 2
    one_error_line(capsys, "sitl fault: error:", endpoint)


@pytest.fixture
def simulator_queryable():
    """Simulator 3's own Zenoh side (sitl/telemetry.py ZenohTelemetry, standalone on a free
    loopback endpoint) serving sitl/3/fault with a real FaultInbox."""
    from sitl.telemetry import ZenohTelemetry

    endpoint = free_tcp_endpoint()
    quiet = logging.getLogger("test.fault_command.simulator")   # the simulator's own log lines
    quiet.setLevel(logging.ERROR)                               # are not the command's output
    inbox = FaultInbox(4, RateLimitedLog(quiet))
    inbox.now_us = 7_004_000
    telemetry = ZenohTelemetry(3, listen_endpoint=endpoint, fault_inbox=inbox)
    assert telemetry.start(), f"the simulator's Zenoh session did not open on {endpoint}"
    yield endpoint, inbox
    telemetry.close()


def test_sitl_fault_prints_what_the_simulator_acknowledged(simulator_queryable, capsys):
    endpoint, inbox = simulator_queryable
    argv = ["fault", "--zenoh-connect", endpoint, "--instance", "3", "--clear", "motor:2@t=30+5", "gps-jam"]
    assert fleet_cli.main(argv) == 0
    out, err = capsys.readouterr()
    lines = out.splitlines()
    assert len(lines) == 3 and err == "", (out, err)
    assert "instance 3 at sim t=7.004 s accepted clear at the next step" in lines[0], lines[0]
    assert "accepted motor:2@t=30+5 from sim t=30.000 s to 35.000 s" in lines[1], lines[1]
    assert "accepted gps-jam from the next step until cleared" in lines[2], lines[2]
    assert [s.text for s in inbox.take()] == ["clear", "motor:2@t=30+5", "gps-jam"]


def test_sitl_fault_reports_a_rejection_as_one_error_line(simulator_queryable, capsys):
    endpoint, inbox = simulator_queryable
    assert fleet_cli.main(["fault", "--zenoh-connect", endpoint, "--instance", "3", "motor:9"]) == 2
    one_error_line(capsys, "instance 3 rejected it", "rotor 9 does not exist")
    assert inbox.rejected == 1 and inbox.take() == ()


def test_sitl_fault_json_prints_the_answer(simulator_queryable, capsys):
    endpoint, _ = simulator_queryable
    assert fleet_cli.main(["fault", "--zenoh-connect", endpoint, "--instance", "3", "--json", "gust:5,0,0@+2"]) == 0
    answer = json.loads(capsys.readouterr().out)
    assert answer["ok"] and answer["spec"] == "gust:5,0,0@+2" and answer["end_usec"] == 9_004_000, answer


def test_sitl_fault_says_when_no_simulator_answers(simulator_queryable, capsys):
    endpoint, _ = simulator_queryable
    assert fleet_cli.main(["fault", "--zenoh-connect", endpoint, "--instance", "4", "--timeout", "0.5",
                           "gps-jam"]) == 2
    one_error_line(capsys, "no simulator answered on sitl/4/fault within 0.5 s")
