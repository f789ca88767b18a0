"""Argument parsing shared by every command: one-line errors, number lists, common options."""

from __future__ import annotations

import argparse
import math
import re
import sys
from typing import NoReturn

from hexgait.errors import HexgaitError

# A comma-separated list of numbers such as "-0.1,0.2,-0.05". argparse takes a token starting with "-" for an
# option unless it is a single plain number, so such lists are marked as values before parsing (see
# `protect_number_lists`).
_NUMBER = r"(?:[0-9.]*[0-9](?:[eE][-+]?[0-9]+)?|inf(?:inity)?|nan)"  # inf and nan too: refused later, by name
_NUMBER_LIST = re.compile(rf"^-{_NUMBER}(?:,[-+]?{_NUMBER})+$", re.IGNORECASE)


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, `error: …`, with exit status 2."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"error: {message} (see '{self.prog} --help')\n")
        raise SystemExit(2)


def protect_number_lists(argv: list[str]) -> list[str]:
    """Prefix negative number lists with a space so argparse reads them as values, not options."""
    return [f" {arg}" if _NUMBER_LIST.match(arg) else arg for arg in argv]


def numbers(text: str, count: int | tuple[int, ...], what: str) -> tuple[float, ...]:
    """Parse "a,b,c" into floats, refusing a wrong count or a non-finite number."""
    counts = (count,) if isinstance(count, int) else count
    parts = [p.strip() for p in text.strip().split(",")]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise HexgaitError(f"{what} {text.strip()!r}: not a list of numbers") from None
    if len(values) not in counts:
        wanted = " or ".join(str(c) for c in counts)
        raise HexgaitError(f"{what} {text.strip()!r}: need {wanted} comma-separated numbers, got {len(values)}")
    if not all(math.isfinite(v) for v in values):
        raise HexgaitError(f"{what} {text.strip()!r}: every number must be finite")
    return values


def number(text: str, what: str) -> float:
    """Parse one finite float."""
    return numbers(text, 1, what)[0]


def whole_number(text: str, what: str, low: int = 0) -> int:
    """Parse a whole number >= ``low`` ("3" or "3.0"; not "2.5")."""
    value = number(text, what)
    if value != int(value) or value < low:
        raise HexgaitError(f"{what} {text.strip()!r}: must be a whole number >= {low}")
    return int(value)


def add_robot_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--robot",
        metavar="FILE",
        default=None,
        help="robot description TOML (default: the shipped eye_on_juliet)",
    )


def add_json_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print only JSON on standard output")
