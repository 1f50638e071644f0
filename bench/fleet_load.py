"""Fleet load bench: a whole stack of --vehicles at --speed, recorded and monitored for --duration.

    python bench/fleet_load.py [--vehicles 10] [--speed 1] [--duration 60] [--port-offset 9300]
                               [--bridge-load] [--keep]

The entry point documented in docs/benchmarks.md; the bench itself is the package
bench/fleetbench/ (one module per job, see its __init__), also runnable from the repository
root as `python -m bench.fleetbench`.
"""
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))   # sitl, autopilot, contract and bench.fleetbench from this checkout

from bench.fleetbench.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
