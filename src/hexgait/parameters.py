"""The parameter registry: every named parameter of a walk, once — its unit, type, default, allowed values and the
settings field it sets. The command line's options, the scenario mapping of sweeps and study files, the results
store's columns and the table in ``docs/parameters.md`` are all generated from it.

A parameter's name is its one spelling: ``--param NAME=…``, the store's column, the study file's key, and on the
command line ``--name-with-dashes``. Units are SI; a name ending in ``_deg`` is in degrees.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

from hexgait.controllers.reflexes import PIECES, disabled_text
from hexgait.controllers.registry import CONTROLLERS
from hexgait.errors import HexgaitError, UnknownNameError
from hexgait.gait import GAIT_NAMES, GaitParameters
from hexgait.servos.registry import SERVO_LAWS
from hexgait.settings import SENSING_MODES, WalkSettings

GROUPS = {
    "gait": "gait (SI units)",
    "physics": "physics (SI units)",
    "window": "measured window",
    "terrain shorthand": "terrain shorthands (sweeps and study files)",
}
RENAMED = {"phase_offsets": "liftoff_phase"}  # old spellings, refused with the new one


@dataclass(frozen=True)
class Parameter:
    """One named parameter.

    Attributes:
        name: the one spelling (store column, ``--param``, study files; ``--name-with-dashes`` on the command line).
        kind: ``float``, ``int`` or ``str``.
        unit: its unit ("—" for none).
        meaning: what it is.
        group: which group of options it belongs to (:data:`GROUPS`).
        read: its value in a :class:`~hexgait.settings.WalkSettings` (None: only present when given).
        field: the settings field it sets directly, ``gait.NAME`` or ``NAME`` (None: built by the scenario).
        low, high: the allowed interval, and whether each end is included.
        choices: the allowed strings (a function, so that registries are read when needed).
        default_text: how the default reads in the docs when it is not simply the value read from the defaults.
    """

    name: str
    kind: type
    unit: str
    meaning: str
    group: str
    read: Callable[[WalkSettings], Any] | None = None
    field: str | None = None
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: Callable[[], tuple[str, ...]] | None = None
    default_text: str | None = None

    @property
    def option(self) -> str:
        """Its command-line option."""
        return "--" + self.name.replace("_", "-")

    @property
    def default(self) -> Any:
        """Its value in the default settings (None when it has none)."""
        return None if self.read is None else self.read(WalkSettings())

    def allowed(self) -> str:
        """What values are allowed, in words."""
        if self.choices is not None:
            return "one of " + ", ".join(self.choices())
        if self.low is None and self.high is None:
            return {str: "a string", int: "a whole number", float: "a number"}[self.kind]
        low = "−∞" if self.low is None else _number(self.low)
        high = "∞" if self.high is None else _number(self.high)
        left = "(" if self.low is None or self.low_open else "["
        right = ")" if self.high is None or self.high_open else "]"
        what = "a whole number" if self.kind is int else "a number"
        unit = "" if self.unit == "—" else f" {self.unit}"
        return f"{what} in {left}{low}, {high}{right}{unit}"

    def coerce(self, value: Any, label: str | None = None) -> Any:
        """``value`` as this parameter's type, checked against its bounds and choices; a bad value raises naming
        ``label`` (default ``parameter NAME``), the value and what is allowed."""
        label = label or f"parameter {self.name}"
        typed = self._typed(value, label)
        if self.choices is not None and typed not in self.choices():
            raise HexgaitError(f"{label} = {typed!r}: choose from {', '.join(self.choices())}")
        if isinstance(typed, float | int) and not isinstance(typed, bool) and not self._within(typed):
            raise HexgaitError(f"{label} = {value!r}: must be {self.allowed()}")
        return typed

    def _typed(self, value: Any, label: str) -> Any:
        if self.kind is str:
            if not isinstance(value, str | int | float) or isinstance(value, bool):
                raise HexgaitError(f"{label} = {value!r}: not a string")
            return str(value).strip()
        if isinstance(value, bool):
            raise HexgaitError(f"{label} = {value!r}: not {'a whole number' if self.kind is int else 'a number'}")
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise HexgaitError(
                f"{label} = {value!r}: not {'a whole number' if self.kind is int else 'a number'}"
            ) from None
        if not math.isfinite(number):
            raise HexgaitError(f"{label} = {value!r}: must be finite")
        if self.kind is int:
            if number != int(number):
                raise HexgaitError(f"{label} = {value!r}: not a whole number")
            return int(number)
        return number

    def _within(self, value: float) -> bool:
        if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
            return False
        return not (self.high is not None and (value > self.high or (self.high_open and value == self.high)))


def _number(value: float) -> str:
    return str(int(value)) if float(value).is_integer() and abs(value) < 1e15 else f"{value:g}"


def _gait_field(name: str) -> Callable[[WalkSettings], Any]:
    return lambda settings: getattr(settings.gait, name)


def _field(name: str) -> Callable[[WalkSettings], Any]:
    return lambda settings: getattr(settings, name)


_PARAMETERS = [
    Parameter("gait", str, "—", "named gait", "gait", lambda s: s.gait.pattern.name, choices=lambda: GAIT_NAMES),
    Parameter(
        "duty_factor",
        float,
        "—",
        "duty factor β = s / T",
        "gait",
        lambda s: s.gait.pattern.duty_factor,
        low=0.0,
        high=1.0,
        low_open=True,
        high_open=True,
        default_text="the gait's own (wave 5/6)",
    ),
    Parameter(
        "liftoff_phase",
        str,
        "—",
        "custom gait: each leg's lift-off phase in [0, 1), LEG=PHASE,… (needs duty_factor)",
        "gait",
    ),
    Parameter(
        "cycle_time",
        float,
        "s",
        "cycle time T",
        "gait",
        _gait_field("cycle_time"),
        "gait.cycle_time",
        low=0.0,
        high=3600.0,
        low_open=True,
    ),
    Parameter(
        "speed", float, "m/s", "forward body speed V_x", "gait", lambda s: s.gait.velocity[0], low=-1.0, high=1.0
    ),
    Parameter(
        "lateral_speed",
        float,
        "m/s",
        "sideways body speed V_y",
        "gait",
        lambda s: s.gait.velocity[1],
        low=-1.0,
        high=1.0,
    ),
    Parameter(
        "yaw_rate",
        float,
        "rad/s",
        "body yaw rate ω_z, counter-clockwise",
        "gait",
        _gait_field("yaw_rate"),
        "gait.yaw_rate",
        low=-10.0,
        high=10.0,
    ),
    Parameter(
        "body_height",
        float,
        "m",
        "body underside above the ground",
        "gait",
        _gait_field("body_height"),
        "gait.body_height",
        low=0.0,
        high=1.0,
        low_open=True,
    ),
    Parameter(
        "foot_radius",
        float,
        "m",
        "radius of the home foot circle",
        "gait",
        _gait_field("foot_radius"),
        "gait.foot_radius",
        low=0.0,
        high=2.0,
        low_open=True,
    ),
    Parameter(
        "step_height",
        float,
        "m",
        "apex of the transfer ellipse",
        "gait",
        _gait_field("step_height"),
        "gait.step_height",
        low=0.0,
        high=1.0,
    ),
    Parameter(
        "rate",
        float,
        "Hz",
        "control rate f",
        "gait",
        _gait_field("rate"),
        "gait.rate",
        low=0.0,
        high=1000.0,
        low_open=True,
    ),
    Parameter(
        "solution",
        int,
        "—",
        "IK branch: 1 knee up (the paper's), 2 knee down",
        "gait",
        _gait_field("solution"),
        "gait.solution",
        low=1,
        high=2,
    ),
    Parameter(
        "cycles",
        int,
        "—",
        "gait cycles measured",
        "gait",
        lambda s: s.cycles if s.duration is None else None,
        "cycles",
        low=1,
    ),
    Parameter("terrain", str, "—", "the ground (docs/physics.md, Terrains)", "physics", lambda s: s.terrain.spec),
    Parameter(
        "grid_spacing",
        float,
        "m",
        "heightfield grid spacing",
        "physics",
        lambda s: s.terrain.grid_spacing,
        low=0.005,
        high=1.0,
    ),
    Parameter(
        "heading_deg",
        float,
        "°",
        "start heading (on a slope, 0 faces uphill)",
        "physics",
        lambda s: round(math.degrees(s.heading), 9),  # the degrees given, not their round trip through radians
        low=-360.0,
        high=360.0,
    ),
    Parameter(
        "friction",
        float,
        "—",
        "ground friction coefficient μ",
        "physics",
        _field("friction"),
        "friction",
        low=0.0,
        high=10.0,
        low_open=True,
    ),
    Parameter(
        "servo",
        str,
        "—",
        "servo law (docs/physics.md, Servo models)",
        "physics",
        _field("servo"),
        "servo",
        choices=lambda: tuple(SERVO_LAWS),
    ),
    Parameter(
        "controller",
        str,
        "—",
        "gait controller",
        "physics",
        _field("controller"),
        "controller",
        choices=lambda: tuple(CONTROLLERS),
    ),
    Parameter(
        "reactive_disable",
        str,
        "—",
        f"pieces of the reactive controller switched off, comma-separated: {', '.join(PIECES)} (docs/reactive.md)",
        "physics",
        lambda s: disabled_text(s.reactive_disable),
    ),
    Parameter(
        "sensing",
        str,
        "—",
        "what a controller senses: ideal foot sensors, foot forces estimated from the joint torques, or (joints) that "
        "without the IMU",
        "physics",
        _field("sensing"),
        "sensing",
        choices=lambda: SENSING_MODES,
    ),
    Parameter(
        "sensor_delay",
        float,
        "s",
        "age of every reading a controller gets (a whole number of physics steps)",
        "physics",
        _field("sensor_delay"),
        "sensor_delay",
        low=0.0,
        high=0.5,
    ),
    Parameter(
        "sensor_noise",
        float,
        "—",
        "sensor noise, in multiples of each sensor's nominal noise (docs/reactive.md)",
        "physics",
        _field("sensor_noise"),
        "sensor_noise",
        low=0.0,
        high=100.0,
    ),
    Parameter(
        "sensor_seed",
        int,
        "—",
        "seed of the sensor noise",
        "physics",
        _field("sensor_seed"),
        "sensor_seed",
        low=0,
        high=2**32 - 1,
    ),
    Parameter(
        "timestep",
        float,
        "s",
        "physics step",
        "physics",
        lambda s: s.physics_timestep,
        "timestep",
        low=1e-5,
        high=0.01,
        default_text="the servo law's: "
        + ", ".join(f"{law.default_timestep * 1000:g} ms {name}" for name, law in SERVO_LAWS.items()),
    ),
    Parameter(
        "settle_time",
        float,
        "s",
        "standing before the gait",
        "physics",
        _field("settle_time"),
        "settle_time",
        low=0.0,
    ),
    Parameter(
        "duration",
        float,
        "s",
        "measured time instead of whole cycles",
        "window",
        _field("duration"),
        "duration",
        low=0.0,
        low_open=True,
    ),
    Parameter(
        "warmup_cycles",
        int,
        "—",
        "gait cycles walked before measuring (0: the paper's protocol)",
        "window",
        _field("warmup_cycles"),
        "warmup_cycles",
        low=0,
    ),
    Parameter("slope_deg", float, "°", "terrain slope:DEG", "terrain shorthand", low=0.0, high=90.0, high_open=True),
    Parameter(
        "rough_height", float, "m", "terrain rough:HEIGHT:SEED", "terrain shorthand", low=0.0, high=1.0, low_open=True
    ),
    Parameter("seed", int, "—", "seed of a rough terrain", "terrain shorthand", low=0, high=2**32 - 1),
]

PARAMETERS: dict[str, Parameter] = {p.name: p for p in _PARAMETERS}


def parameter(name: str) -> Parameter:
    """The parameter of that name; an unknown or renamed name raises with the known ones."""
    if name in RENAMED:
        raise HexgaitError(f"parameter {name!r} is now called {RENAMED[name]!r}")
    if name not in PARAMETERS:
        raise UnknownNameError("parameter", name, PARAMETERS)
    return PARAMETERS[name]


def in_group(group: str) -> list[Parameter]:
    return [p for p in PARAMETERS.values() if p.group == group]


def markdown_table() -> str:
    """The registry as the Markdown table of ``docs/parameters.md``."""
    lines = ["| name | option | unit | default | allowed | meaning |", "| --- | --- | --- | --- | --- | --- |"]
    for p in PARAMETERS.values():
        default = p.default_text or (
            "—" if p.default is None else f"{p.default:g}" if isinstance(p.default, float) else str(p.default)
        )
        option = "—" if p.group == "terrain shorthand" else f"`{p.option}`"
        lines.append(f"| `{p.name}` | {option} | {p.unit} | {default} | {p.allowed()} | {p.meaning} |")
    return "\n".join(lines) + "\n"


def unknown_fields() -> list[str]:
    """The parameters whose settings field does not exist (a misspelt field would silently set nothing)."""
    owners = {"gait": {f.name for f in fields(GaitParameters)}, "": {f.name for f in fields(WalkSettings)}}
    return [
        p.name
        for p in PARAMETERS.values()
        if p.field is not None and p.field.rpartition(".")[2] not in owners[p.field.rpartition(".")[0]]
    ]


if __name__ == "__main__":
    print(markdown_table(), end="")
