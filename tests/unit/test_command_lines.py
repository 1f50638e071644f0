"""The two command lines: `sitl` (fleet.cli, the installed command) has every subcommand,
`python -m sitl` (sitl.cli) the daemon's own and one error line naming the fleet's; sitl and
autopilot import neither the fleet nor each other."""

from __future__ import annotations

import argparse
import ast
from pathlib import Path

import pytest

from fleet import cli as fleet_cli
from sitl import cli as sitl_cli

REPO = Path(__file__).resolve().parents[2]
ALL_COMMANDS = {"run", "airframes", "up", "demo", "monitor", "record", "plot", "bridge", "fault"}


def subcommands(parser) -> set[str]:
    action = next(a for a in parser._actions if a.dest == "command")
    return set(action.choices)


def imported_packages(package: str) -> dict[str, set[str]]:
    """Top-level package of every import in package/**.py, per file."""
    found = {}
    for path in sorted((REPO / package).rglob("*.py")):
        names = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names |= {alias.name.split(".")[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
        found[str(path.relative_to(REPO))] = names
    return found


def test_installed_sitl_has_every_subcommand():
    assert subcommands(fleet_cli.build_parser()) == ALL_COMMANDS


def test_daemon_command_line_has_run_and_airframes_and_names_the_rest():
    own = subcommands(sitl_cli.build_parser())
    assert own == {"run", "airframes"}, own
    assert set(sitl_cli.FLEET_COMMANDS) == ALL_COMMANDS - own, sitl_cli.FLEET_COMMANDS


@pytest.mark.parametrize("command", sitl_cli.FLEET_COMMANDS)
def test_fleet_command_through_the_daemon_is_one_error_line(command, capsys):
    assert sitl_cli.main([command, "--help"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1, (out, err)
    assert f"sitl {command}" in err and f"python -m fleet {command}" in err, err


@pytest.mark.parametrize("package, forbidden", [("sitl", {"fleet", "autopilot"}),
                                                ("autopilot", {"fleet", "sitl"}),
                                                ("contract", {"fleet", "sitl", "autopilot"})])
def test_process_packages_import_no_fleet_nor_each_other(package, forbidden):
    offending = {path: sorted(names & forbidden)
                 for path, names in imported_packages(package).items() if names & forbidden}
    assert not offending, offending


def test_the_command_line_starts_without_loading_the_numba_kernels():
    """Every `sitl` process (up, demo, record, monitor, plot, bridge, --help) parses its arguments
    without importing numba (about 0.4 s of CPU); `sitl run` loads it once it builds the loop."""
    import subprocess
    import sys

    probe = "import sys, fleet.cli, sitl.cli; print(sorted(m for m in ('numba', 'llvmlite') if m in sys.modules))"
    result = subprocess.run([sys.executable, "-c", probe], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]", f"imported by the command line: {result.stdout.strip()}"


@pytest.mark.parametrize("text, message", [
    ("fast", "expected a number, got 'fast'"),
    ("", "expected a number, got ''"),
    (None, "expected a number, got None"),
    ("nan", "expected a finite number, got 'nan'"),
    ("-inf", "expected a finite number, got '-inf'"),
])
def test_finite_number_refuses_with_one_message_every_caller_shares(text, message):
    from contract.cli_support import finite_number, positive_number
    from sitl.faults.spec import FaultSpecError, parse_fault_spec

    with pytest.raises(ValueError) as direct:
        finite_number(text)
    assert str(direct.value) == message, direct.value
    with pytest.raises(argparse.ArgumentTypeError) as typed:
        positive_number(text)
    assert str(typed.value) == message, typed.value
    if isinstance(text, str):
        with pytest.raises(FaultSpecError) as spec:
            parse_fault_spec(f"prop:0:{text}")
        assert str(spec.value) == f"'prop:0:{text}': thrust lost: {message}", spec.value


def test_finite_number_reads_plain_decimals():
    from contract.cli_support import finite_number

    values = [finite_number(t) for t in ("0.3", " 2 ", "1e-3", "-5")]
    assert values == [0.3, 2.0, 0.001, -5.0], values


ROUTER_TOOLS = {     # subcommand -> arguments that make it give up on a missing router at once
    "fault": ["--timeout", "0.3", "gps-jam"],
    "monitor": ["--once", "--wait", "0.3"],
    "bridge": [],                              # STARTUP_OPEN_S made short below
}


@pytest.mark.parametrize("command", sorted(ROUTER_TOOLS))
def test_router_tools_say_the_same_when_no_router_answers(command, capsys, monkeypatch):
    from fleet.commands import bridge
    from fleet.zenoh_router import ROUTER_HINT, free_tcp_endpoint

    monkeypatch.setattr(bridge, "STARTUP_OPEN_S", 0.3)
    monkeypatch.setattr("contract.cli_support.StopRequest.install", lambda self: None)
    endpoint = free_tcp_endpoint()             # nothing listens there
    assert fleet_cli.main([command, "--zenoh-connect", endpoint, *ROUTER_TOOLS[command]]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"sitl {command}: error:" in err and endpoint in err \
        and ROUTER_HINT in err, err


@pytest.mark.parametrize("command", sorted(ROUTER_TOOLS) + ["record"])
def test_router_tools_refuse_an_endpoint_that_is_not_tcp(command, capsys, tmp_path, monkeypatch):
    monkeypatch.setattr("contract.cli_support.StopRequest.install", lambda self: None)
    extra = ["--out", str(tmp_path / "r.jsonl")] if command == "record" else ROUTER_TOOLS[command]
    assert fleet_cli.main([command, "--zenoh-connect", "udp/1.2.3.4:5", *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'udp/1.2.3.4:5' is not of the form tcp/HOST:PORT" in err, err


@pytest.mark.parametrize("command", sorted(ROUTER_TOOLS) + ["record"])
def test_router_tools_join_sitl_ups_router_by_default(command):
    parser = fleet_cli.build_parser()
    action = next(a for a in parser._actions if a.dest == "command").choices[command]
    option = next(a for a in action._actions if "--zenoh-connect" in a.option_strings)
    assert option.default == "tcp/127.0.0.1:7447" and "the Zenoh router to join" in option.help, \
        (option.default, option.help)
