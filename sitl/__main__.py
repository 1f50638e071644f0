"""`python -m sitl ...` is the physics daemon's command line (`run`, `airframes`): sitl/cli.py."""

import sys

from sitl.cli import main

sys.exit(main())
