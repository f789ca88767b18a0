"""The fixed gait algorithm of the paper's Fig. 7, one control tick at a time.

Initialisation puts every foot on its *home* position: on a circle of radius R centred on the body, in the
direction of the leg's mount yaw, at body height h below the body frame (the standing stance). The main loop then
runs at the control rate f. Each leg is in support for β T and in transfer for (1 − β) T (Eq. 14); in support its
foot follows the recursion of Eq. 15; at lift-off (PEP) the elliptic transfer arc to the next touch-down (AEP) is
computed, and followed until touch-down. The AEP is the point from which half a support phase of Eq. 15 leads to
the home position, so every stroke is centred on its home position: after its first step each leg's path repeats
every cycle and, with ω_z = 0, passes through home at mid-support. A leg's first step starts from home, which is
how the robot leaves the standing stance without a jump.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hexgait import budget
from hexgait.description import LEG_NAMES, RobotDescription
from hexgait.errors import GaitError, JointLimitError, UnreachableError
from hexgait.gait.patterns import GaitPattern, named_pattern
from hexgait.gait.stability import stability_margin
from hexgait.gait.trajectory import SupportMotion, TransferArc
from hexgait.kinematics import (
    KNEE_UP,
    LegGeometry,
    MassModel,
    body_to_leg,
    center_of_mass,
    inverse_kinematics,
)

_TICK_TOLERANCE = 1e-9
_BYTES_PER_TICK = 2048  # a tick's samples, targets and stability margin while a trajectory is built (an estimate)


def transfer_duration(support: float, duty_factor: float) -> float:
    """Duration of the transfer phase t for a support phase of duration s, s: Eq. 14."""
    return support * (1.0 - duty_factor) / duty_factor  # Eq. 14


@dataclass(frozen=True)
class GaitParameters:
    """Everything that defines a gait run. Defaults are the paper's (Sec. 4.1).

    ==============  =========  ================  ==================================================
    parameter       unit       default           meaning
    ==============  =========  ================  ==================================================
    pattern         —          wave (β = 5/6)    duty factor and lift-off phases (GaitPattern)
    cycle_time      s          6.0               T = s + t, one full step of every leg
    velocity        m/s        (0.01, 0.0)       body velocity V (x forward, y left), body frame
    yaw_rate        rad/s      0.0               body yaw rate ω_z, positive counter-clockwise
    body_height     m          0.0625            height of the body frame (underside) above ground
    foot_radius     m          0.35              radius R of the circle of home foot positions
    step_height     m          0.025             apex of the transfer ellipse above the ground
    rate            Hz         20.0              control rate f
    solution        —          1                 IK branch: 1 knee up (paper), 2 knee down
    ==============  =========  ================  ==================================================
    """

    pattern: GaitPattern = field(default_factory=lambda: named_pattern("wave"))
    cycle_time: float = 6.0
    velocity: tuple[float, float] = (0.01, 0.0)
    yaw_rate: float = 0.0
    body_height: float = 0.0625
    foot_radius: float = 0.35
    step_height: float = 0.025
    rate: float = 20.0
    solution: int = KNEE_UP

    def __post_init__(self) -> None:
        _require(self.cycle_time > 0.0, f"cycle time {self.cycle_time} s: must be > 0")
        _require(self.rate > 0.0, f"rate {self.rate} Hz: must be > 0")
        _require(self.body_height > 0.0, f"body height {self.body_height} m: must be > 0")
        _require(self.foot_radius > 0.0, f"foot radius {self.foot_radius} m: must be > 0")
        _require(self.step_height >= 0.0, f"step height {self.step_height} m: must be >= 0")
        _require(len(self.velocity) == 2, f"velocity {self.velocity}: need (vx, vy) in m/s")
        values = (
            self.cycle_time,
            self.rate,
            self.body_height,
            self.foot_radius,
            self.step_height,
            self.yaw_rate,
            *self.velocity,
        )
        _require(all(math.isfinite(v) for v in values), "gait parameters must be finite numbers")
        _require(self.solution in (1, 2), f"IK solution {self.solution}: must be 1 or 2")
        ticks = self.cycle_time * self.rate
        _require(
            _whole(ticks),
            f"cycle time {self.cycle_time:g} s × rate {self.rate:g} Hz = {ticks:g} control ticks: "
            "must be a whole number",
        )
        _require(
            _whole(self.pattern.duty_factor * self.ticks_per_cycle),
            f"duty factor {self.pattern.duty_factor:g} × {self.ticks_per_cycle} ticks per cycle = "
            f"{self.pattern.duty_factor * self.ticks_per_cycle:g}: the support phase must last a whole "
            "number of control ticks",
        )
        _require(
            0 < self.support_ticks < self.ticks_per_cycle,
            f"duty factor {self.pattern.duty_factor:g} leaves no support or no transfer tick in a cycle of "
            f"{self.ticks_per_cycle} ticks",
        )
        for leg, phase in zip(LEG_NAMES, self.pattern.liftoff_phase, strict=True):
            _require(
                _whole(phase * self.ticks_per_cycle),
                f"lift-off phase {phase:g} of leg {leg} × {self.ticks_per_cycle} ticks per cycle is not a "
                "whole number of control ticks",
            )

    @property
    def ticks_per_cycle(self) -> int:
        """Control ticks in one cycle, N = T f."""
        return round(self.cycle_time * self.rate)

    @property
    def support_ticks(self) -> int:
        """Ticks of the support phase, s f with s = β T."""
        return round(self.pattern.duty_factor * self.ticks_per_cycle)

    @property
    def transfer_ticks(self) -> int:
        """Ticks of the transfer phase, t f with t from Eq. 14."""
        support = self.support_ticks / self.rate
        return round(transfer_duration(support, self.pattern.duty_factor) * self.rate)

    @property
    def liftoff_ticks(self) -> np.ndarray:
        """The tick of each leg's first lift-off, shape (6,)."""
        return np.array([round(p * self.ticks_per_cycle) for p in self.pattern.liftoff_phase])


@dataclass(frozen=True)
class GaitSample:
    """The targets of one control tick.

    Attributes:
        tick: control tick n; time ``t = n / f``, s.
        t: s.
        contact: whether each leg is in its support phase, shape (6,).
        feet_body: foot targets in the body frame, shape (6, 3), m.
        q: joint targets, shape (6, 4), rad.
    """

    tick: int
    t: float
    contact: np.ndarray
    feet_body: np.ndarray
    q: np.ndarray


@dataclass(frozen=True)
class GaitTrajectory:
    """Many ticks of a gait, stacked: ``t`` (n,), ``contact`` (n, 6), ``feet_body`` (n, 6, 3), ``q`` (n, 6, 4),
    ``stability_margin`` (n,) in m; ``home`` (6, 3) the home foot positions in the body frame."""

    parameters: GaitParameters
    home: np.ndarray
    t: np.ndarray
    contact: np.ndarray
    feet_body: np.ndarray
    q: np.ndarray
    stability_margin: np.ndarray


@dataclass
class _Transfer:
    """A leg's transfer under way: its arc, the ticks since the arc began, and the ticks it lasts."""

    arc: TransferArc
    elapsed: int
    duration: int


class GaitGenerator:
    """Runs the fixed gait for one robot, one control tick at a time (the main loop of the paper's Fig. 7).

    Each leg's phase is state: ``phase[i]`` counts the ticks since leg i's last lift-off (0 … N − 1; the leg is in
    transfer while it is below the transfer's ticks). :meth:`step` advances every leg by one tick, which is the fixed
    gait; a controller reacting to the ground may build on the same pieces and advance legs on events instead.
    """

    def __init__(self, robot: RobotDescription, parameters: GaitParameters | None = None) -> None:
        self.robot = robot
        self.parameters = parameters or GaitParameters()
        self.geometry = LegGeometry.from_robot(robot)
        self.masses = MassModel.from_robot(robot)
        p = self.parameters
        self.support = SupportMotion(np.asarray(p.velocity, dtype=float), p.yaw_rate, p.rate)
        yaw = self.geometry.yaw
        self.home = np.stack(
            [p.foot_radius * np.cos(yaw), p.foot_radius * np.sin(yaw), np.full(6, -p.body_height)], axis=-1
        )
        # Half a support phase of Eq. 15 before home: the touch-down point that centres each stroke on home.
        self.touchdown = self.support.power(self.home, -p.support_ticks / 2.0)
        self.reset()

    def reset(self) -> None:
        """Back to the standing stance at tick 0: each leg at its lift-off phase, every foot at home; the legs
        that start in transfer leave home on an arc that ends on time for their first touch-down."""
        p = self.parameters
        self._tick = 0
        self._feet = self.home.copy()
        self.phase = np.mod(-p.liftoff_ticks, p.ticks_per_cycle)
        self._transfers: list[_Transfer | None] = [None] * 6
        for leg in map(int, np.flatnonzero(self.in_transfer)):
            remaining = int(p.transfer_ticks - self.phase[leg])
            self._transfers[leg] = _Transfer(self._arc(leg, self.home[leg]), 0, remaining)

    @property
    def in_transfer(self) -> np.ndarray:
        """Whether each leg is in its transfer phase now, shape (6,)."""
        return self.phase < self.parameters.transfer_ticks

    def standing_stance(self) -> GaitSample:
        """The stance of the initialisation: every foot at home, every leg in support."""
        return GaitSample(0, 0.0, np.ones(6, dtype=bool), self.home.copy(), self.joint_targets(self.home, 0.0))

    def step(self) -> GaitSample:
        """The targets of the current tick; then advance to the next tick."""
        n = self._tick
        t = n / self.parameters.rate
        sample = GaitSample(n, t, ~self.in_transfer, self._feet.copy(), self.joint_targets(self._feet, t))
        self._advance()
        return sample

    def run(self, cycles: int = 1) -> GaitTrajectory:
        """``cycles`` whole gait cycles from the standing stance, with the static stability margin of each tick."""
        if cycles < 1:
            raise GaitError(f"cycles {cycles}: must be a whole number >= 1")
        ticks = cycles * self.parameters.ticks_per_cycle
        budget.check(f"{cycles:,} gait cycles ({ticks:,} ticks)", memory=ticks * _BYTES_PER_TICK, seconds=ticks * 1e-4)
        contact, feet, q = self.ticks(ticks)
        com = center_of_mass(q, self.geometry, self.masses)
        margin = np.array([stability_margin(c, f[m]) for c, f, m in zip(com, feet, contact, strict=True)])
        return GaitTrajectory(
            parameters=self.parameters,
            home=self.home.copy(),
            t=np.arange(ticks) / self.parameters.rate,
            contact=contact,
            feet_body=feet,
            q=q,
            stability_margin=margin,
        )

    def ticks(self, ticks: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The first ``ticks`` ticks from the standing stance, as :meth:`step` gives them one by one: contacts
        (ticks, 6), foot targets (ticks, 6, 3) m and joint targets (ticks, 6, 4) rad, the inverse kinematics solved
        for all of them at once. Leaves the generator reset."""
        self.reset()
        contact, feet = np.empty((ticks, 6), dtype=bool), np.empty((ticks, 6, 3))
        for n in range(ticks):
            contact[n], feet[n] = ~self.in_transfer, self._feet
            self._advance()
        self.reset()
        try:
            q = inverse_kinematics(body_to_leg(feet, self.geometry), self.geometry, solution=self.parameters.solution)
        except (UnreachableError, JointLimitError):
            for n in range(ticks):  # the first tick that fails names itself, and its time
                self.joint_targets(feet[n], n / self.parameters.rate)
            raise
        return contact, feet, q

    def joint_targets(self, feet_body: np.ndarray, t: float) -> np.ndarray:
        """The IK of foot targets in the body frame, shape (6, 3) → (6, 4) rad; unreachable targets raise, naming
        the time ``t``."""
        points = body_to_leg(feet_body, self.geometry)
        try:
            return inverse_kinematics(points, self.geometry, solution=self.parameters.solution)
        except (UnreachableError, JointLimitError) as exc:
            raise type(exc)(f"at t = {t:.3f} s: {exc}") from None

    def _arc(self, leg: int, liftoff: np.ndarray) -> TransferArc:
        return TransferArc(liftoff, self.touchdown[leg], self.parameters.step_height)

    def _advance(self) -> None:
        p = self.parameters
        self.phase = np.mod(self.phase + 1, p.ticks_per_cycle)
        transfer = self.in_transfer
        for leg in range(6):
            current = self._transfers[leg]
            if not transfer[leg]:
                # Support: Eq. 15; on the first support tick the foot is at its touch-down point.
                self._feet[leg] = self.support.step(self._feet[leg]) if current is None else current.arc.touchdown
                self._transfers[leg] = None
                continue
            if self.phase[leg] == 0:
                # Lift-off: the last step of Eq. 15 lands on the PEP, where the transfer arc starts.
                current = _Transfer(self._arc(leg, self.support.step(self._feet[leg])), 0, p.transfer_ticks)
                self._transfers[leg] = current
            else:
                assert current is not None  # a leg in transfer past its lift-off has its arc
                current.elapsed += 1
            self._feet[leg] = current.arc.at(current.elapsed / current.duration)
        self._tick += 1


def _whole(value: float) -> bool:
    return abs(value - round(value)) <= _TICK_TOLERANCE * max(1.0, abs(value))


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise GaitError(message)
