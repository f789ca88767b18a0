"""The controller seam: what a controller is given each tick, what it returns, and the protocol it follows."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from hexgait.gait import GaitParameters


@dataclass(frozen=True, eq=False)
class Observation:
    """What the robot senses at the start of a control tick. Shapes in LEG_NAMES × JOINT_NAMES order.

    Attributes:
        tick: the control tick, counted from the start of the gait.
        t: time since the start of the gait, s.
        q: joint angles, (6, 4), rad.
        omega: joint speeds, (6, 4), rad/s.
        tau: joint torques (on hardware: estimated from the servos' load or current), (6, 4), N·m.
        foot_force: normal force on each foot, (6,), N; None where the robot has no foot sensors.
        orientation: the body's orientation in the world (w, x, y, z), (4,); None without an IMU.
        angular_rate: the body's angular velocity in the body frame, (3,), rad/s; None without an IMU.
    """

    tick: int
    t: float
    q: np.ndarray
    omega: np.ndarray
    tau: np.ndarray
    foot_force: np.ndarray | None = None
    orientation: np.ndarray | None = None
    angular_rate: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class Command:
    """What a controller asks for one tick: joint targets (6, 4) rad, the planned contact of each leg (6,) (True in
    its support phase), and the foot targets in the body frame (6, 3) m."""

    q: np.ndarray
    contact: np.ndarray
    feet_body: np.ndarray


@dataclass(frozen=True, eq=False)
class Plan:
    """Every command of an open-loop run, stacked: ``q`` (n, 6, 4) rad, ``contact`` (n, 6), ``feet_body``
    (n, 6, 3) m."""

    q: np.ndarray
    contact: np.ndarray
    feet_body: np.ndarray

    def __len__(self) -> int:
        return len(self.q)


class Controller(ABC):
    """A gait controller at a fixed control rate.

    The robot is set down in :meth:`stance` and holds it while it settles; then, from :meth:`reset`, every tick's
    targets come from :meth:`step`.
    """

    gait: GaitParameters

    @property
    def rate(self) -> float:
        """The control rate, Hz."""
        return self.gait.rate

    @abstractmethod
    def stance(self) -> Command:
        """The standing stance: every leg in support, the feet at their home positions."""

    @abstractmethod
    def reset(self) -> None:
        """Back to the start of the gait, at tick 0."""

    @abstractmethod
    def step(self, observation: Observation) -> Command:
        """The targets of this tick, from what the robot senses; then advance to the next tick."""

    def events(self) -> dict[str, int]:
        """How many times each of its reflexes fired since :meth:`reset`, by name; none for a controller without
        reflexes."""
        return {}


class OpenLoopController(Controller):
    """A controller whose targets do not depend on what the robot senses: all of them are known in advance."""

    @abstractmethod
    def plan(self, ticks: int) -> Plan:
        """The commands of ``ticks`` ticks from the start of the gait (it resets first); refuses unreachable targets
        before any of them is sent."""
