"""`python -m autopilot.params --markdown`: print the parameter table as Markdown (docs/parameters.md)."""
from __future__ import annotations

import argparse
import sys
from typing import Sequence

from autopilot.params.definitions import all_param_defs
from autopilot.params.markdown import markdown_table


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m autopilot.params", description="ParamStore: the autopilot's one parameter table.")
    parser.add_argument("--markdown", action="store_true", help="print the parameter table as Markdown")
    args = parser.parse_args(argv)
    if not args.markdown:
        parser.print_help()
        return 2
    sys.stdout.write(markdown_table(all_param_defs()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
