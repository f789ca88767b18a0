"""Command-line options generated from the parameter registry (:mod:`hexgait.parameters`): one option per
parameter, named ``--name-with-dashes``, with its unit, default and allowed values in its help, and read back
into scenario parameters checked by the registry."""

from __future__ import annotations

import argparse
from collections.abc import Iterable
from typing import Any

from hexgait.parameters import GROUPS, RENAMED, Parameter, in_group
from hexgait.terrain import terrain_syntax


def _help(p: Parameter, default: Any) -> str:
    unit = "" if p.unit == "—" else f", {p.unit}"
    if p.name == "terrain":
        return f"{terrain_syntax()} (default flat)"
    if p.default_text is not None and default == p.default:
        shown = p.default_text
    elif default is None:
        shown = "none"
    else:
        shown = f"{default:g}" if isinstance(default, float) else str(default)
    return f"{p.meaning}{unit} (default {shown})"


def add_parameter_options(
    parser: argparse.ArgumentParser,
    group: str,
    only: Iterable[str] | None = None,
    defaults: dict[str, Any] | None = None,
) -> None:
    """Add an option for each parameter of ``group`` (or only those named), under the group's heading;
    ``defaults`` overrides the registry's default of some (a command that measures a steady cycle, say)."""
    section = parser.add_argument_group(GROUPS[group])
    names = set(only) if only is not None else None
    for p in in_group(group):
        if names is not None and p.name not in names:
            continue
        overridden = (defaults or {}).get(p.name)
        section.add_argument(
            p.option,
            dest=p.name,
            metavar=None if p.choices is not None else _metavar(p),
            default=None if overridden is None else str(overridden),
            choices=p.choices() if p.choices is not None else None,
            help=_help(p, p.default if overridden is None else overridden),
        )
        for old in (old for old, new in RENAMED.items() if new == p.name):
            section.add_argument(
                "--" + old.replace("_", "-"),
                action=_Renamed,
                nargs="?",
                const=p.option,
                default=argparse.SUPPRESS,
                help=argparse.SUPPRESS,
            )


class _Renamed(argparse.Action):
    """The old spelling of an option (:data:`~hexgait.parameters.RENAMED`): refused with the new one (``const``)."""

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        parser.error(f"{option_string} is now called {self.const}")


def _metavar(p: Parameter) -> str:
    if p.kind is int:
        return "N"
    if p.kind is str:
        return {"liftoff_phase": "LEG=PHASE,…", "terrain": "TERRAIN"}.get(p.name, p.name.upper())
    return {"—": "X", "°": "DEG"}.get(p.unit, p.unit.upper().replace("/", "_"))


def parameter_options(args: argparse.Namespace, group: str) -> dict[str, Any]:
    """The scenario parameters of ``group`` given on the command line (those not given are absent), checked."""
    given = {}
    for p in in_group(group):
        text = getattr(args, p.name, None)
        if text is not None:
            given[p.name] = p.coerce(text, label=p.option)
    return given


def all_parameter_options(args: argparse.Namespace, groups: Iterable[str]) -> dict[str, Any]:
    """:func:`parameter_options` of several groups."""
    return {name: value for group in groups for name, value in parameter_options(args, group).items()}
