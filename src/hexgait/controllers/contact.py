"""Touch-down and lift-off detection: a foot's normal force through a hysteresis (a Schmitt trigger), so that a
force hovering near one threshold does not make the contact chatter."""

from __future__ import annotations

import numpy as np


class ContactDetector:
    """Each foot's contact: made when its normal force rises to ``touchdown`` N, broken when it falls to
    ``liftoff`` N (< ``touchdown``), held in between.

    Attributes:
        touchdown: the force that makes a contact, N.
        liftoff: the force that breaks it, N.
        contact: each foot's contact now, (6,).
    """

    def __init__(self, touchdown: float, liftoff: float) -> None:
        if not 0.0 <= liftoff < touchdown:
            raise ValueError(f"lift-off force {liftoff} N must be >= 0 and below the touch-down force {touchdown} N")
        self.touchdown, self.liftoff = touchdown, liftoff
        self.contact = np.ones(6, dtype=bool)

    def reset(self, contact: bool = True) -> None:
        """Every foot in contact (the robot standing), or none."""
        self.contact[:] = contact

    def update(self, force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Take this tick's normal forces (6,) N; returns the feet that touched down and those that lifted off."""
        made = ~self.contact & (force >= self.touchdown)
        broken = self.contact & (force <= self.liftoff)
        self.contact = (self.contact | made) & ~broken
        return made, broken
