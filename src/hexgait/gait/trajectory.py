"""The two pieces of a foot's path in the body frame: the support recursion (Eq. 15) and the transfer ellipse."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class SupportMotion:
    """One control tick of the support phase, the recursion of Eq. 15:

        P^{k+1} = R_z(−ω_z / f) (P^k − V / f)

    For a body moving at planar velocity V and yaw rate ω_z (both in the body frame), a foot fixed on the
    ground moves at −V and turns at −ω_z in the body frame. The paper writes R_z(ω_z / f) for the rotation of the
    frame; applied to the foot's coordinates that is the rotation by −ω_z / f written here, so that a positive
    ω_z turns the robot counter-clockwise seen from above.

    Attributes:
        velocity: V, shape (2,), m/s.
        yaw_rate: ω_z, rad/s.
        rate: control rate f, Hz.
    """

    velocity: np.ndarray
    yaw_rate: float
    rate: float

    def step(self, points: np.ndarray) -> np.ndarray:
        """Eq. 15 applied once to points of shape (..., 3), m; z is unchanged."""
        return self._apply(points, *self._one_tick)

    def power(self, points: np.ndarray, ticks: float) -> np.ndarray:
        """Eq. 15 applied ``ticks`` times (any real number, negative runs it backwards), shape (..., 3).

        In complex form one tick is z ↦ e^{iθ} (z − v) with θ = −ω_z / f and v = V / f, whose k-th power is

            z_k = e^{ikθ} z − v e^{i(k+1)θ/2} sin(kθ/2) / sin(θ/2),

        exact for fractional and negative k and well-behaved as θ → 0, where the ratio of sines tends to k.
        """
        return self._apply(points, *self._coefficients(ticks))

    def _coefficients(self, ticks: float) -> tuple[complex, complex]:
        """(e^{ikθ}, v e^{i(k+1)θ/2} sin(kθ/2) / sin(θ/2)) for k = ``ticks``."""
        v = complex(*(np.asarray(self.velocity, dtype=float) / self.rate))
        theta = -self.yaw_rate / self.rate
        turns = ticks if theta == 0.0 else np.sin(ticks * theta / 2.0) / np.sin(theta / 2.0)
        return np.exp(1j * ticks * theta), v * np.exp(1j * (ticks + 1.0) * theta / 2.0) * turns

    @cached_property
    def _one_tick(self) -> tuple[complex, complex]:
        """:meth:`_coefficients` of one tick, which the gait applies at every tick of every foot in support."""
        return self._coefficients(1.0)

    @staticmethod
    def _apply(points: np.ndarray, rotation: complex, shift: complex) -> np.ndarray:
        points = np.asarray(points, dtype=float)
        moved = rotation * (points[..., 0] + 1j * points[..., 1]) - shift
        result = points.copy()
        result[..., 0], result[..., 1] = moved.real, moved.imag
        return result


@dataclass(frozen=True)
class TransferArc:
    """The transfer phase: half an ellipse in the vertical plane through lift-off (PEP) and touch-down (AEP).

    The ellipse is centred between the two points, its horizontal semi-axis half their distance and its vertical
    semi-axis the step height. The eccentric angle runs uniformly from π to 0, so the foot leaves and meets the
    ground vertically with zero horizontal speed.

    Attributes:
        liftoff: PEP in the body frame, shape (3,), m.
        touchdown: AEP in the body frame, shape (3,), m.
        step_height: apex height above the straight line between them, m.
    """

    liftoff: np.ndarray
    touchdown: np.ndarray
    step_height: float

    def at(self, fraction: float | np.ndarray) -> np.ndarray:
        """Position at ``fraction`` ∈ [0, 1] of the transfer, shape (..., 3), m."""
        fraction = np.asarray(fraction, dtype=float)[..., None]
        eccentric = np.pi * (1.0 - fraction)
        center = 0.5 * (self.liftoff + self.touchdown)
        half_chord = 0.5 * (self.touchdown - self.liftoff)
        lift = np.array([0.0, 0.0, self.step_height])
        return center + np.cos(eccentric) * half_chord + np.sin(eccentric) * lift

    def landing(self, fraction: float, reach: float) -> np.ndarray:
        """Position at ``fraction`` ∈ [0, 1] of a transfer that is over its touch-down point from ``reach`` ∈ (0, 1]
        of it on and comes straight down: :meth:`at`'s horizontal motion done by then, its height kept, shape (3,),
        m. A foot that meets the ground early then meets it with no horizontal speed."""
        position = self.at(min(1.0, fraction / reach))
        position[2] = self.at(fraction)[2]
        return position


def eased_in(fraction: float, share: float) -> float:
    """The share of its path a transfer's foot has covered at ``fraction`` ∈ [0, 1] of its time when it starts from
    rest: uniformly accelerated over the first ``share`` ∈ [0, 1) of the time, then at a constant pace, its path
    done at the time's end (a share of 0 leaves the time as it is)."""
    if fraction < share:
        return fraction * (fraction / share) / (2.0 - share)
    return (2.0 * fraction - share) / (2.0 - share)
