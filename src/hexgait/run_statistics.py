"""What a run cost the computer: simulated time, physics steps and wall-clock time. Not metrics of the robot: kept
apart from them, so that comparing two runs' metrics needs no filtering."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class RunStatistics:
    """What the run cost: simulated time and physics steps (settling and warm-up included), and wall-clock time.
    These measure the computer as much as the robot; they are not metrics."""

    sim_time_s: float
    physics_steps: int
    wall_time_s: float

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else math.inf

    def as_dict(self) -> dict[str, float]:
        return {
            "sim_time_s": self.sim_time_s,
            "physics_steps": self.physics_steps,
            "wall_time_s": self.wall_time_s,
            "real_time_factor": self.real_time_factor,
        }
