"""The lockstep busy-poll window: flag over environment over default, bad values as clear errors,
and what `sitl up` passes its children for the cores it has."""

import argparse

import pytest

from contract import busy_poll
from contract.cli_support import CliError
from fleet.stack import StackConfig, StackError, autopilot_argv, busy_poll_argv, sim_argv


def test_flag_then_environment_then_default():
    assert busy_poll.busy_poll_s(50.0, 150.0, environ={busy_poll.ENV_VAR: "0"}) == pytest.approx(50e-6)
    assert busy_poll.busy_poll_s(None, 150.0, environ={busy_poll.ENV_VAR: "0"}) == 0.0
    assert busy_poll.busy_poll_s(None, 150.0, environ={busy_poll.ENV_VAR: " "}) == pytest.approx(150e-6)
    assert busy_poll.busy_poll_s(None, 200.0, environ={}) == pytest.approx(200e-6)


@pytest.mark.parametrize("text", ["abc", "nan", "inf", "-1", "10001", "1e9", ""])
def test_bad_windows_are_refused_with_the_value(text):
    with pytest.raises(ValueError) as err:
        busy_poll.parse_busy_poll_us(text)
    assert repr(text) in str(err.value) and "0..10000" in str(err.value), str(err.value)


def test_a_bad_environment_value_is_a_cli_error_naming_the_variable(monkeypatch):
    monkeypatch.setenv(busy_poll.ENV_VAR, "fast")
    with pytest.raises(CliError) as err:
        busy_poll.busy_poll_s_for_cli(None, 150.0)
    assert str(err.value) == "MAVSITL_BUSY_POLL_US: expected microseconds 0..10000, got 'fast'"
    assert busy_poll.busy_poll_s_for_cli(20.0, 150.0) == pytest.approx(20e-6)   # the flag wins


def test_the_option_is_absent_unless_given():
    parser = argparse.ArgumentParser()
    busy_poll.add_busy_poll_option(parser, "150")
    assert busy_poll.flag_us(parser.parse_args([])) is None
    assert busy_poll.flag_us(parser.parse_args(["--busy-poll-us", "75"])) == 75.0
    with pytest.raises(SystemExit):
        parser.parse_args(["--busy-poll-us", "-5"])


@pytest.mark.parametrize("vehicles, cores, expected", [(1, 2, None), (2, 2, 0.0), (2, 4, None), (3, 4, 0.0)])
def test_stack_children_block_when_pairs_outnumber_the_cores(vehicles, cores, expected):
    assert busy_poll.stack_children_busy_poll_us(None, vehicles, environ={}, cores=cores) == expected


def test_stack_children_follow_the_flag_or_the_environment():
    assert busy_poll.stack_children_busy_poll_us(80.0, 4, environ={}, cores=2) == 80.0
    assert busy_poll.stack_children_busy_poll_us(None, 4, environ={busy_poll.ENV_VAR: "100"}, cores=2) is None


def test_both_children_of_a_stack_get_the_same_window(tmp_path):
    config = StackConfig(vehicles=1, busy_poll_us=30.0)
    assert busy_poll_argv(config) == ["--busy-poll-us", "30"]
    for argv in (sim_argv(config, 0), autopilot_argv(config, 0, tmp_path, tmp_path)):
        i = argv.index("--busy-poll-us")
        assert argv[i + 1] == "30", argv


@pytest.mark.parametrize("us", [-1.0, float("nan"), 1e6])
def test_a_stack_refuses_a_window_out_of_range(us):
    with pytest.raises(StackError, match="--busy-poll-us"):
        StackConfig(busy_poll_us=us).validate()
