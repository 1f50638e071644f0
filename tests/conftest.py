"""Markers by directory, so a new test file gets them without a decorator:

- tests/integration: `stack` (starts real processes: simulators, autopilots, whole stacks);
- tests/closed_loop: `stack` and `closed_loop` (whole flights in process, seconds each).

`python -m pytest -m "not stack"` runs the fast part (tests/unit) alone; `-m closed_loop` the
in-process flights. The markers are registered in pyproject.toml (--strict-markers).
"""

from __future__ import annotations

from pathlib import Path

import pytest

TESTS_DIR = Path(__file__).resolve().parent
MARKERS_BY_DIRECTORY = {
    "integration": ("stack",),
    "closed_loop": ("stack", "closed_loop"),
}


def markers_for(path: Path) -> tuple[str, ...]:
    """The markers of a test file, from the directory below tests/ it lives in."""
    try:
        top = Path(path).resolve().relative_to(TESTS_DIR).parts[0]
    except (ValueError, IndexError):
        return ()
    return MARKERS_BY_DIRECTORY.get(top, ())


@pytest.hookimpl(tryfirst=True)   # before -m deselects by marker
def pytest_collection_modifyitems(config, items):
    for item in items:
        for name in markers_for(item.path):
            item.add_marker(name)
