"""`python -m fleet ...` is the `sitl` command (fleet/cli.py)."""

import sys

from fleet.cli import main

sys.exit(main())
