"""The robot description: the single source of truth for geometry, masses, limits and servos.

A robot is a folder (see ``robots/eye_on_juliet/``): ``robot.toml``, validated on load, a ``README.md`` that gives
the provenance of every number, and a ``CHANGELOG.md``. Lengths are in metres, masses in kilograms; angles are
written in degrees in the file, under keys that say so (``yaw_deg``, ``joint_limits_deg``), and converted to radians
here. Every number must be finite and within a physical range. Everything downstream — kinematics, the servo laws,
the physics model, the hardware driver — is derived from the :class:`RobotDescription` this module returns.

Frames: the body frame has its origin at the centre of the body's underside, x forward, y left, z up; the
*body height* of a gait is the height of this origin above the ground. Each leg frame has its origin on the coxa
axis at the leg's mount, x along the leg at q1 = 0 (the mount's yaw), z up.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from hexgait.errors import RobotDescriptionError

LEG_NAMES: tuple[str, ...] = ("LF", "LM", "LR", "RF", "RM", "RR")
"""The six legs, left/right × front/middle/rear, in the order every per-leg array uses."""

JOINT_NAMES: tuple[str, ...] = ("coxa", "femur", "tibia", "tarsus")
"""The four joints of a leg, from the body to the foot; joint k drives the link of the same name."""


def joint_name(leg: str, joint: str) -> str:
    """Name of a joint (in the MuJoCo model, the URDF and the servo map), e.g. ``LF_femur``."""
    return f"{leg}_{joint}"


JOINTS: tuple[str, ...] = tuple(joint_name(leg, joint) for leg in LEG_NAMES for joint in JOINT_NAMES)
"""The 24 joints in the order of every per-joint array: legs in LEG_NAMES order, joints coxa to tarsus."""

_ROBOTS_DIR = Path(__file__).parent / "robots"
ROBOT_FILE = "robot.toml"  # the description inside a robot's folder


class _Section(BaseModel):
    """A table of the file: unknown keys are refused with the list of known ones."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    @model_validator(mode="before")
    @classmethod
    def _refuse_unknown_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            unknown = sorted(set(data) - set(cls.model_fields))
            if unknown:
                known = ", ".join(cls.model_fields)
                raise ValueError(f"unknown key {unknown[0]!r}; known keys: {known}")
        return data


_FINITE: dict[str, Any] = {"strict": True, "allow_inf_nan": False}  # a TOML integer or float: no bool, no inf/nan

Whole = Annotated[int, Field(strict=True)]
# Lengths from 1 mm to 10 m and masses from 0.1 g to 1000 kg: below them no part of a walking robot is made (a link
# of 1e-300 m or a bracket of 1e-300 kg is a typo, and gives MuJoCo inertias it cannot integrate), above them none
# is carried on servo-driven legs.
LengthM = Annotated[float, Field(ge=1e-3, le=10.0, **_FINITE)]
MassKg = Annotated[float, Field(ge=1e-4, le=1000.0, **_FINITE)]
Coordinate = Annotated[float, Field(ge=-10.0, le=10.0, **_FINITE)]
AngleDeg = Annotated[float, Field(ge=-360.0, le=360.0, **_FINITE)]
YawDeg = Annotated[float, Field(ge=-180.0, le=180.0, **_FINITE)]
ServoSize = Annotated[float, Field(ge=1e-3, le=1.0, **_FINITE)]  # m: 1 mm to 1 m, as lengths
GearRatio = Annotated[float, Field(ge=1.0, le=1e4, **_FINITE)]
Volts = Annotated[float, Field(gt=0.0, le=1000.0, **_FINITE)]
TorqueNm = Annotated[float, Field(gt=0.0, le=1000.0, **_FINITE)]
Amperes = Annotated[float, Field(ge=1e-3, le=1000.0, **_FINITE)]
Rpm = Annotated[float, Field(gt=0.0, le=1e5, **_FINITE)]
RotorInertia = Annotated[float, Field(gt=0.0, le=1e-2, **_FINITE)]  # kg·m² at the motor shaft
FrictionNm = Annotated[float, Field(ge=0.0, le=100.0, **_FINITE)]
Gain = Annotated[float, Field(ge=0.0, le=1e9, **_FINITE)]


class BodySection(_Section):
    """The body, modelled as a box whose underside centre is the body frame origin."""

    mass: MassKg
    length: LengthM
    width: LengthM
    height: LengthM


AngleRangeDeg = tuple[AngleDeg, AngleDeg]


class JointLimitsSection(_Section):
    """Joint limits in degrees, as ``[low, high]`` pairs, in the project's joint convention."""

    coxa: AngleRangeDeg
    femur: AngleRangeDeg
    tibia: AngleRangeDeg
    tarsus: AngleRangeDeg

    @model_validator(mode="after")
    def _ordered_and_bounded(self) -> JointLimitsSection:
        for joint in JOINT_NAMES:
            low, high = getattr(self, joint)
            if not -180.0 <= low < high <= 180.0:
                raise ValueError(f"{joint} = [{low}, {high}]: need -180 <= low < high <= 180 (degrees)")
        return self


class LinkMassSection(_Section):
    """Mass of each link's structure (brackets, tubes, foot), servos excluded, in kg."""

    coxa: MassKg
    femur: MassKg
    tibia: MassKg
    tarsus: MassKg


TickRange = tuple[Whole, Whole]


class LegTemplateSection(_Section):
    """What every leg has unless its own entry overrides it. ``directions`` (+1 or -1), ``zero_ticks`` (the encoder
    reading at q = 0) and ``tick_limits`` map each joint to its servo, coxa to tarsus (4096 ticks a turn)."""

    coxa: LengthM
    femur: LengthM
    tibia: LengthM
    tarsus: LengthM
    foot_radius: LengthM
    link_radius: LengthM
    link_mass: LinkMassSection
    joint_limits_deg: JointLimitsSection
    directions: tuple[Whole, Whole, Whole, Whole]
    zero_ticks: tuple[Whole, Whole, Whole, Whole]
    tick_limits: tuple[TickRange, TickRange, TickRange, TickRange]

    @model_validator(mode="after")
    def _servo_mapping(self) -> LegTemplateSection:
        _check_mapping(self.directions, self.zero_ticks, self.tick_limits)
        return self


def _check_mapping(
    directions: tuple[int, ...], zero_ticks: tuple[int, ...], tick_limits: tuple[TickRange, ...]
) -> None:
    for joint, direction, zero, (low, high) in zip(JOINT_NAMES, directions, zero_ticks, tick_limits, strict=True):
        if direction not in (1, -1):
            raise ValueError(f"directions: {joint} = {direction}: must be 1 or -1")
        if not 0 <= low < high <= 4095:
            raise ValueError(f"tick_limits: {joint} = [{low}, {high}]: need 0 <= low < high <= 4095")
        if not low <= zero <= high:
            raise ValueError(f"zero_ticks: {joint} = {zero}: must lie within its tick limits [{low}, {high}]")


class MountSection(_Section):
    """Where a leg's coxa axis meets the body, in the body frame, and the leg's yaw at q1 = 0."""

    x: Coordinate
    y: Coordinate
    z: Coordinate
    yaw_deg: YawDeg


class LegSection(_Section):
    """One leg: its name, mount and servo IDs, and optionally its own lengths, masses, limits or servo mapping
    (each servo's zero offset is its own: measure it per leg)."""

    name: Literal["LF", "LM", "LR", "RF", "RM", "RR"]
    mount: MountSection
    servo_ids: tuple[Whole, Whole, Whole, Whole]
    coxa: LengthM | None = None
    femur: LengthM | None = None
    tibia: LengthM | None = None
    tarsus: LengthM | None = None
    link_mass: LinkMassSection | None = None
    joint_limits_deg: JointLimitsSection | None = None
    directions: tuple[Whole, Whole, Whole, Whole] | None = None
    zero_ticks: tuple[Whole, Whole, Whole, Whole] | None = None
    tick_limits: tuple[TickRange, TickRange, TickRange, TickRange] | None = None


class ServoSection(_Section):
    """The servo every joint uses: its datasheet, and the torque and speed limits it is run at."""

    model: str
    mass: MassKg
    size: tuple[ServoSize, ServoSize, ServoSize]
    gear_ratio: GearRatio
    voltage: Volts
    stall_torque: TorqueNm
    stall_current: Amperes
    no_load_speed_rpm: Rpm
    rotor_inertia: RotorInertia
    friction: FrictionNm
    torque_limit: TorqueNm
    speed_limit_rpm: Rpm

    @model_validator(mode="after")
    def _limits_within_the_datasheet(self) -> ServoSection:
        if self.torque_limit > self.stall_torque:
            raise ValueError(
                f"torque_limit = {self.torque_limit}: a servo cannot exceed its stall torque ({self.stall_torque} N·m)"
            )
        if self.speed_limit_rpm > self.no_load_speed_rpm:
            raise ValueError(
                f"speed_limit_rpm = {self.speed_limit_rpm}: a servo cannot exceed its no-load speed "
                f"({self.no_load_speed_rpm} rpm)"
            )
        return self


class RobotFile(_Section):
    """The whole description file."""

    name: str
    body: BodySection
    servo: ServoSection
    servo_laws: dict[str, dict[str, Gain]]
    leg: LegTemplateSection
    legs: list[LegSection]

    @model_validator(mode="after")
    def _unique_servo_ids(self) -> RobotFile:
        ids = [i for leg in self.legs for i in leg.servo_ids]
        bad = sorted({i for i in ids if not 0 <= i <= 252})
        if bad:
            raise ValueError(f"servo_ids: {bad[0]} is not a Dynamixel ID; use 0 to 252")
        repeated = sorted({i for i in ids if ids.count(i) > 1})
        if repeated:
            raise ValueError(f"servo_ids: {repeated} used by more than one joint; every servo needs its own ID")
        return self

    @model_validator(mode="after")
    def _six_named_legs(self) -> RobotFile:
        names = [leg.name for leg in self.legs]
        missing = [n for n in LEG_NAMES if n not in names]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if missing or repeated:
            raise ValueError(
                f"legs = {names}: need each of {', '.join(LEG_NAMES)} exactly once"
                + (f"; missing {', '.join(missing)}" if missing else "")
                + (f"; repeated {', '.join(repeated)}" if repeated else "")
            )
        return self


@dataclass(frozen=True)
class Mount:
    """A leg mount in the body frame: position (m) and yaw of the leg at q1 = 0 (rad)."""

    x: float
    y: float
    z: float
    yaw: float


@dataclass(frozen=True)
class Leg:
    """One resolved leg. Lengths in m, masses in kg, ``joint_limits`` shape (4, 2) in rad."""

    name: str
    mount: Mount
    coxa: float
    femur: float
    tibia: float
    tarsus: float
    foot_radius: float
    link_radius: float
    link_mass: tuple[float, float, float, float]
    joint_limits: tuple[tuple[float, float], ...]
    servo_ids: tuple[int, int, int, int]
    directions: tuple[int, int, int, int]
    zero_ticks: tuple[int, int, int, int]
    tick_limits: tuple[tuple[int, int], ...]

    @property
    def lengths(self) -> tuple[float, float, float, float]:
        """Link lengths (coxa, femur, tibia, tarsus) in m."""
        return (self.coxa, self.femur, self.tibia, self.tarsus)


@dataclass(frozen=True)
class Body:
    """The body box: mass (kg) and size (m); its frame origin is the centre of its underside."""

    mass: float
    length: float
    width: float
    height: float


@dataclass(frozen=True)
class Servo:
    """The joint servo: its datasheet and its limits, in SI units (N·m, rad/s, V, A, kg·m²)."""

    model: str
    mass: float
    size: tuple[float, float, float]
    gear_ratio: float
    voltage: float
    stall_torque: float
    stall_current: float
    no_load_speed: float
    rotor_inertia: float
    friction: float
    torque_limit: float
    speed_limit: float

    @property
    def torque_constant(self) -> float:
        """Kt at the output shaft, N·m/A: stall torque over stall current."""
        return self.stall_torque / self.stall_current

    @property
    def back_emf_constant(self) -> float:
        """Ke at the output shaft, V·s/rad: supply voltage over no-load speed."""
        return self.voltage / self.no_load_speed

    @property
    def resistance(self) -> float:
        """Winding resistance, Ω: supply voltage over stall current."""
        return self.voltage / self.stall_current

    @property
    def armature(self) -> float:
        """Rotor inertia reflected to the output shaft, kg·m²: J_rotor N²."""
        return self.rotor_inertia * self.gear_ratio**2


@dataclass(frozen=True)
class RobotDescription:
    """A validated robot: body, servo, the gains of each servo law (law name → gain name → value, checked by the
    law when it is used), and the six legs in :data:`LEG_NAMES` order. ``source`` is the ``robot.toml`` read and
    ``text`` its content (so that a recording can carry the robot it was made with)."""

    name: str
    body: Body
    servo: Servo
    servo_laws: dict[str, dict[str, float]]
    legs: tuple[Leg, ...]
    source: Path | None = None
    text: str = ""

    @property
    def provenance(self) -> Path | None:
        """The README beside the description, which says where every number comes from (None if absent)."""
        if self.source is None:
            return None
        readme = self.source.parent / "README.md"
        return readme if readme.is_file() else None

    @property
    def mass(self) -> float:
        """Total mass in kg: body, links and the four servos of every leg."""
        legs = sum(sum(leg.link_mass) + len(JOINT_NAMES) * self.servo.mass for leg in self.legs)
        return self.body.mass + legs

    def joint_limits(self) -> np.ndarray:
        """Joint limits of all legs, shape (6, 4, 2), in rad."""
        return np.array([leg.joint_limits for leg in self.legs], dtype=float)


def default_robot_path() -> Path:
    """The description shipped with hexgait: an approximation of the paper's robot (its ``robot.toml``)."""
    return _ROBOTS_DIR / "eye_on_juliet" / ROBOT_FILE


def robot_file(path: str | Path | None = None) -> Path:
    """The ``robot.toml`` a path names: the file itself, or the one in a robot's folder; ``None`` is the default."""
    path = Path(path) if path is not None else default_robot_path()
    return path / ROBOT_FILE if path.is_dir() else path


def load_robot(path: str | Path | None = None) -> RobotDescription:
    """Read and validate a robot description: a robot's folder or its ``robot.toml``; ``None`` loads
    :func:`default_robot_path`."""
    folder = Path(path) if path is not None else None
    path = robot_file(path)
    if folder is not None and folder.is_dir() and not path.is_file():
        raise RobotDescriptionError(f"robot folder {str(folder)!r} has no {ROBOT_FILE}")
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RobotDescriptionError(f"robot file {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise RobotDescriptionError(f"robot file {str(path)!r} is a directory") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotDescriptionError(f"robot file {str(path)!r} cannot be read: {exc}") from None
    return parse_robot(text, path)


def parse_robot(text: str, source: Path) -> RobotDescription:
    """Validate a description given as TOML text; ``source`` names it in errors (and is kept as its source)."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise RobotDescriptionError(f"{source}: not valid TOML: {exc}") from None
    try:
        parsed = RobotFile.model_validate(raw)
    except ValidationError as exc:
        raise RobotDescriptionError(f"{source}: {_first_problem(exc)}") from None
    return _resolve(parsed, source, text)


def _first_problem(exc: ValidationError) -> str:
    """The first validation problem as `key.path = value: what is allowed`."""
    problem = exc.errors(include_url=False)[0]
    where = "".join(f"[{part}]" if isinstance(part, int) else f".{part}" for part in problem["loc"])
    where = where.lstrip(".")
    message = problem["msg"].removeprefix("Value error, ")
    if problem["type"] == "missing":
        return f"{where}: required key is missing"
    if problem["type"] == "value_error" or not where:
        return f"{where}: {message}" if where else message
    return f"{where} = {problem['input']!r}: {message}"


def _resolve(parsed: RobotFile, source: Path, text: str) -> RobotDescription:
    by_name: dict[str, LegSection] = {leg.name: leg for leg in parsed.legs}
    template = parsed.leg
    legs = []
    for name in LEG_NAMES:
        entry = by_name[name]
        limits = entry.joint_limits_deg or template.joint_limits_deg
        masses = entry.link_mass or template.link_mass
        directions = entry.directions or template.directions
        zero_ticks = entry.zero_ticks or template.zero_ticks
        tick_limits = entry.tick_limits or template.tick_limits
        try:
            _check_mapping(directions, zero_ticks, tick_limits)
        except ValueError as exc:
            raise RobotDescriptionError(f"{source}: legs {name}: {exc}") from None
        legs.append(
            Leg(
                name=name,
                mount=Mount(
                    x=entry.mount.x,
                    y=entry.mount.y,
                    z=entry.mount.z,
                    yaw=math.radians(entry.mount.yaw_deg),
                ),
                coxa=entry.coxa or template.coxa,
                femur=entry.femur or template.femur,
                tibia=entry.tibia or template.tibia,
                tarsus=entry.tarsus or template.tarsus,
                foot_radius=template.foot_radius,
                link_radius=template.link_radius,
                servo_ids=entry.servo_ids,
                directions=directions,
                zero_ticks=zero_ticks,
                tick_limits=tick_limits,
                link_mass=tuple(getattr(masses, j) for j in JOINT_NAMES),
                joint_limits=tuple(
                    (math.radians(getattr(limits, j)[0]), math.radians(getattr(limits, j)[1])) for j in JOINT_NAMES
                ),
            )
        )
    servo = parsed.servo
    rpm = 2.0 * math.pi / 60.0
    return RobotDescription(
        name=parsed.name,
        body=Body(**parsed.body.model_dump()),
        servo=Servo(
            **servo.model_dump(exclude={"speed_limit_rpm", "no_load_speed_rpm"}),
            speed_limit=servo.speed_limit_rpm * rpm,
            no_load_speed=servo.no_load_speed_rpm * rpm,
        ),
        servo_laws={law: dict(gains) for law, gains in parsed.servo_laws.items()},
        legs=tuple(legs),
        source=source,
        text=text,
    )
