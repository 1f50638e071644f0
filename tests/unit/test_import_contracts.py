"""Who may import whom: the import-linter contracts of pyproject.toml ([tool.importlinter]) hold
for the whole tree, and importing the physics daemon loads nothing of the flight stack (nor the
other way round), dynamic imports included."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def test_the_import_contracts_hold():
    # in a child: import-linter configures logging (disabling the loggers that exist), which
    # would silence the loggers of the tests that run after this one in the same process
    lint = ("import sys; from importlinter.cli import lint_imports; "
            "sys.exit(lint_imports(config_filename='pyproject.toml', no_cache=True))")
    done = subprocess.run([sys.executable, "-c", lint], cwd=REPO, capture_output=True, text=True, timeout=300)
    report = done.stdout + done.stderr
    assert done.returncode == 0, f"import contracts broken (lint-imports exit {done.returncode}):\n{report}"
    assert "0 broken" in report, report


@pytest.mark.parametrize("module, absent", [
    ("sitl.lockstep", ("autopilot", "fleet", "gcs_scripts")),
    ("sitl.cli", ("autopilot", "fleet", "gcs_scripts")),
    ("autopilot.app", ("sitl", "fleet", "gcs_scripts")),
    ("contract.ports", ("sitl", "autopilot", "fleet", "gcs_scripts")),
])
def test_importing_one_side_loads_nothing_of_the_other(module, absent):
    probe = (f"import sys, {module}; "
             f"print(' '.join(sorted({{m.split('.')[0] for m in sys.modules}} & set({absent!r}))))")
    done = subprocess.run([sys.executable, "-c", probe], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "", f"importing {module} loaded {done.stdout.strip()}"
