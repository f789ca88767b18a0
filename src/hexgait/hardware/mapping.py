"""Joint angles ↔ servo ticks, from the robot description: ticks = zero + direction · q · 4096 / 2π
(:data:`hexgait.mx106.TICKS_PER_RAD`); and the check every target passes before it is sent: a finite angle within its
joint's limits, a tick within its servo's."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexgait.description import JOINTS, RobotDescription
from hexgait.errors import HexgaitError
from hexgait.mx106 import TICKS_PER_RAD


class TargetRefused(HexgaitError):  # noqa: N818 - it is a refusal, not a failure
    """A target outside a servo's tick limits: refused before it is sent."""


@dataclass(frozen=True, eq=False)
class ServoMap:
    """The 24 joints' servos, in :data:`hexgait.description.JOINTS` order: IDs, directions, zero ticks, tick limits
    (24, 2), and the joints' own limits (24, 2) rad."""

    ids: np.ndarray
    directions: np.ndarray
    zero_ticks: np.ndarray
    tick_limits: np.ndarray
    joint_limits: np.ndarray

    @classmethod
    def from_robot(cls, robot: RobotDescription) -> ServoMap:
        return cls(
            ids=np.array([i for leg in robot.legs for i in leg.servo_ids]),
            directions=np.array([d for leg in robot.legs for d in leg.directions]),
            zero_ticks=np.array([z for leg in robot.legs for z in leg.zero_ticks]),
            tick_limits=np.array([t for leg in robot.legs for t in leg.tick_limits]),
            joint_limits=robot.joint_limits().reshape(24, 2),
        )

    def outside_joint_limits(self, q: np.ndarray) -> int | None:
        """The first joint of (24,) angles (rad) not a finite angle within its joint's limits; None if all are."""
        outside = ~(np.isfinite(q) & (q >= self.joint_limits[:, 0]) & (q <= self.joint_limits[:, 1]))
        return int(np.argmax(outside)) if np.any(outside) else None

    def targets(self, q: np.ndarray) -> np.ndarray:
        """Goal ticks for one tick's joint targets (24,) rad, checked first: a target that is not a finite angle
        within its joint's limits (the description's ``joint_limits_deg``) is refused, never clamped, and so is one
        outside its servo's tick limits (:meth:`to_ticks`)."""
        q = np.asarray(q, dtype=float)
        low, high = self.joint_limits[:, 0], self.joint_limits[:, 1]
        joint = self.outside_joint_limits(q)
        if joint is not None:
            raise TargetRefused(
                f"joint {JOINTS[joint]} (servo {self.ids[joint]}): target {q[joint]:.4f} rad is outside its joint "
                f"limits [{low[joint]:.4f}, {high[joint]:.4f}] rad; it was not sent"
            )
        return self.to_ticks(q)

    def to_ticks(self, q: np.ndarray) -> np.ndarray:
        """Goal ticks for joint angles of shape (..., 24) rad; any outside its tick limits is refused."""
        ticks = self.zero_ticks + self.directions * np.rint(np.asarray(q) * TICKS_PER_RAD).astype(int)
        outside = (ticks < self.tick_limits[:, 0]) | (ticks > self.tick_limits[:, 1])
        if np.any(outside):
            first = tuple(np.argwhere(outside)[0])
            joint, value = first[-1], ticks[first]
            low, high = self.tick_limits[joint]
            raise TargetRefused(
                f"joint {JOINTS[joint]} (servo {self.ids[joint]}): target {value} ticks is outside its limits "
                f"[{low}, {high}]; it was not sent"
            )
        return ticks

    def to_angles(self, ticks: np.ndarray) -> np.ndarray:
        """Joint angles (rad) of servo readings in ticks, shape (..., 24)."""
        return (np.asarray(ticks, dtype=float) - self.zero_ticks) * self.directions / TICKS_PER_RAD

    def angle(self, joint: int, ticks: float) -> float:
        """The angle (rad) of joint ``joint`` (an index into :data:`~hexgait.description.JOINTS`) at a servo reading,
        fractional ticks too (a shaft between two counts)."""
        return float((ticks - self.zero_ticks[joint]) * self.directions[joint] / TICKS_PER_RAD)

    def reading(self, joint: int, q: float) -> float:
        """The servo reading, in fractional ticks, of joint ``joint`` at angle ``q`` rad."""
        return float(self.zero_ticks[joint] + self.directions[joint] * q * TICKS_PER_RAD)

    def joint_of(self, servo_id: int) -> str:
        return JOINTS[int(np.flatnonzero(self.ids == servo_id)[0])]
