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
import math
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hexgait import budget
from hexgait.errors import HexgaitError
from hexgait.parameters import PARAMETERS
from hexgait.scenario import coerce

_BYTES_PER_POINT = 4096  # a point's parameters, key and row while a sweep is planned and stored (an estimate)
_SECONDS_PER_POINT = 0.5  # the cheapest walk (a short mx106 one) on one core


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
    count = math.prod(len(values) for values in grid.values())
    budget.check(f"a sweep of {count:,} points", memory=count * _BYTES_PER_POINT, seconds=count * _SECONDS_PER_POINT)
    return [{**fixed, **dict(zip(names, combo, strict=True))} for combo in itertools.product(*grid.values())]


def load_study_file(path: Path) -> tuple[dict[str, list[Any]], dict[str, Any]]:
    """The (grid, fixed) of a TOML study file."""
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise HexgaitError(f"study file {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise HexgaitError(f"study file {str(path)!r} is a directory") from None
    except UnicodeDecodeError:
        raise HexgaitError(f"study file {str(path)!r} is not UTF-8 text (TOML is UTF-8)") from None
    except OSError as exc:
        raise HexgaitError(f"study file {str(path)!r} cannot be read: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise HexgaitError(f"{path}: not valid TOML: {exc}") from None
    unknown = sorted(set(raw) - {"grid", "fixed"})
    if unknown:
        raise HexgaitError(f"{path}: unknown table {unknown[0]!r}; known tables: grid, fixed")
    tables = {name: raw.get(name, {}) for name in ("grid", "fixed")}
    for name, table in tables.items():
        if not isinstance(table, dict):
            raise HexgaitError(f"{path}: {name} = {table!r}: must be a table ([{name}] with NAME = VALUE lines)")
    grid = {name: parse_values(name, _values(path, name, values)) for name, values in tables["grid"].items()}
    fixed = {name: coerce(name, value) for name, value in tables["fixed"].items()}
    return grid, fixed


def _values(path: Path, name: str, values: Any) -> str | list[Any]:
    """A grid entry: a range or comma string, or an array of single values."""
    if isinstance(values, str):
        return values
    if isinstance(values, list) and all(not isinstance(v, list | dict) for v in values):
        return values
    raise HexgaitError(f'{path}: grid.{name} = {values!r}: give "START:STOP:COUNT", "A,B,C" or an array [A, B, C]')


def _range(name: str, text: str) -> list[float]:
    try:
        start, stop, count = (float(part) for part in text.split(":"))
    except ValueError:
        raise HexgaitError(f"parameter {name} = {text!r}: need START:STOP:COUNT numbers") from None
    if count < 1 or count != int(count):
        raise HexgaitError(f"parameter {name} = {text!r}: COUNT must be a whole number >= 1")
    budget.check(f"parameter {name} = {text!r}, {int(count):,} values", memory=count * _BYTES_PER_POINT)
    values = np.linspace(start, stop, int(count))
    return [float(f"{v:.12g}") for v in values]  # 0.1 + 0.2 prints as 0.3, and hashes the same every time
