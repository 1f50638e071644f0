"""docs/parameters.md is generated from the parameter table and must be current."""
import subprocess
import sys
from pathlib import Path

from autopilot.params.definitions import all_param_defs
from autopilot.params.markdown import markdown_table
from autopilot.params.store import ParamStore

DOC = Path(__file__).resolve().parents[2] / "docs" / "parameters.md"


def test_parameters_doc_is_current():
    expected = markdown_table(all_param_defs())
    actual = DOC.read_text()
    if actual != expected:
        missing = [line for line in expected.splitlines() if line not in actual.splitlines()]
        stale = [line for line in actual.splitlines() if line not in expected.splitlines()]
        raise AssertionError(
            "docs/parameters.md is out of date; regenerate with "
            "`python -m autopilot.params --markdown > docs/parameters.md`\n"
            f"missing: {missing[:5]}\nstale: {stale[:5]}"
        )


def test_markdown_command_prints_the_table():
    out = subprocess.run([sys.executable, "-m", "autopilot.params", "--markdown"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout == markdown_table(all_param_defs())


def test_whole_project_table_is_valid_and_names_px4_parameters():
    store = ParamStore(all_param_defs())
    for name in ("MIS_TAKEOFF_ALT", "COM_DISARM_LAND", "NAV_DLL_ACT", "COM_DL_LOSS_T",
                 "RTL_RETURN_ALT", "MPC_LAND_SPEED", "SYS_AUTOSTART", "BAT1_CAPACITY", "BAT_LOW_THR"):
        assert name in store, name
    assert store.count == len(set(store.names())) > 50, store.count
