"""A walk scenario as named parameters: the vocabulary shared by `hexgait walk`, sweeps, studies and searches.

A mapping of some of the registry's parameters (:mod:`hexgait.parameters`) describes one walk, the rest taking their
defaults. :func:`walk_settings` turns such a mapping into :class:`~hexgait.settings.WalkSettings`;
:func:`effective_parameters` lists every parameter of a walk, defaults included, so that a results row describes
its walk completely.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from hexgait.controllers.reflexes import disabled_text, parse_disabled
from hexgait.description import LEG_NAMES
from hexgait.errors import HexgaitError
from hexgait.gait import GaitParameters, custom_pattern, named_pattern
from hexgait.parameters import PARAMETERS, parameter
from hexgait.servos.registry import servo_law_class
from hexgait.settings import WalkSettings
from hexgait.terrain import parse_terrain

_DEFAULTS = WalkSettings()
SHORTHANDS = ("liftoff_phase", "slope_deg", "rough_height", "seed")
"""Parameters a row holds only when they were given: each stands for another's value."""


def coerce(name: str, value: Any) -> Any:
    """``value`` as parameter ``name``'s type, checked; an unknown name or a bad value raises naming what is
    allowed."""
    return parameter(name).coerce(value)


def gait_parameters(params: Mapping[str, Any]) -> GaitParameters:
    """The gait part of a scenario."""
    p = {name: coerce(name, value) for name, value in params.items()}
    duty = p.get("duty_factor")
    if "liftoff_phase" in p:
        if duty is None:
            raise HexgaitError("a custom gait (liftoff_phase) needs a duty factor: it has none of its own")
        pattern = custom_pattern(_liftoff_phases(p["liftoff_phase"]), duty)
    else:
        pattern = named_pattern(p.get("gait", _DEFAULTS.gait.pattern.name), duty)
    direct = _direct(p, "gait")
    velocity = (p.get("speed", _DEFAULTS.gait.velocity[0]), p.get("lateral_speed", _DEFAULTS.gait.velocity[1]))
    return replace(_DEFAULTS.gait, pattern=pattern, velocity=velocity, **direct)


def walk_settings(params: Mapping[str, Any], accuracy_checked: bool = True) -> WalkSettings:
    """The WalkSettings of a scenario; parameters not given (or given as None, as :func:`effective_parameters`
    writes the unset ones) take their defaults. A physics step so coarse that the servo law's metrics cannot be
    right is refused unless ``accuracy_checked`` is off (a convergence study)."""
    p = {name: coerce(name, value) for name, value in params.items() if value is not None}
    if "cycles" in p and "duration" in p:
        raise HexgaitError("give cycles or duration, not both")
    if accuracy_checked and "timestep" in p:
        _check_accuracy(p["timestep"], p.get("servo", _DEFAULTS.servo))
    terrain = parse_terrain(_terrain_string(p), p.get("grid_spacing", _DEFAULTS.terrain.grid_spacing))
    disabled = parse_disabled(p.get("reactive_disable", ""))
    if disabled and p.get("controller", _DEFAULTS.controller) != "reactive":
        raise HexgaitError(
            f"reactive_disable = {disabled_text(disabled)!r}: switches off pieces of the reactive controller; "
            "give controller reactive"
        )
    return replace(
        _DEFAULTS,
        gait=gait_parameters(p),
        terrain=terrain,
        heading=math.radians(p.get("heading_deg", 0.0)),
        reactive_disable=disabled,
        **_direct(p, ""),
    )


def effective_parameters(params: Mapping[str, Any]) -> dict[str, Any]:
    """Every parameter of the scenario's walk, defaults included, plus the shorthands that were given."""
    settings = walk_settings(params)
    effective = {p.name: p.read(settings) for p in PARAMETERS.values() if p.read is not None}
    for name in SHORTHANDS:
        if name in params:
            effective[name] = coerce(name, params[name])
    return effective


def _check_accuracy(timestep: float, servo: str) -> None:
    law = servo_law_class(servo)
    if timestep > law.max_timestep:
        raise HexgaitError(
            f"timestep {timestep:g} s: the {servo} servo law's metrics are off by 10 % or more above "
            f"{law.max_timestep:g} s (the convergence study, docs/physics.md), so its numbers could not be trusted; "
            f"give a step <= {law.max_timestep:g} s (default {law.default_timestep:g} s)"
        )


def _direct(p: Mapping[str, Any], owner: str) -> dict[str, Any]:
    """The given parameters that set a field of ``owner`` directly: "gait" for the gait, "" for the settings."""
    direct = {}
    for name, value in p.items():
        target = PARAMETERS[name].field
        if target is not None and target.rpartition(".")[0] == owner:
            direct[target.rpartition(".")[2]] = value
    return direct


def _terrain_string(p: Mapping[str, Any]) -> str:
    shorthands = [name for name in ("slope_deg", "rough_height") if name in p]
    if len(shorthands) + ("terrain" in p) > 1:
        raise HexgaitError(f"give one of terrain, slope_deg, rough_height; got {', '.join(sorted(p))}")
    if "seed" in p and "rough_height" not in p:
        raise HexgaitError("seed goes with rough_height (a rough terrain's seed)")
    if "slope_deg" in p:
        return f"slope:{p['slope_deg']:g}"
    if "rough_height" in p:
        return f"rough:{p['rough_height']:g}:{p.get('seed', 0)}"
    return str(p.get("terrain", _DEFAULTS.terrain.spec))


def _liftoff_phases(text: str) -> dict[str, float]:
    phases: dict[str, float] = {}
    for item in text.split(","):
        leg, sep, value = item.partition("=")
        if not sep:
            raise HexgaitError(f"lift-off phase {item!r}: need LEG=PHASE, with LEG one of {', '.join(LEG_NAMES)}")
        if leg.strip() in phases:
            raise HexgaitError(f"lift-off phase of {leg.strip()} is given twice; give each leg once")
        try:
            phases[leg.strip()] = float(value)
        except ValueError:
            raise HexgaitError(f"lift-off phase of {leg.strip()} = {value!r}: not a number") from None
    return phases
