"""`python -m bench.fleetbench ...` from the repository root: the fleet load bench."""
import sys

from .cli import main

sys.exit(main())
