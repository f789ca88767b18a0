"""Many walks in one scene, rolled out together on every core: MuJoCo's multi-threaded ``rollout`` over a batch of
open-loop walks that share a model (robot, terrain, servo law, friction, physics step) and a length.

Each walk of a batch is rolled out from its own start state with its own controls, as one rollout from settling to
its last step — exactly what :func:`~hexgait.physics.simulation.simulate` does in chunks, handing the solver's warm
start from one chunk to the next — so a walk gives bit for bit the same result batched or alone. A walk that
diverges, or a batch in which MuJoCo warned (contacts overflowing, an unstable acceleration), is run again alone, so
that its error is its own.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import rollout

from hexgait import budget
from hexgait.controllers.base import OpenLoopController
from hexgait.controllers.registry import make_controller
from hexgait.description import RobotDescription
from hexgait.physics.model import Scene, build_scene
from hexgait.physics.sensing import recording, state_tick_ends
from hexgait.physics.simulation import _STATE, Simulation, check_sensing, place_standing, simulate
from hexgait.run_statistics import RunStatistics
from hexgait.settings import BYTES_PER_STEP, WalkSettings

_WARNINGS = (mujoco.mjtWarning.mjWARN_CONTACTFULL, mujoco.mjtWarning.mjWARN_CNSTRFULL, mujoco.mjtWarning.mjWARN_BADQACC)
_MAX_SPEED = 1000.0


@dataclass(frozen=True)
class BatchKey:
    """What walks must share to be rolled out together: the model and the number of ticks and steps."""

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


def simulate_batch(
    robot: RobotDescription, walks: Sequence[WalkSettings], nthread: int
) -> list[Simulation | Exception]:
    """Simulate walks of one :class:`BatchKey` together on ``nthread`` threads; each result is the walk's
    :class:`Simulation`, or the exception it raised alone (a refused target, a divergence)."""
    keys = {batch_key(s) for s in walks}
    if len(keys) != 1:
        raise ValueError(f"a batch shares one model and length; these walks have {len(keys)}")
    (key,) = keys
    steps = walks[0].physics_steps
    budget.check(
        f"a batch of {len(walks)} walks, each of {walks[0].describe_length()}",
        memory=len(walks) * steps * BYTES_PER_STEP,
    )
    scene = build_scene(robot, walks[0].terrain, key.servo, key.friction, key.timestep)
    model = scene.model
    results: list[Simulation | Exception | None] = [None] * len(walks)
    members, states, controls, plans = [], [], [], []
    for index, settings in enumerate(walks):
        try:
            walk = prepare_walk(robot, scene, key, settings)
        except Exception as exc:  # the walk's own refusal, as simulate() would raise it
            results[index] = exc
            continue
        state = np.empty(mujoco.mj_stateSize(model, _STATE))
        mujoco.mj_getState(model, walk.data, state, _STATE)
        members.append(index)
        states.append(state)
        controls.append(np.repeat(walk.targets, key.steps_per_tick, axis=0))
        plans.append((walk.targets, walk.contacts))
    if members:
        started = time.perf_counter()
        datas = [mujoco.MjData(model) for _ in range(max(1, nthread))]
        runner = rollout.Rollout(nthread=nthread if nthread > 1 else 0)
        try:
            out_states, sensors = runner.rollout(
                model, datas, np.array(states), np.array(controls), initial_warmstart=np.zeros((len(members), model.nv))
            )
        finally:
            runner.close()
        wall = (time.perf_counter() - started) / len(members)
        warned = any(d.warning[w].number > 0 for d in datas for w in _WARNINGS)
        for j, index in enumerate(members):
            if warned or not _sound(model, out_states[j]):
                results[index] = _alone(robot, walks[index])
                continue
            targets, contacts = plans[j]
            settings = walks[index]
            first_measured = key.settle_ticks + settings.warmup_ticks
            window = slice(first_measured * key.steps_per_tick, None)
            ends = state_tick_ends(scene, datas[0], out_states[j][window], targets[first_measured:])
            measured = recording(
                scene,
                settings.gait.rate,
                settings.warmup_ticks * key.steps_per_tick,
                sensors[j][window],
                out_states[j, :, 1 : 1 + model.nq][window],
                np.repeat(targets, key.steps_per_tick, axis=0)[window],
                np.repeat(contacts, key.steps_per_tick, axis=0)[window],
                ends,
            )
            results[index] = Simulation(measured, RunStatistics(steps * key.timestep, steps, wall), scene, settings)
    return [r if r is not None else RuntimeError("a walk of the batch was not simulated") for r in results]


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


def _sound(model: mujoco.MjModel, states: np.ndarray) -> bool:
    """No non-finite state and no speed a servo or a fall cannot reach."""
    speeds = states[:, 1 + model.nq : 1 + model.nq + model.nv]
    return bool(np.isfinite(states).all() and np.abs(speeds).max() <= _MAX_SPEED)


def _alone(robot: RobotDescription, settings: WalkSettings) -> Simulation | Exception:
    """The walk simulated on its own: its own result, or its own error."""
    try:
        return simulate(robot, settings)
    except Exception as exc:
        return exc
