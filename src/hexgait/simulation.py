"""The physics walk: the fixed gait of the paper's Fig. 7 driving the MuJoCo model.

Initialisation places the robot in its standing stance with the feet just above the ground at their home
positions, holds the stance while it settles, walks ``warmup_cycles`` unmeasured gait cycles (none by default, the
paper's protocol: its measured cycle is the entry from the standing stance), then runs the measured main loop for
whole gait cycles or a duration. The gait
is open loop, so the targets of every control tick are known before the physics starts; MuJoCo's ``rollout`` then
steps the physics one chunk (a gait cycle) per call, holding each tick's joint targets for its physics steps, with
the servo loops running inside MuJoCo. Between chunks the state is checked: a simulation that diverges raises
:class:`DivergenceError`, never returns numbers.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np
from mujoco import rollout

from hexgait.description import LEG_NAMES, RobotDescription
from hexgait.errors import HexgaitError
from hexgait.gait import GaitGenerator, GaitParameters
from hexgait.metrics import Metrics, compute_metrics
from hexgait.model import JOINTS, Scene, build_scene
from hexgait.servo import check_servo_model
from hexgait.terrain import Terrain, parse_terrain

DEFAULT_TIMESTEPS = {"coppeliasim": 0.00025, "mx106": 0.002}  # s, from the convergence study in docs/physics.md
DEFAULT_SETTLE_TIME = 1.0  # s of standing before the gait starts
_CLEARANCE = 0.002  # m between the feet and the ground at the start
_MAX_SPEED = 1000.0  # rad/s or m/s: no servo or fall gets near; only a numerical blow-up does
_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


class DivergenceError(HexgaitError):
    """The physics blew up (NaN, exploding speeds or an unstable integration): no results exist."""


@dataclass(frozen=True)
class WalkSettings:
    """Everything a walk needs besides the robot. Defaults are the paper's.

    ==============  ======  ==================  ====================================================
    parameter       unit    default             meaning
    ==============  ======  ==================  ====================================================
    gait            —       GaitParameters()    gait and stance (wave, 10 mm/s, T = 6 s, h = 62.5 mm)
    terrain         —       flat                the ground (:mod:`hexgait.terrain`)
    servo_model     —       coppeliasim         ``coppeliasim`` or ``mx106`` (:mod:`hexgait.servo`)
    friction        —       1.0                 Coulomb friction μ, robot on ground
    timestep        s       per servo model     physics step; None: 0.25 ms coppeliasim, 2 ms mx106
    cycles          —       1                   gait cycles measured (ignored if duration is set)
    duration        s       None                measured time instead of whole cycles
    warmup_cycles   —       0                   gait cycles walked before the measured window
    heading         rad     0.0                 start heading; on a slope 0 faces uphill
    settle_time     s       1.0                 standing time before the gait starts
    ==============  ======  ==================  ====================================================
    """

    gait: GaitParameters = field(default_factory=GaitParameters)
    terrain: Terrain = field(default_factory=lambda: parse_terrain("flat"))
    servo_model: str = "coppeliasim"
    friction: float = 1.0
    timestep: float | None = None
    cycles: int = 1
    duration: float | None = None
    warmup_cycles: int = 0
    heading: float = 0.0
    settle_time: float = DEFAULT_SETTLE_TIME

    @property
    def physics_timestep(self) -> float:
        """The physics step: the one given, or the servo model's default."""
        if self.timestep is not None:
            return self.timestep
        return DEFAULT_TIMESTEPS[check_servo_model(self.servo_model)]

    @property
    def walk_ticks(self) -> int:
        """Control ticks of the measured walk."""
        rate = self.gait.rate
        if self.duration is None:
            return self.cycles * self.gait.ticks_per_cycle
        return _whole_ticks(self.duration * rate, f"duration {self.duration:g} s × rate {rate:g} Hz")

    @property
    def warmup_ticks(self) -> int:
        """Control ticks walked before the measured window."""
        return self.warmup_cycles * self.gait.ticks_per_cycle

    @property
    def settle_ticks(self) -> int:
        """Control ticks of standing before the walk."""
        rate = self.gait.rate
        return _whole_ticks(self.settle_time * rate, f"settle time {self.settle_time:g} s × rate {rate:g} Hz")

    @property
    def steps_per_tick(self) -> int:
        """Physics steps in one control tick."""
        return _whole_ticks(
            1.0 / (self.gait.rate * self.physics_timestep),
            f"control period 1/{self.gait.rate:g} Hz over timestep {self.physics_timestep:g} s",
        )


@dataclass(frozen=True, eq=False)
class Recording:
    """The time series of a walk at the physics rate, measured window only. Shapes: n physics steps.

    Attributes:
        t: time since the gait started (the warm-up cycles included), (n,), s.
        q, omega, tau, q_target: joint angle (rad), speed (rad/s), torque (N·m), target (rad), (n, 24).
        power: mechanical power τ ω of each motor, (n, 24), W.
        body_pos: body frame origin in the world, (n, 3), m; body_quat: its orientation (w, x, y, z), (n, 4).
        com: centre of mass, (n, 3), m.
        foot_force: normal force on each foot (touch sensor), (n, 6), N; foot_pos: foot tips, (n, 6, 3), m.
        foot_contact_force: each foot's ground contact force in its contact frame (normal, two tangential),
            (n, 6, 3), N.
        contact_planned: whether each leg is in its support phase, (n, 6).
        self_contacts, body_ground_contacts: number of robot–robot and body–ground contacts, (n,).
        qpos: MuJoCo's full qpos, (n, nq), for replay and video.
    """

    t: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    tau: np.ndarray
    q_target: np.ndarray
    power: np.ndarray
    body_pos: np.ndarray
    body_quat: np.ndarray
    com: np.ndarray
    foot_force: np.ndarray
    foot_pos: np.ndarray
    foot_contact_force: np.ndarray
    contact_planned: np.ndarray
    self_contacts: np.ndarray
    body_ground_contacts: np.ndarray
    qpos: np.ndarray


@dataclass(frozen=True, eq=False)
class WalkResult:
    """A finished walk: its metrics, its recording, and the scene it ran in."""

    metrics: Metrics
    recording: Recording
    scene: Scene
    settings: WalkSettings


def simulate_walk(
    robot: RobotDescription,
    settings: WalkSettings | None = None,
    progress: Callable[[float], None] | None = None,
) -> WalkResult:
    """Stand the robot on the terrain, let it settle, walk the gait, and measure it.

    ``progress`` is called with the fraction of simulated time done after each chunk. Parameters the robot cannot
    follow (a foot out of reach, a joint limit) are refused before any physics runs.
    """
    settings = settings or WalkSettings()
    gait = settings.gait
    walk_ticks, settle_ticks, steps = settings.walk_ticks, settings.settle_ticks, settings.steps_per_tick
    warmup_ticks = settings.warmup_ticks
    if walk_ticks < 1:
        raise HexgaitError("a walk needs at least one control tick: raise --cycles or --duration")
    if settings.warmup_cycles < 0:
        raise HexgaitError(f"warm-up cycles {settings.warmup_cycles}: must be a whole number >= 0")
    generator = GaitGenerator(robot, gait)
    stance = generator.standing_stance()
    # refuses unreachable targets before simulating
    samples = [generator.step() for _ in range(warmup_ticks + walk_ticks)]
    targets = np.concatenate([np.repeat(stance.q.reshape(1, 24), settle_ticks, 0), [s.q.ravel() for s in samples]])
    planned = np.concatenate([np.ones((settle_ticks, 6), bool), [s.contact for s in samples]])

    scene = build_scene(robot, settings.terrain, settings.servo_model, settings.friction, settings.physics_timestep)
    model = scene.model
    data = mujoco.MjData(model)
    _place_standing(scene, data, stance.q, gait.body_height, settings.heading, generator.home)

    total_ticks = len(targets)
    chunks = [(0, settle_ticks)] * (settle_ticks > 0) + [
        (first, min(first + gait.ticks_per_cycle, total_ticks))
        for first in range(settle_ticks, total_ticks, gait.ticks_per_cycle)
    ]
    state = np.empty(mujoco.mj_stateSize(model, _STATE))
    sensordata, qpos = [], []
    started = time.perf_counter()
    for first, last in chunks:
        chunk = targets[first:last]
        control = np.repeat(chunk, steps, axis=0)[None]
        mujoco.mj_getState(model, data, state, _STATE)
        states, sensors = rollout.rollout(model, data, state, control, initial_warmstart=data.qacc_warmstart[None])
        mujoco.mj_setState(model, data, states[0, -1], _STATE)
        _check_divergence(model, data, states[0], first, steps, gait.rate)
        sensordata.append(sensors[0])
        qpos.append(states[0, :, 1 : 1 + model.nq])
        if progress is not None:
            progress(min(1.0, (first + len(chunk)) / total_ticks))
    wall = time.perf_counter() - started

    window = slice((settle_ticks + warmup_ticks) * steps, None)
    sensordata_all = np.concatenate(sensordata)[window]
    recording = _recording(
        scene,
        warmup_ticks * steps,
        sensordata_all,
        np.concatenate(qpos)[window],
        np.repeat(targets, steps, axis=0)[window],
        np.repeat(planned, steps, axis=0)[window],
    )
    metrics = compute_metrics(
        scene,
        recording,
        gait,
        steps_per_tick=steps,
        wall_time=wall,
        total_steps=total_ticks * steps,
    )
    return WalkResult(metrics=metrics, recording=recording, scene=scene, settings=settings)


def start_orientation(terrain: Terrain, heading: float) -> np.ndarray:
    """The body's starting orientation: level on the terrain's mean surface, yawed by ``heading``. (3, 3)."""
    c, s = math.cos(heading), math.sin(heading)
    yaw = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    p = -terrain.slope  # pitch about world y that tilts the body's z onto the slope normal
    pitch = np.array([[math.cos(p), 0.0, math.sin(p)], [0.0, 1.0, 0.0], [-math.sin(p), 0.0, math.cos(p)]])
    return pitch @ yaw


def standing_keyframe(scene: Scene, gait: GaitParameters, heading: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The (qpos, ctrl) of the robot standing on the scene's terrain at the start of a walk."""
    generator = GaitGenerator(scene.robot, gait)
    stance = generator.standing_stance()
    data = mujoco.MjData(scene.model)
    _place_standing(scene, data, stance.q, gait.body_height, heading, generator.home)
    return data.qpos.copy(), data.ctrl.copy()


def _place_standing(
    scene: Scene, data: mujoco.MjData, q: np.ndarray, body_height: float, heading: float, home: np.ndarray
) -> None:
    terrain = scene.terrain
    rotation = start_orientation(terrain, heading)
    if terrain.heights is None:
        position = terrain.normal * (body_height + _CLEARANCE)
    else:
        # Lift the body until every home foot is above the highest grid corner around it.
        feet = (rotation @ home.T).T
        spacing = terrain.grid_spacing
        corners = [(dx, dy) for dx in (-spacing, 0.0, spacing) for dy in (-spacing, 0.0, spacing)]
        ground = max(float(np.max(terrain.height_at(feet[:, 0] + dx, feet[:, 1] + dy))) for dx, dy in corners)
        position = np.array([0.0, 0.0, ground - float(np.min(feet[:, 2])) + _CLEARANCE])
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, rotation.ravel())
    data.qpos[:3] = position
    data.qpos[3:7] = quat
    data.qpos[scene.qpos_index] = q.ravel()
    data.ctrl[:] = q.ravel()
    mujoco.mj_forward(scene.model, data)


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


def _recording(
    scene: Scene, first_step: int, sensordata: np.ndarray, qpos: np.ndarray, q_target: np.ndarray, planned: np.ndarray
) -> Recording:
    """The measured window's recording; ``first_step`` is the number of gait steps before it (the warm-up)."""

    def stack(prefix: str, names: tuple[str, ...]) -> np.ndarray:
        return np.stack([scene.sensor(sensordata, f"{prefix}_{name}") for name in names], axis=1)

    tau = stack("tau", JOINTS)[..., 0]
    omega = stack("omega", JOINTS)[..., 0]
    steps = len(sensordata)
    return Recording(
        t=np.arange(first_step + 1, first_step + steps + 1) * scene.timestep,
        q=stack("q", JOINTS)[..., 0],
        omega=omega,
        tau=tau,
        q_target=q_target,
        power=tau * omega,
        body_pos=scene.sensor(sensordata, "torso_pos"),
        body_quat=scene.sensor(sensordata, "torso_quat"),
        com=scene.sensor(sensordata, "com"),
        foot_force=stack("touch", LEG_NAMES)[..., 0],
        foot_pos=stack("tip", LEG_NAMES),
        foot_contact_force=stack("grf", LEG_NAMES),
        contact_planned=planned,
        self_contacts=scene.sensor(sensordata, "self_contacts")[..., 0],
        body_ground_contacts=scene.sensor(sensordata, "body_ground_contacts")[..., 0],
        qpos=qpos,
    )


def _whole_ticks(value: float, what: str) -> int:
    ticks = round(value)
    if abs(value - ticks) > 1e-9 * max(1.0, abs(value)) or ticks < 0:
        raise HexgaitError(f"{what} = {value:g}: must be a whole number of steps")
    return ticks
