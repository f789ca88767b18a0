"""Argument parsing shared by every command: one-line errors, number lists, common options."""

from __future__ import annotations

import argparse
import math
import re
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from hexgait.errors import HexgaitError

# A token that starts with "-" and reads as a number or a list or range of numbers ("-1e-2", "-inf", "-0.1,0.2,-0.05",
# "-1:5"). argparse takes any token starting with "-" for an option unless it is a plain "-1" or "-1.5"; no option of
# hexgait starts with "-" and a digit, a point, "inf" or "nan", so such tokens are values: `protect_negative_numbers`
# marks them before parsing (argparse reads a token that starts with a space as a value) and `Parser` unmarks them.
_NUMBER = r"(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:e[-+]?[0-9]+)?|inf(?:inity)?|nan)"  # inf and nan: refused later, by name
_NEGATIVE = re.compile(rf"^-{_NUMBER}(?:[,:][-+]?(?:{_NUMBER})?)*$", re.IGNORECASE)


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, `error: …`, with exit status 2, and which reads a token that looks
    like a negative number (or a list or range of them) as a value, never as an option."""

    def parse_known_args(  # type: ignore[override]
        self, args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None
    ) -> tuple[argparse.Namespace, list[str]]:
        parsed, extras = super().parse_known_args(
            protect_negative_numbers(sys.argv[1:] if args is None else args), namespace
        )
        for name, value in vars(parsed).items():
            setattr(parsed, name, _unprotected(value))
        return parsed, [_unprotected(extra) for extra in extras]

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"error: {message} (see '{self.prog} --help')\n")
        raise SystemExit(2)


def protect_negative_numbers(argv: Sequence[str]) -> list[str]:
    """Mark the tokens that look like negative numbers, lists or ranges of them as values (a leading space)."""
    return [f" {arg}" if _NEGATIVE.match(arg) else arg for arg in argv]


def _unprotected(value: Any) -> Any:
    """A value with the mark of :func:`protect_negative_numbers` taken off (in a list, of each item)."""
    if isinstance(value, list):
        return [_unprotected(item) for item in value]
    if isinstance(value, str) and value.startswith(" ") and _NEGATIVE.match(value[1:]):
        return value[1:]
    return value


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
