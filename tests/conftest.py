"""Markers by directory, so a new test file gets them without a decorator:

- tests/integration: `stack` (starts real processes: simulators, autopilots, whole stacks);
- tests/closed_loop: `stack` and `closed_loop` (whole flights in process, seconds each).

`python -m pytest -m "not stack"` runs the fast part (tests/unit) alone; `-m closed_loop` the
in-process flights. The markers are registered in pyproject.toml (--strict-markers).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

TESTS_DIR = Path(__file__).resolve().parent
BYTECODE_CACHE_DIR = TESTS_DIR.parent / ".pytest_cache" / "pycache"


def cache_bytecode_outside_the_tree() -> None:
    """Under PYTHONDONTWRITEBYTECODE (set on CI images to keep checkouts free of .pyc files) every
    test module's assertion rewrite and every simulator and autopilot a test starts (about 140 a
    run) would compile their sources anew, 0.2-0.3 s of CPU each. The bytecode goes to
    .pytest_cache/pycache instead (PYTHONPYCACHEPREFIX, inherited by the child processes): the
    checkout stays clean and each source is compiled once. A prefix the user set is kept."""
    if not sys.dont_write_bytecode or sys.pycache_prefix is not None:
        return
    sys.pycache_prefix = str(BYTECODE_CACHE_DIR)
    sys.dont_write_bytecode = False
    os.environ["PYTHONPYCACHEPREFIX"] = sys.pycache_prefix
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)


cache_bytecode_outside_the_tree()


def children_import_the_checkout() -> None:
    """Every process a test starts (simulators, autopilots, stacks, scripts, whatever its working
    directory) imports the packages of this checkout, as the tests themselves do, never an older
    copy installed in site-packages by `pip install .`; one copy also means one numba kernel cache
    to compile on a fresh clone instead of two."""
    root = str(TESTS_DIR.parent)
    paths = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    if root not in paths:
        os.environ["PYTHONPATH"] = os.pathsep.join([root, *paths])


children_import_the_checkout()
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


# Warm-up order per xdist worker: on a cold numba cache the workers compile different kernels side
# by side, each under its own compile lock (contract/kernel_cache.py): gw0 the autopilot's estimator
# half first, gw1 the simulator's and then the autopilot's control half, any other worker the
# control half first; whoever comes to a half another worker is compiling waits and loads it from
# the cache. Afterwards every test process and child process loads the machine code from the
# cache instead of compiling it again side by side.
def _warm_autopilot(estimator_first: bool = True) -> None:
    from autopilot.airframe import load_autopilot_airframe
    from autopilot.params.definitions import all_param_defs
    from autopilot.params.store import ParamStore
    from autopilot.warmup import warm_up_flight_core

    airframe = load_autopilot_airframe("quad_x")
    warm_up_flight_core(airframe, ParamStore(all_param_defs(), None, airframe.param_overrides).as_dict(),
                        estimator_first=estimator_first)


def _warm_simulator() -> None:
    from sitl.airframe import load_airframe
    from sitl.warmup import warm_up_dynamics

    warm_up_dynamics(load_airframe("quad_x"))


def _warm_up_order(worker_id: str):
    if worker_id in ("master", "gw0"):
        return (_warm_autopilot, _warm_simulator)
    control_first = lambda: _warm_autopilot(estimator_first=False)   # noqa: E731
    if worker_id == "gw1":
        return (_warm_simulator, control_first)
    return (control_first, _warm_simulator)


@pytest.fixture(scope="session", autouse=True)
def compiled_kernels(worker_id):
    """Every kernel compiled (or loaded) once per test process before its first test."""
    for warm in _warm_up_order(worker_id):
        warm()
