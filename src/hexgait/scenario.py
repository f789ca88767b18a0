"""A walk scenario as named parameters: the vocabulary shared by `hexgait walk`, sweeps, studies and searches.

Every parameter has a name (the one `--param` and the results store use), a type, a unit and a default; a mapping
of some of them describes one walk, the rest taking their defaults. :func:`walk_settings` turns such a mapping
into :class:`~hexgait.simulation.WalkSettings`; :func:`effective_parameters` lists every parameter of a walk,
defaults included, so that a results row describes its walk completely.

=============  =====  ====================  =============================================================
name           unit   default               meaning
=============  =====  ====================  =============================================================
gait           —      wave                  wave, ripple, tetrapod, tripod
duty_factor    —      the gait's            β = s / T
phase_offsets  —      the gait's            custom lift-off phases, "LF=0,LM=0.5,..." (needs duty_factor)
cycle_time     s      6                     T
speed          m/s    0.01                  forward body speed V_x
lateral_speed  m/s    0                     sideways body speed V_y
yaw_rate       rad/s  0                     ω_z
body_height    m      0.0625                body underside above ground
foot_radius    m      0.35                  radius of the home foot circle
step_height    m      0.025                 transfer apex
rate           Hz     20                    control rate
solution       —      1                     IK branch (1 knee up, 2 knee down)
terrain        —      flat                  see hexgait.terrain
slope_deg      °      —                     shorthand for terrain slope:DEG
rough_height   m      —                     shorthand for terrain rough:HEIGHT:SEED
seed           —      0                     seed of a rough terrain
grid_spacing   m      0.05                  heightfield grid spacing
heading_deg    °      0                     start heading (on a slope 0 faces uphill)
friction       —      1                     ground friction μ
servo          —      coppeliasim           coppeliasim or mx106
timestep       s      per servo model       physics step
cycles         —      1                     measured gait cycles
duration       s      —                     measured time instead of cycles
warmup_cycles  —      0                     gait cycles walked before measuring (0: the paper's protocol)
settle_time    s      1                     standing before the gait
=============  =====  ====================  =============================================================
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from hexgait.description import LEG_NAMES
from hexgait.errors import HexgaitError
from hexgait.gait import GAIT_NAMES, GaitParameters, custom_pattern, named_pattern
from hexgait.servo import SERVO_MODELS
from hexgait.simulation import DEFAULT_SETTLE_TIME, WalkSettings
from hexgait.terrain import DEFAULT_GRID_SPACING, parse_terrain

_GAIT = GaitParameters()


@dataclass(frozen=True)
class Parameter:
    """One scenario parameter: its type (float, int or str), the values allowed for strings, and a description."""

    kind: type
    meaning: str
    choices: tuple[str, ...] = ()


PARAMETERS: dict[str, Parameter] = {
    "gait": Parameter(str, "named gait", GAIT_NAMES),
    "duty_factor": Parameter(float, "duty factor β"),
    "phase_offsets": Parameter(str, "custom lift-off phases LEG=PHASE,..."),
    "cycle_time": Parameter(float, "cycle time T, s"),
    "speed": Parameter(float, "forward body speed, m/s"),
    "lateral_speed": Parameter(float, "sideways body speed, m/s"),
    "yaw_rate": Parameter(float, "yaw rate, rad/s"),
    "body_height": Parameter(float, "body height, m"),
    "foot_radius": Parameter(float, "foot circle radius, m"),
    "step_height": Parameter(float, "step height, m"),
    "rate": Parameter(float, "control rate, Hz"),
    "solution": Parameter(int, "IK solution, 1 or 2"),
    "terrain": Parameter(str, "terrain string"),
    "slope_deg": Parameter(float, "slope angle, degrees"),
    "rough_height": Parameter(float, "rough terrain maximum altitude, m"),
    "seed": Parameter(int, "rough terrain seed"),
    "grid_spacing": Parameter(float, "heightfield grid spacing, m"),
    "heading_deg": Parameter(float, "start heading, degrees"),
    "friction": Parameter(float, "ground friction coefficient"),
    "servo": Parameter(str, "servo model", SERVO_MODELS),
    "timestep": Parameter(float, "physics step, s"),
    "cycles": Parameter(int, "measured gait cycles"),
    "duration": Parameter(float, "measured time, s"),
    "warmup_cycles": Parameter(int, "gait cycles walked before measuring"),
    "settle_time": Parameter(float, "settling time, s"),
}


def coerce(name: str, value: Any) -> Any:
    """``value`` as parameter ``name``'s type; an unknown name or a bad value raises naming what is allowed."""
    if name not in PARAMETERS:
        raise HexgaitError(f"parameter {name!r} does not exist; known parameters: {', '.join(PARAMETERS)}")
    parameter = PARAMETERS[name]
    try:
        if parameter.kind is str:
            typed = str(value).strip()
        elif parameter.kind is int:
            number = float(value)
            if number != int(number):
                raise ValueError
            typed = int(number)
        else:
            typed = float(value)
    except (TypeError, ValueError):
        wanted = {str: "a string", int: "a whole number", float: "a number"}[parameter.kind]
        raise HexgaitError(f"parameter {name} = {value!r}: not {wanted}") from None
    if parameter.kind is float and not math.isfinite(typed):
        raise HexgaitError(f"parameter {name} = {value!r}: must be finite")
    if parameter.choices and typed not in parameter.choices:
        raise HexgaitError(f"parameter {name} = {typed!r}: choose from {', '.join(parameter.choices)}")
    return typed


def gait_parameters(params: Mapping[str, Any]) -> GaitParameters:
    """The gait part of a scenario."""
    p = {name: coerce(name, value) for name, value in params.items()}
    duty = p.get("duty_factor")
    if "phase_offsets" in p:
        if duty is None:
            raise HexgaitError("phase offsets need a duty factor: a custom gait has no duty factor of its own")
        pattern = custom_pattern(_phase_offsets(p["phase_offsets"]), duty)
    else:
        pattern = named_pattern(p.get("gait", _GAIT.pattern.name), duty)
    return GaitParameters(
        pattern=pattern,
        cycle_time=p.get("cycle_time", _GAIT.cycle_time),
        velocity=(p.get("speed", _GAIT.velocity[0]), p.get("lateral_speed", _GAIT.velocity[1])),
        yaw_rate=p.get("yaw_rate", _GAIT.yaw_rate),
        body_height=p.get("body_height", _GAIT.body_height),
        foot_radius=p.get("foot_radius", _GAIT.foot_radius),
        step_height=p.get("step_height", _GAIT.step_height),
        rate=p.get("rate", _GAIT.rate),
        solution=p.get("solution", _GAIT.solution),
    )


def walk_settings(params: Mapping[str, Any]) -> WalkSettings:
    """The WalkSettings of a scenario; parameters not given take their defaults."""
    p = {name: coerce(name, value) for name, value in params.items()}
    if "cycles" in p and "duration" in p:
        raise HexgaitError("give cycles or duration, not both")
    if "duration" in p and p["duration"] <= 0:
        raise HexgaitError(f"duration {p['duration']} s: must be > 0")
    if "cycles" in p and p["cycles"] < 1:
        raise HexgaitError(f"cycles {p['cycles']}: must be a whole number >= 1")
    if p.get("warmup_cycles", 0) < 0:
        raise HexgaitError(f"warm-up cycles {p['warmup_cycles']}: must be a whole number >= 0")
    if p.get("settle_time", 0.0) < 0:
        raise HexgaitError(f"settle time {p['settle_time']} s: must be >= 0")
    return WalkSettings(
        gait=gait_parameters(p),
        terrain=parse_terrain(_terrain_string(p), p.get("grid_spacing", DEFAULT_GRID_SPACING)),
        servo_model=p.get("servo", "coppeliasim"),
        friction=p.get("friction", 1.0),
        timestep=p.get("timestep"),
        cycles=p.get("cycles", 1),
        duration=p.get("duration"),
        warmup_cycles=p.get("warmup_cycles", 0),
        heading=math.radians(p.get("heading_deg", 0.0)),
        settle_time=p.get("settle_time", DEFAULT_SETTLE_TIME),
    )


def effective_parameters(params: Mapping[str, Any]) -> dict[str, Any]:
    """Every parameter of the scenario's walk, defaults included, plus the shorthands that were given."""
    settings = walk_settings(params)
    gait = settings.gait
    effective = {
        "gait": gait.pattern.name,
        "duty_factor": gait.pattern.duty_factor,
        "cycle_time": gait.cycle_time,
        "speed": gait.velocity[0],
        "lateral_speed": gait.velocity[1],
        "yaw_rate": gait.yaw_rate,
        "body_height": gait.body_height,
        "foot_radius": gait.foot_radius,
        "step_height": gait.step_height,
        "rate": gait.rate,
        "solution": gait.solution,
        "terrain": settings.terrain.spec,
        "grid_spacing": settings.terrain.grid_spacing,
        "heading_deg": math.degrees(settings.heading),
        "friction": settings.friction,
        "servo": settings.servo_model,
        "timestep": settings.physics_timestep,
        "cycles": settings.cycles if settings.duration is None else None,
        "duration": settings.duration,
        "warmup_cycles": settings.warmup_cycles,
        "settle_time": settings.settle_time,
    }
    for name in ("phase_offsets", "slope_deg", "rough_height", "seed"):
        if name in params:
            effective[name] = coerce(name, params[name])
    return effective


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
    return p.get("terrain", "flat")


def _phase_offsets(text: str) -> dict[str, float]:
    phases: dict[str, float] = {}
    for item in text.split(","):
        leg, sep, value = item.partition("=")
        if not sep:
            raise HexgaitError(f"phase offset {item!r}: need LEG=PHASE, with LEG one of {', '.join(LEG_NAMES)}")
        try:
            phases[leg.strip()] = float(value)
        except ValueError:
            raise HexgaitError(f"phase offset of {leg.strip()} = {value!r}: not a number") from None
    return phases
