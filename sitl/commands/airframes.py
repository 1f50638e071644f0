"""`sitl airframes`: list the bundled airframes with their descriptions."""

from __future__ import annotations

from contract.cli_support import CliError
from sitl.airframe import AirframeError, list_airframes


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "airframes", help="list the bundled airframes",
        description="List the airframes bundled in sitl/airframes/ (name and description); "
                    "pass a name to `sitl run --airframe`, or a path to a file of the same format.")
    parser.set_defaults(handler=run)


def run(args) -> int:
    try:
        infos = list_airframes()
    except AirframeError as exc:
        raise CliError(str(exc)) from None
    width = max((len(info.name) for info in infos), default=0)
    for info in infos:
        print(f"{info.name:<{width}}  {info.description}")
    return 0
