"""Subcommands of the `sitl` command line, one module each.

To add `sitl NAME`: create `sitl/commands/NAME.py` defining

    def register(subparsers) -> None:
        parser = subparsers.add_parser("NAME", help="...", description="...")
        add_log_level_option(parser)          # from sitl.cli, if the command logs
        parser.add_argument(...)
        parser.set_defaults(handler=run)      # run(args) -> exit status (int)

`sitl.cli.build_parser()` finds every module here (modules starting with "_" are skipped).
Raise `sitl.cli.CliError` for a problem the user can fix: it is printed as one line, exit 2.
"""
