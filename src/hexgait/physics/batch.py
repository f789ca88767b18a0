"""Open-loop walks as a batch: what walks must share to be simulated as the worlds of one model (robot, terrain,
servo law, friction, physics step, length), and each walk's start state and commands, as
:func:`~hexgait.physics.simulation.simulate` would run it (MuJoCo Warp's batched worlds, :mod:`hexgait.physics.warp`).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from hexgait.controllers.base import OpenLoopController
from hexgait.controllers.registry import make_controller
from hexgait.description import RobotDescription
from hexgait.physics.model import Scene
from hexgait.physics.simulation import check_sensing, place_standing
from hexgait.settings import WalkSettings


@dataclass(frozen=True)
class BatchKey:
    """What walks must share to be simulated together: the model and the number of ticks and steps."""

    terrain: str
    grid_spacing: float
    servo: str
    friction: float
    timestep: float
    controller: str
    settle_ticks: int
    gait_ticks: int
    steps_per_tick: int


def batch_key(settings: WalkSettings) -> BatchKey:
    return BatchKey(
        settings.terrain.spec,
        settings.terrain.grid_spacing,
        settings.servo,
        settings.friction,
        settings.physics_timestep,
        settings.controller,
        settings.settle_ticks,
        settings.warmup_ticks + settings.walk_ticks,
        settings.steps_per_tick,
    )


@dataclass(frozen=True, eq=False)
class PreparedWalk:
    """A walk of a batch before it runs: MuJoCo's data with the robot set down standing, and the joint targets
    (ticks, 24) and planned contacts (ticks, 6) of every control tick, settling included."""

    data: mujoco.MjData
    targets: np.ndarray
    contacts: np.ndarray


def prepare_walk(robot: RobotDescription, scene: Scene, key: BatchKey, settings: WalkSettings) -> PreparedWalk:
    """The start and the commands of one walk of a batch, as :func:`~hexgait.physics.simulation.simulate` would
    run it; a controller that is not open loop, or a target the robot cannot follow, raises."""
    controller = make_controller(settings.controller, robot, settings.gait, settings.reactive_disable)
    check_sensing(controller, settings)
    if not isinstance(controller, OpenLoopController):
        raise ValueError(f"controller {settings.controller!r} is not open loop: it cannot be batched")
    stance, plan = controller.stance(), controller.plan(key.gait_ticks)
    data = mujoco.MjData(scene.model)
    place_standing(scene, data, stance, settings.heading)
    targets = np.concatenate([np.repeat(stance.q.reshape(1, 24), key.settle_ticks, 0), plan.q.reshape(-1, 24)])
    contacts = np.concatenate([np.ones((key.settle_ticks, 6), bool), plan.contact])
    return PreparedWalk(data, targets, contacts)
