"""The fleet's subcommands of the `sitl` command line (`up`, `demo`, `monitor`, `record`,
`plot`, `bridge`, `fault`), one module each; `run` and `airframes` are the daemon's (sitl/commands/).

To add `sitl NAME`: create `fleet/commands/NAME.py` defining

    def register(subparsers) -> None:
        parser = subparsers.add_parser("NAME", help="...", description="...")
        add_log_level_option(parser)          # from contract.cli_support, if the command logs
        parser.add_argument(...)
        parser.set_defaults(handler=run)      # run(args) -> exit status (int)

and list the module in `fleet.cli.COMMANDS` (and its name in `sitl.cli.FLEET_COMMANDS`, so
`python -m sitl NAME` points to it). Raise `contract.cli_support.CliError` for a problem the
user can fix: it is printed as one line, exit 2.
"""
