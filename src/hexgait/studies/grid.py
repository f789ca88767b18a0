"""Grids of scenarios: the Cartesian product of parameter value lists, from `--param` or a TOML study file.

A value list is ``start:stop:count`` (evenly spaced, both ends included) or ``a,b,c``; a study file has a
``[grid]`` table of such lists (strings, or TOML arrays) and a ``[fixed]`` table of single values:

.. code-block:: toml

    [fixed]
    servo = "mx106"
    cycles = 1

    [grid]
    body_height = "0.025:0.2:8"
    step_height = [0.025, 0.05, 0.075, 0.1]
"""

from __future__ import annotations

import itertools
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hexgait.errors import HexgaitError
from hexgait.parameters import PARAMETERS
from hexgait.scenario import coerce


def parse_param(text: str) -> tuple[str, list[Any]]:
    """``name=start:stop:count`` or ``name=a,b,c`` → (name, typed values)."""
    name, sep, values = text.partition("=")
    name = name.strip()
    if not sep or not values.strip():
        raise HexgaitError(f"--param {text!r}: need NAME=START:STOP:COUNT or NAME=A,B,C")
    return name, parse_values(name, values)


def parse_values(name: str, values: str | Sequence[Any]) -> list[Any]:
    """A value list for parameter ``name``: a range string, a comma list, or a sequence."""
    if not isinstance(values, str):
        typed = [coerce(name, v) for v in values]
    elif values.count(":") == 2 and name in PARAMETERS and PARAMETERS[name].kind is not str:
        typed = [coerce(name, v) for v in _range(name, values)]
    else:
        typed = [coerce(name, v) for v in values.split(",")]
    if not typed:
        raise HexgaitError(f"parameter {name}: no values")
    if len(set(typed)) != len(typed):
        raise HexgaitError(f"parameter {name}: values {typed} repeat")
    return typed


def grid_points(grid: Mapping[str, Sequence[Any]], fixed: Mapping[str, Any] | None = None) -> list[dict[str, Any]]:
    """Every combination of the grid's values, each merged with the fixed parameters, in grid order."""
    fixed = dict(fixed or {})
    clash = sorted(set(grid) & set(fixed))
    if clash:
        raise HexgaitError(f"parameter {clash[0]} is both fixed and swept; give it once")
    names = list(grid)
    return [{**fixed, **dict(zip(names, combo, strict=True))} for combo in itertools.product(*grid.values())]


def load_study_file(path: Path) -> tuple[dict[str, list[Any]], dict[str, Any]]:
    """The (grid, fixed) of a TOML study file."""
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise HexgaitError(f"study file {str(path)!r} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise HexgaitError(f"{path}: not valid TOML: {exc}") from None
    unknown = sorted(set(raw) - {"grid", "fixed"})
    if unknown:
        raise HexgaitError(f"{path}: unknown table {unknown[0]!r}; known tables: grid, fixed")
    grid = {name: parse_values(name, values) for name, values in raw.get("grid", {}).items()}
    fixed = {name: coerce(name, value) for name, value in raw.get("fixed", {}).items()}
    return grid, fixed


def _range(name: str, text: str) -> list[float]:
    try:
        start, stop, count = (float(part) for part in text.split(":"))
    except ValueError:
        raise HexgaitError(f"parameter {name} = {text!r}: need START:STOP:COUNT numbers") from None
    if count < 1 or count != int(count):
        raise HexgaitError(f"parameter {name} = {text!r}: COUNT must be a whole number >= 1")
    values = np.linspace(start, stop, int(count))
    return [float(f"{v:.12g}") for v in values]  # 0.1 + 0.2 prints as 0.3, and hashes the same every time
