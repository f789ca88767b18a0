"""The `hexgait` command line: a thin shell over the Python API."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from hexgait import __version__
from hexgait.cli import compare, gait, hardware, kinematics, robot, studies, view, walk
from hexgait.cli.arguments import Parser
from hexgait.errors import FaultError, HexgaitError
from hexgait.fingerprint import source_fingerprint

_COMMANDS = (robot, kinematics, gait, walk, view, compare, studies, hardware)


class _Version(argparse.Action):
    """--version: the release and the source fingerprint (hashed only when asked for)."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, help="show the version and the source fingerprint, and exit")

    def __call__(self, parser: argparse.ArgumentParser, *_: Any) -> None:
        print(f"hexgait {__version__} (source fingerprint {source_fingerprint()})")
        parser.exit()


def build_parser() -> Parser:
    parser = Parser(prog="hexgait", description="Design, simulate, measure and run hexapod gaits.")
    parser.add_argument("--version", action=_Version)
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=Parser)
    for module in _COMMANDS:
        module.register(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; user errors print `error: …` on stderr and return 2."""
    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        args.handler(args)
    except HexgaitError as exc:
        sys.stderr.write(f"error: {exc}\n")
        return 2
    except FaultError as exc:
        sys.stderr.write(f"error: {exc}\n")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
