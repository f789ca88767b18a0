"""Everything a walk needs besides the robot, as plain data: :class:`WalkSettings`. Parsed from named parameters by
:mod:`hexgait.scenario`; run by the physics (:mod:`hexgait.physics.simulation`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from hexgait import budget
from hexgait.errors import HexgaitError
from hexgait.gait import GaitParameters
from hexgait.servos.registry import servo_law_class
from hexgait.terrain import Terrain, parse_terrain

DEFAULT_SETTLE_TIME = 1.0  # s of standing before the gait starts
SENSING_MODES = ("ideal", "estimated", "joints")
"""Where a controller's foot forces come from: the feet's own sensors, or the joint torques (docs/reactive.md)."""

BYTES_PER_STEP = 4096  # recorded sensors, qpos and targets of one physics step, and their copies (an estimate)
SECONDS_PER_STEP = 50e-6  # wall time of one physics step on one core (measured: 46–49 µs)


@dataclass(frozen=True)
class WalkSettings:
    """Everything a walk needs besides the robot. Defaults are the paper's.

    ================  ======  ==================  ====================================================
    field             unit    default             meaning
    ================  ======  ==================  ====================================================
    gait              —       GaitParameters()    gait and stance (wave, 10 mm/s, T = 6 s, h = 62.5 mm)
    terrain           —       flat                the ground (:mod:`hexgait.terrain`)
    servo             —       coppeliasim         the servo law (:mod:`hexgait.servos`)
    controller        —       fixed               the controller (:mod:`hexgait.controllers`)
    reactive_disable  —       none                pieces of the reactive controller switched off
    sensing           —       ideal               foot forces: ideal sensors, or estimated from the torques, also
                                                  without the IMU (``joints``)
    sensor_delay      s       0.0                 age of every reading a controller gets
    sensor_noise      —       0.0                 sensor noise, in multiples of each sensor's nominal noise
    sensor_seed       —       0                   seed of the sensor noise
    friction          —       1.0                 Coulomb friction μ, robot on ground
    timestep          s       None                physics step; None: the servo law's default
    cycles            —       1                   gait cycles measured (ignored if duration is set)
    duration          s       None                measured time instead of whole cycles
    warmup_cycles     —       0                   gait cycles walked before the measured window
    heading           rad     0.0                 start heading; on a slope 0 faces uphill
    settle_time       s       1.0                 standing time before the gait starts
    ================  ======  ==================  ====================================================
    """

    gait: GaitParameters = field(default_factory=GaitParameters)
    terrain: Terrain = field(default_factory=lambda: parse_terrain("flat"))
    servo: str = "coppeliasim"
    controller: str = "fixed"
    reactive_disable: frozenset[str] = frozenset()
    sensing: str = "ideal"
    sensor_delay: float = 0.0
    sensor_noise: float = 0.0
    sensor_seed: int = 0
    friction: float = 1.0
    timestep: float | None = None
    cycles: int = 1
    duration: float | None = None
    warmup_cycles: int = 0
    heading: float = 0.0
    settle_time: float = DEFAULT_SETTLE_TIME

    @property
    def physics_timestep(self) -> float:
        """The physics step: the one given, or the servo law's default."""
        if self.timestep is not None:
            return self.timestep
        return servo_law_class(self.servo).default_timestep

    @property
    def walk_ticks(self) -> int:
        """Control ticks of the measured walk."""
        rate = self.gait.rate
        if self.duration is None:
            return self.cycles * self.gait.ticks_per_cycle
        return whole_ticks(self.duration * rate, f"duration {self.duration:g} s × rate {rate:g} Hz")

    @property
    def warmup_ticks(self) -> int:
        """Control ticks walked before the measured window."""
        return self.warmup_cycles * self.gait.ticks_per_cycle

    @property
    def settle_ticks(self) -> int:
        """Control ticks of standing before the walk."""
        rate = self.gait.rate
        return whole_ticks(self.settle_time * rate, f"settle time {self.settle_time:g} s × rate {rate:g} Hz")

    @property
    def senses_ideally(self) -> bool:
        """Whether a controller is told the simulation's own sensors: ideal foot sensors, no delay, no noise."""
        return self.sensing == "ideal" and self.sensor_delay == 0.0 and self.sensor_noise == 0.0

    @property
    def estimates_foot_forces(self) -> bool:
        """Whether a controller's foot forces are estimated from the joint torques (no foot sensors)."""
        return self.sensing in ("estimated", "joints")

    @property
    def senses_imu(self) -> bool:
        """Whether a controller is told the body's orientation and angular rate (every sensing but ``joints``)."""
        return self.sensing != "joints"

    @property
    def physics_steps(self) -> int:
        """Physics steps of the whole walk: settling, warm-up and the measured window."""
        return (self.settle_ticks + self.warmup_ticks + self.walk_ticks) * self.steps_per_tick

    def describe_length(self) -> str:
        """What makes the walk as long as it is, for a refusal: "1 s settle time, 0 warm-up cycles and 2 measured
        cycles (260 control ticks, 13,000 physics steps)"."""
        measured = _count(self.cycles, "measured cycle") if self.duration is None else f"{self.duration:g} s duration"
        ticks = self.settle_ticks + self.warmup_ticks + self.walk_ticks
        return (
            f"{self.settle_time:g} s settle time, {_count(self.warmup_cycles, 'warm-up cycle')} and {measured} "
            f"({ticks:,} control ticks, {self.physics_steps:,} physics steps)"
        )

    @property
    def steps_per_tick(self) -> int:
        """Physics steps in one control tick."""
        return whole_ticks(
            1.0 / (self.gait.rate * self.physics_timestep),
            f"control period 1/{self.gait.rate:g} Hz over timestep {self.physics_timestep:g} s",
        )


def _count(n: int, what: str) -> str:
    return f"{n:,} {what}" + "s" * (n != 1)


def check_walk_budget(settings: WalkSettings, what: str = "a walk") -> None:
    """Refuse, before it starts, a walk that would need more memory than is free or an absurd time
    (:func:`hexgait.budget.check`); the message is ``what`` followed by the walk's length."""
    steps = settings.physics_steps
    budget.check(
        f"{what} of {settings.describe_length()}", memory=steps * BYTES_PER_STEP, seconds=steps * SECONDS_PER_STEP
    )


def whole_ticks(value: float, what: str) -> int:
    """``value`` as a whole number of steps; anything else is refused, naming ``what``."""
    ticks = round(value)
    if abs(value - ticks) > 1e-9 * max(1.0, abs(value)) or ticks < 0:
        raise HexgaitError(f"{what} = {value:g}: must be a whole number of steps")
    return ticks
