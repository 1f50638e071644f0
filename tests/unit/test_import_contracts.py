"""Who may import whom: the import-linter contracts of pyproject.toml ([tool.importlinter]) hold
for the whole tree, and importing the physics daemon loads nothing of the flight stack (nor the
other way round), dynamic imports included."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from importlinter.cli import lint_imports

REPO = Path(__file__).resolve().parents[2]


def test_the_import_contracts_hold(capsys, monkeypatch):
    monkeypatch.chdir(REPO)
    monkeypatch.syspath_prepend(str(REPO))
    status = lint_imports(config_filename=str(REPO / "pyproject.toml"), no_cache=True)
    report = capsys.readouterr().out
    assert status == 0, f"import contracts broken (lint-imports exit {status}):\n{report}"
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
