"""The physics walk: a controller driving the MuJoCo model (the paper's Fig. 7 with the fixed gait).

Initialisation places the robot in the controller's standing stance with the feet just above the ground, holds
the stance while it settles, walks ``warmup_cycles`` unmeasured gait cycles (none by default, the paper's
protocol), then the measured window: whole gait cycles or a duration. The servo loops run inside MuJoCo at the
physics rate (native ``dcmotor`` actuators); the controller changes their targets at the control rate.

Two loops, one result:

- an open-loop controller (:class:`~hexgait.controllers.base.OpenLoopController`) plans every tick first — so
  unreachable targets are refused before any physics runs — and MuJoCo's ``rollout`` steps one gait cycle per call;
- any other controller is stepped every control tick, from an :class:`~hexgait.controllers.base.Observation` of the
  sensors at the end of the tick before (one ``rollout`` call per tick).

Both loops hand the warm start of the solver from one call to the next, so a controller gives bit for bit the same
walk in either loop. Between calls the state is checked: a simulation that diverges raises
:class:`DivergenceError`, never returns numbers.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np
from mujoco import rollout

from hexgait import budget
from hexgait.controllers.base import Command, Controller, Observation, OpenLoopController, Plan
from hexgait.controllers.registry import make_controller
from hexgait.description import RobotDescription
from hexgait.errors import HexgaitError
from hexgait.physics.model import Scene, build_scene
from hexgait.physics.sensing import recording, state_tick_ends
from hexgait.physics.sensor_model import SensorModel
from hexgait.recording import Recording
from hexgait.run_statistics import RunStatistics
from hexgait.settings import BYTES_PER_STEP, SECONDS_PER_STEP, WalkSettings
from hexgait.terrain import Terrain

_CLEARANCE = 0.002  # m between the feet and the ground at the start
_MAX_SPEED = 1000.0  # rad/s or m/s: no servo or fall gets near; only a numerical blow-up does
_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


class DivergenceError(HexgaitError):
    """The physics blew up (NaN, exploding speeds or an unstable integration): no results exist."""


@dataclass(frozen=True, eq=False)
class Simulation:
    """A finished physics walk: the recording of its measured window, what it cost, the scene it ran in, and how
    many times each of the controller's reflexes fired (:meth:`~hexgait.controllers.base.Controller.events`)."""

    recording: Recording
    statistics: RunStatistics
    scene: Scene
    settings: WalkSettings
    events: dict[str, int] = field(default_factory=dict)


class PhysicsSession:
    """A robot on its terrain in MuJoCo, advanced a control tick (or a run of ticks) at a time: what the
    simulation, a training environment or a bus emulator step. Use it as a context manager.

    Attributes:
        scene: the compiled model.
        data: MuJoCo's state.
        sensordata: the sensors after the last physics step, (nsensordata,).
    """

    def __init__(self, robot: RobotDescription, settings: WalkSettings) -> None:
        self.settings = settings
        self.steps_per_tick = settings.steps_per_tick
        self.scene = build_scene(robot, settings.terrain, settings.servo, settings.friction, settings.physics_timestep)
        self.data = mujoco.MjData(self.scene.model)
        self.sensordata = self.data.sensordata.copy()
        self.sensors = SensorModel(robot, self.scene, settings)
        self._state = np.empty(mujoco.mj_stateSize(self.scene.model, _STATE))
        self._runner = rollout.Rollout(nthread=0)
        self._scratch = mujoco.MjData(self.scene.model)

    def __enter__(self) -> PhysicsSession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._runner.close()

    def place(self, stance: Command) -> None:
        """Set the robot down in ``stance`` (see :func:`place_standing`)."""
        place_standing(self.scene, self.data, stance, self.settings.heading)
        self.sensordata = self.data.sensordata.copy()
        self.sensors.record(self.sensordata[None])

    def advance(self, targets: np.ndarray, first_tick: int) -> tuple[np.ndarray, np.ndarray]:
        """Hold each row of ``targets`` (ticks, 24) rad for a control tick; ``first_tick`` (counted from the start of
        settling) dates errors. Returns the sensordata (steps, nsensordata) and qpos (steps, nq) of every physics
        step; a state that diverges raises :class:`DivergenceError`."""
        sensors, states = self._rollout(targets, first_tick)
        return sensors, states[:, 1 : 1 + self.scene.model.nq]

    def advance_measured(self, targets: np.ndarray, first_tick: int) -> Advanced:
        """:meth:`advance`, and the joint torques and speeds at each tick's end (:func:`~.sensing.tick_ends`)."""
        sensors, states = self._rollout(targets, first_tick)
        tau, omega = state_tick_ends(self.scene, self._scratch, states, targets)
        return Advanced(sensors, states[:, 1 : 1 + self.scene.model.nq], tau, omega)

    def _rollout(self, targets: np.ndarray, first_tick: int) -> tuple[np.ndarray, np.ndarray]:
        """The sensordata and full physics states of every step holding ``targets``; the state ends there."""
        model, data = self.scene.model, self.data
        control = np.repeat(targets, self.steps_per_tick, axis=0)[None]
        mujoco.mj_getState(model, data, self._state, _STATE)
        states, sensors = self._runner.rollout(
            model, data, self._state, control, initial_warmstart=data.qacc_warmstart[None]
        )
        mujoco.mj_setState(model, data, states[0, -1], _STATE)
        _check_divergence(model, data, states[0], first_tick, self.steps_per_tick, self.settings.gait.rate)
        self.sensordata = sensors[0, -1].copy()
        self.sensors.record(sensors[0])
        return sensors[0], states[0]

    def observe(self, tick: int) -> Observation:
        """What the robot senses now, dated ``tick`` (counted from the start of the gait), as the settings' sensor
        model tells it (:mod:`hexgait.physics.sensor_model`)."""
        return self.sensors.observe(tick)


@dataclass(frozen=True, eq=False)
class Advanced:
    """What :meth:`PhysicsSession.advance_measured` gives: every step's sensordata (steps, nsensordata) and qpos
    (steps, nq), and the joint torques and speeds at each tick's end, still under its targets (ticks, 24)."""

    sensordata: np.ndarray
    qpos: np.ndarray
    tau_tick_end: np.ndarray
    omega_tick_end: np.ndarray


Chunk = Callable[["PhysicsSession", int, np.ndarray, np.ndarray, np.ndarray], None]
"""Called after each rollout: (session, first tick counted from settling, targets (ticks, 24), sensordata, qpos)."""


def simulate(
    robot: RobotDescription,
    settings: WalkSettings | None = None,
    controller: Controller | None = None,
    progress: Callable[[float], None] | None = None,
    on_chunk: Chunk | None = None,
    chunk_ticks: int | None = None,
) -> Simulation:
    """Stand the robot on the terrain, let it settle, and walk it with ``controller`` (default: the one the
    settings name, for their gait; a controller given walks its own gait, which replaces the settings');
    ``progress`` is called with the fraction of simulated time done, ``on_chunk`` with each rollout's data (a live
    view); ``chunk_ticks`` bounds a rollout's length (which changes nothing of the walk: the solver's warm start
    passes from one rollout to the next)."""
    settings = settings or WalkSettings()
    if controller is None:
        controller = make_controller(settings.controller, robot, settings.gait, settings.reactive_disable)
    else:
        settings = replace(settings, gait=controller.gait)
    check_sensing(controller, settings)
    gait = settings.gait
    walk_ticks, settle_ticks, steps = settings.walk_ticks, settings.settle_ticks, settings.steps_per_tick
    gait_ticks = settings.warmup_ticks + walk_ticks
    if walk_ticks < 1:
        raise HexgaitError("a walk needs at least one control tick: raise --cycles or --duration")
    if settings.warmup_cycles < 0:
        raise HexgaitError(f"warm-up cycles {settings.warmup_cycles}: must be a whole number >= 0")
    total_steps = (settle_ticks + gait_ticks) * steps
    budget.check(
        f"a walk of {settings.describe_length()}",
        memory=total_steps * BYTES_PER_STEP,
        seconds=total_steps * SECONDS_PER_STEP,
    )
    stance = controller.stance()
    plan = controller.plan(gait_ticks) if isinstance(controller, OpenLoopController) else None
    controller.reset()

    sensordata, qpos, targets, planned, tau_end, omega_end = [], [], [], [], [], []
    total_ticks = settle_ticks + gait_ticks
    started = time.perf_counter()
    with PhysicsSession(robot, settings) as session:
        session.place(stance)
        for first, commands in _chunks(controller, plan, stance, settle_ticks, gait_ticks, session, chunk_ticks):
            q = np.stack([c.q.reshape(24) for c in commands])
            chunk = session.advance_measured(q, first)
            if on_chunk is not None:
                on_chunk(session, first, q, chunk.sensordata, chunk.qpos)
            sensordata.append(chunk.sensordata)
            qpos.append(chunk.qpos)
            tau_end.append(chunk.tau_tick_end)
            omega_end.append(chunk.omega_tick_end)
            targets.append(q)
            planned.append(np.stack([c.contact for c in commands]))
            if progress is not None:
                progress(min(1.0, (first + len(commands)) / total_ticks))
    wall = time.perf_counter() - started

    first_measured = settle_ticks + settings.warmup_ticks
    window = slice(first_measured * steps, None)
    measured = recording(
        session.scene,
        gait.rate,
        settings.warmup_ticks * steps,
        np.concatenate(sensordata)[window],
        np.concatenate(qpos)[window],
        np.repeat(np.concatenate(targets), steps, axis=0)[window],
        np.repeat(np.concatenate(planned), steps, axis=0)[window],
        (np.concatenate(tau_end)[first_measured:], np.concatenate(omega_end)[first_measured:]),
    )
    statistics = RunStatistics(total_ticks * steps * session.scene.timestep, total_ticks * steps, wall)
    return Simulation(measured, statistics, session.scene, settings, controller.events())


def check_sensing(controller: Controller, settings: WalkSettings) -> None:
    """An open-loop controller senses nothing: sensor settings other than the ideal ones would change nothing, so
    they are refused."""
    if isinstance(controller, OpenLoopController) and not settings.senses_ideally:
        raise HexgaitError(
            f"sensing {settings.sensing}, sensor delay {settings.sensor_delay:g} s, noise {settings.sensor_noise:g}: "
            f"the {settings.controller} controller is open loop and senses nothing; give controller reactive"
        )


def _chunks(
    controller: Controller,
    plan: Plan | None,
    stance: Command,
    settle_ticks: int,
    gait_ticks: int,
    session: PhysicsSession,
    chunk_ticks: int | None,
) -> Iterator[tuple[int, list[Command]]]:
    """(first tick, commands) of each rollout call: the settling, then a gait cycle (at most ``chunk_ticks``) at a
    time from a plan, or a tick at a time from the controller, observing the sensors of the tick before."""
    cycle = min(controller.gait.ticks_per_cycle, chunk_ticks or controller.gait.ticks_per_cycle)
    for first in range(0, settle_ticks, cycle):
        yield first, [stance] * min(cycle, settle_ticks - first)
    if plan is not None:
        for first in range(0, gait_ticks, cycle):
            last = min(first + cycle, gait_ticks)
            yield (
                settle_ticks + first,
                [Command(plan.q[k], plan.contact[k], plan.feet_body[k]) for k in range(first, last)],
            )
        return
    for tick in range(gait_ticks):
        yield settle_ticks + tick, [controller.step(session.observe(tick))]


def start_orientation(terrain: Terrain, heading: float) -> np.ndarray:
    """The body's starting orientation: level on the terrain's mean surface, yawed by ``heading``. (3, 3)."""
    c, s = math.cos(heading), math.sin(heading)
    yaw = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    p = -terrain.slope  # pitch about world y that tilts the body's z onto the slope normal
    pitch = np.array([[math.cos(p), 0.0, math.sin(p)], [0.0, 1.0, 0.0], [-math.sin(p), 0.0, math.cos(p)]])
    return pitch @ yaw


def standing_keyframe(scene: Scene, stance: Command, heading: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The (qpos, ctrl) of the robot standing in ``stance`` on the scene's terrain at the start of a walk."""
    data = mujoco.MjData(scene.model)
    place_standing(scene, data, stance, heading)
    return data.qpos.copy(), data.ctrl.copy()


def place_standing(scene: Scene, data: mujoco.MjData, stance: Command, heading: float) -> None:
    """Put the robot in ``stance``, the feet just above the ground, the body level on the terrain's mean surface."""
    terrain = scene.terrain
    rotation = start_orientation(terrain, heading)
    if terrain.boxes is not None:
        # Lift the body until every home foot's ball is above the highest box within its radius.
        feet = (rotation @ stance.feet_body.T).T
        radius = max(leg.foot_radius for leg in scene.robot.legs)
        ground = float(np.max(terrain.highest_box_near(feet[:, 0], feet[:, 1], radius)))
        position = np.array([0.0, 0.0, ground - float(np.min(feet[:, 2])) + _CLEARANCE])
    elif terrain.heights is None:
        lowest = -float(np.min(stance.feet_body[:, 2]))  # the body above its lowest foot
        position = terrain.normal * (lowest + _CLEARANCE)
    else:
        # Lift the body until every home foot is above the highest grid corner around it.
        feet = (rotation @ stance.feet_body.T).T
        _check_footprint(terrain, feet)
        spacing = terrain.grid_spacing
        corners = [(dx, dy) for dx in (-spacing, 0.0, spacing) for dy in (-spacing, 0.0, spacing)]
        ground = max(float(np.max(terrain.height_at(feet[:, 0] + dx, feet[:, 1] + dy))) for dx, dy in corners)
        position = np.array([0.0, 0.0, ground - float(np.min(feet[:, 2])) + _CLEARANCE])
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, rotation.ravel())
    data.qpos[:3] = position
    data.qpos[3:7] = quat
    data.qpos[scene.qpos_index] = stance.q.ravel()
    data.ctrl[:] = stance.q.ravel()
    mujoco.mj_forward(scene.model, data)


def _check_footprint(terrain: Terrain, feet: np.ndarray) -> None:
    """A heightfield must hold the robot's feet with a grid cell to spare around them."""
    half_x, half_y = terrain.half_extent
    reach_x, reach_y = np.abs(feet[:, 0]).max() + terrain.grid_spacing, np.abs(feet[:, 1]).max() + terrain.grid_spacing
    if reach_x > half_x or reach_y > half_y:
        raise HexgaitError(
            f"terrain {terrain.spec!r} is {2 * half_x:.2f} × {2 * half_y:.2f} m, smaller than the robot's footprint: "
            f"its feet stand within {2 * reach_x:.2f} × {2 * reach_y:.2f} m (a grid cell included); give a larger "
            "heightmap or a larger --grid-spacing"
        )


def _check_divergence(
    model: mujoco.MjModel, data: mujoco.MjData, states: np.ndarray, first_tick: int, steps: int, rate: float
) -> None:
    speeds = states[:, 1 + model.nq : 1 + model.nq + model.nv]
    if any(
        data.warning[w].number > 0 for w in (mujoco.mjtWarning.mjWARN_CONTACTFULL, mujoco.mjtWarning.mjWARN_CNSTRFULL)
    ):
        raise DivergenceError(
            f"near t = {(first_tick + len(states) / steps) / rate:.3f} s MuJoCo ran out of memory for contacts and "
            "dropped some: the results would be wrong (a terrain too fine for the feet, or the robot buried in it)"
        )
    bad_acc = data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0
    finite = np.isfinite(states).all(axis=1)
    fast = np.abs(speeds).max(axis=1) > _MAX_SPEED
    if bad_acc or not finite.all() or fast.any():
        broken = np.flatnonzero(~finite | fast)
        step = int(broken[0]) if len(broken) else len(states) - 1
        t = (first_tick + step / steps) / rate
        reason = (
            "an unstable acceleration"
            if bad_acc
            else "a non-finite state"
            if not finite.all()
            else (f"a speed above {_MAX_SPEED:g}")
        )
        raise DivergenceError(
            f"simulation diverged near t = {t:.3f} s (counted from the start of settling): {reason}; "
            "try a smaller --timestep"
        )
