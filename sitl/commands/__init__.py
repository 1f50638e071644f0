"""Subcommands of the physics daemon's command line (`sitl run`, `sitl airframes`), one module each.

To add `sitl NAME` to the daemon: create `sitl/commands/NAME.py` defining

    def register(subparsers) -> None:
        parser = subparsers.add_parser("NAME", help="...", description="...")
        add_log_level_option(parser)          # from contract.cli_support, if the command logs
        parser.add_argument(...)
        parser.set_defaults(handler=run)      # run(args) -> exit status (int)

and list the module in `sitl.cli.COMMANDS` (and in `fleet.cli.COMMANDS`, the installed `sitl`).
Raise `contract.cli_support.CliError` for a problem the user can fix: one line, exit 2.
"""
