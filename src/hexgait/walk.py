"""A walk, simulated and measured: the physics (:mod:`hexgait.physics.simulation`) then the metrics
(:mod:`hexgait.metrics`) of its recording. What the command line's ``walk``, the sweeps and the studies run."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from hexgait.controllers.base import Controller
from hexgait.description import RobotDescription
from hexgait.metrics import Metrics, compute_metrics
from hexgait.physics.model import Scene
from hexgait.physics.simulation import Chunk, simulate
from hexgait.recording import Recording
from hexgait.run_statistics import RunStatistics
from hexgait.settings import WalkSettings


@dataclass(frozen=True, eq=False)
class WalkResult:
    """A finished walk: its metrics, its recording, what it cost, the scene it ran in, its settings, and how many
    times each reflex of its controller fired."""

    metrics: Metrics
    recording: Recording
    statistics: RunStatistics
    scene: Scene
    settings: WalkSettings
    events: dict[str, int] = field(default_factory=dict)

    def reflexes(self) -> dict[str, int]:
        """The reflex counts as flat columns, ``reflex_NAME``: none for a controller without reflexes."""
        return {f"reflex_{name}": count for name, count in self.events.items()}

    def summary(self) -> dict[str, Any]:
        """The metrics, the run statistics, the measured window's warm-up and the reflex counts: the document of
        `walk --json`."""
        return {
            **self.metrics.as_dict(),
            **self.statistics.as_dict(),
            "warmup_cycles": self.settings.warmup_cycles,
            **self.reflexes(),
        }


def simulate_walk(
    robot: RobotDescription,
    settings: WalkSettings | None = None,
    controller: Controller | None = None,
    progress: Callable[[float], None] | None = None,
    on_chunk: Chunk | None = None,
    chunk_ticks: int | None = None,
) -> WalkResult:
    """Stand the robot on the terrain, let it settle, walk it, and measure it (see
    :func:`hexgait.physics.simulation.simulate`, which also explains ``on_chunk`` and ``chunk_ticks``). Parameters
    the robot cannot follow (a foot out of reach, a joint limit) are refused before any physics runs."""
    simulation = simulate(robot, settings, controller, progress, on_chunk, chunk_ticks)
    metrics = compute_metrics(simulation.recording, robot, simulation.settings.gait)
    return WalkResult(
        metrics, simulation.recording, simulation.statistics, simulation.scene, simulation.settings, simulation.events
    )
