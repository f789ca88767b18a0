"""``hexgait/Hexapod-v0``: the hexapod on its terrain in MuJoCo as a Gymnasium environment, one step a control tick.

## Description
The robot of the robot description stands on the terrain, settles in its standing stance, then walks: every step
is one control tick (1/f, 50 ms at the default 20 Hz) of ``steps_per_tick`` physics steps, with the servo loops
running inside MuJoCo as in ``hexgait walk``. Each tick a base controller from the controller registry (default
``fixed``, the paper's gait) is handed the :class:`~hexgait.controllers.base.Observation` of the sensors and
returns its :class:`~hexgait.controllers.base.Command`. In ``residual`` mode the action adds bounded offsets to the
command's joint targets; in ``joints`` mode the action is the joint targets. A residual of zero walks
``hexgait walk``'s walk, bit for bit.

## Action space
``residual`` (default): ``Box(-1, 1, (24,), float32)``; joint j's target is the base command's plus
``residual_bound · a_j`` rad (actions outside [-1, 1] are clipped). ``joints``: ``Box(low, high, (24,), float32)``
with the joint limits of the robot description, rad; the action is the joint targets. Either way the targets are
clipped to the joint limits. The 24 entries are in ``LEG_NAMES × JOINT_NAMES`` order: LF coxa, femur, tibia,
tarsus, then LM, LR, RF, RM, RR.

| Num   | Action (residual mode)                        | Min | Max | Unit                        |
| ----- | --------------------------------------------- | --- | --- | --------------------------- |
| 0–23  | offset of each joint target from the command  | -1  | 1   | × ``residual_bound`` rad    |

| Num   | Action (joints mode)                          | Min               | Max               | Unit |
| ----- | --------------------------------------------- | ----------------- | ----------------- | ---- |
| 0–23  | joint target                                  | lower joint limit | upper joint limit | rad  |

## Observation space
``Box(-inf, inf, (117,), float64)``, from the controller seam's :class:`~hexgait.controllers.base.Observation`
at the start of the tick (the sensors after the last physics step), then the base controller's command for the
tick and the gait's clock; ``observation_structure`` gives each part's size. Joints in the action's order, legs in
``LEG_NAMES`` order.

| Num     | Observation                                                               | Unit  |
| ------- | ------------------------------------------------------------------------- | ----- |
| 0–23    | joint angles ``q``                                                        | rad   |
| 24–47   | joint speeds ``omega``                                                    | rad/s |
| 48–71   | joint torques ``tau``                                                     | N·m   |
| 72–77   | normal force on each foot ``foot_force``                                  | N     |
| 78–81   | body orientation in the world, quaternion (w, x, y, z)                    | —     |
| 82–84   | body angular velocity in the body frame (gyro)                            | rad/s |
| 85–108  | the base controller's joint targets for this tick                         | rad   |
| 109–114 | the base controller's planned contact of each leg (1 support, 0 transfer) | —     |
| 115–116 | gait clock: sin and cos of 2π n / N (tick n, N ticks per gait cycle)      | —     |

## Rewards
reward = ``progress_weight`` · progress − ``energy_weight`` · energy − ``fall_weight`` · fall, each term over the
tick and defined as :mod:`hexgait.metrics` defines the walk's metrics, so that an episode's undiscounted return is
``progress_weight · distance_m − energy_weight · energy_j − fall_weight · fell`` of the episode's metrics:

- *progress* (m): the body's displacement along the commanded direction (the gait's velocity, or the body's x axis
  if it is zero) as the body faced at the start of the episode — summed, ``distance_m``;
- *energy* (J): Σ over the tick's physics steps and the 24 motors of |τ ω| dt — summed, ``energy_j``;
- *fall* (1 on the tick the robot falls, else 0): the body touched the ground (the ``body_ground_contacts`` sensor,
  at every physics step) or tilts more than 45° from the terrain normal (at the end of the tick) — the metrics'
  ``fell``.

``info`` holds each term (``reward_progress``, ``reward_energy``, ``reward_fall``, with their signs), the tick's
``progress_m`` and ``energy_j``, ``fell``, the body's ``x_position`` and ``y_position`` (m, world) and the tick.

## Starting state and the seed
Each reset builds the scene afresh (a new MuJoCo state: nothing of an earlier episode carries over), sets the robot
down in the controller's standing stance with every joint angle perturbed by U(−``reset_noise_scale``,
``reset_noise_scale``) rad, holds that perturbed stance for the settling time (1 s by default), then starts the
gait at tick 0. The random generator of ``reset(seed=…)`` draws, in this order: the terrain's seed, where the
terrain string holds ``{seed}`` (``rough:0.05:{seed}``: a new rough patch every episode, whereas ``rough:0.05:7``,
or ``rough:0.05`` with seed 0 as ``--terrain`` reads it, is the same patch every episode), then the 24 stance
perturbations. Nothing else is random: the same seed and actions give the same episode bit for bit.
``reset(options={"terrain_seed": k})`` sets the ``{seed}`` of that episode instead of drawing it.

## Episode end
Terminated on a fall (see Rewards). Truncated by the time limit, 400 steps (20 s at 20 Hz), that
``gymnasium.make`` adds (``max_episode_steps`` changes it). A physics that blows up (a wild ``joints`` policy can
make it) raises :class:`~hexgait.physics.simulation.DivergenceError`: it never returns numbers.

## Arguments
``gymnasium.make("hexgait/Hexapod-v0", terrain="rough:0.05:{seed}", action_mode="residual", ...)``

| parameter             | default        | meaning                                                                   |
| --------------------- | -------------- | ------------------------------------------------------------------------- |
| ``terrain``           | ``"flat"``     | the ground, as ``--terrain`` writes it; a ``{seed}`` in it is drawn       |
| ``action_mode``       | ``"residual"`` | ``residual`` (offsets to the base command) or ``joints`` (the targets)    |
| ``controller``        | ``"fixed"``    | the base controller: a name in ``hexgait.controllers.registry``           |
| ``servo``             | ``"mx106"``    | the servo law (below)                                                     |
| ``walk``              | None           | any other named walk parameter, a mapping (below)                         |
| ``residual_bound``    | 0.1            | largest joint offset of a residual action, rad                            |
| ``progress_weight``   | 100            | weight of the progress term, 1/m                                          |
| ``energy_weight``     | 0.1            | weight of the energy term, 1/J                                            |
| ``fall_weight``       | 10             | weight of the fall term                                                   |
| ``reset_noise_scale`` | 0.01           | half-width of the uniform perturbation of the stance's joint angles, rad  |
| ``record``            | False          | keep the episode's time series (:meth:`HexapodEnv.episode_recording`)     |
| ``robot``             | None           | a robot file (str or path); None: the bundled robot                       |
| ``render_mode``       | None           | ``human`` (MuJoCo's viewer, on a display), ``rgb_array``, ``depth_array`` |
| ``width``, ``height`` | 480, 480       | frame size of ``rgb_array`` and ``depth_array``, pixels (≤ 1280 × 720)    |

The servo law defaults to ``mx106``, the model of the real servo's firmware (2 ms physics step, 25 steps a tick):
what a policy meets on the robot, and 8 times cheaper than ``coppeliasim``, the paper's (0.25 ms). ``walk`` takes
the named parameters of ``docs/parameters.md`` that describe a walk: ``gait``, ``speed``, ``cycle_time``, ``rate``,
``friction``, ``timestep``, ``settle_time``, ``heading_deg``, …; those the arguments above set, and those of a
measured window (``cycles``, ``duration``, ``warmup_cycles``), are refused. ``rgb_array`` and ``depth_array``
render off-screen (EGL by default where there is no display). ``render_fps`` is the control rate: one frame a step.

## Version history
- v0: initial version.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from hexgait.controllers.base import Command, Observation, OpenLoopController
from hexgait.controllers.registry import make_controller
from hexgait.description import JOINTS, load_robot
from hexgait.errors import HexgaitError, UnknownNameError
from hexgait.metrics import FALL_TILT, trapezoid
from hexgait.physics.model import Scene
from hexgait.physics.rendering import FrameRenderer, LiveViewer
from hexgait.physics.sensing import recording
from hexgait.physics.simulation import Advanced, PhysicsSession
from hexgait.recording import Recording
from hexgait.scenario import walk_settings
from hexgait.settings import WalkSettings
from hexgait.terrain import parse_terrain

ACTION_MODES = ("residual", "joints")
RENDER_MODES = ("human", "rgb_array", "depth_array")
RESET_OPTIONS = ("terrain_seed",)
SEED_FIELD = "{seed}"
OBSERVATION_STRUCTURE = {
    "q": 24,
    "omega": 24,
    "tau": 24,
    "foot_force": 6,
    "orientation": 4,
    "angular_rate": 3,
    "command_q": 24,
    "command_contact": 6,
    "clock": 2,
}
# Parameters the environment sets itself, or that belong to a walk's measured window, not to an episode.
_NOT_WALK_PARAMETERS = ("terrain", "slope_deg", "rough_height", "seed", "servo", "controller")
_NOT_EPISODE_PARAMETERS = ("cycles", "duration", "warmup_cycles")
_TERRAIN_SEEDS = 2**32  # a terrain's seed is drawn in [0, 2**32)


class HexapodEnv(gymnasium.Env[np.ndarray, np.ndarray], EzPickle):
    """The hexapod as a Gymnasium environment; the module docstring tables its arguments, spaces and rewards."""

    # Gymnasium reads the render modes from the class, before it makes an instance; each instance sets its fps.
    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 20.0}  # noqa: RUF012 - Gymnasium's own attribute

    def __init__(
        self,
        terrain: str = "flat",
        action_mode: str = "residual",
        controller: str = "fixed",
        servo: str = "mx106",
        walk: Mapping[str, Any] | None = None,
        residual_bound: float = 0.1,
        progress_weight: float = 100.0,
        energy_weight: float = 0.1,
        fall_weight: float = 10.0,
        reset_noise_scale: float = 0.01,
        record: bool = False,
        robot: str | Path | None = None,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
    ) -> None:
        EzPickle.__init__(
            self,
            terrain=terrain,
            action_mode=action_mode,
            controller=controller,
            servo=servo,
            walk=walk,
            residual_bound=residual_bound,
            progress_weight=progress_weight,
            energy_weight=energy_weight,
            fall_weight=fall_weight,
            reset_noise_scale=reset_noise_scale,
            record=record,
            robot=robot,
            render_mode=render_mode,
            width=width,
            height=height,
        )
        if action_mode not in ACTION_MODES:
            raise UnknownNameError("action mode", action_mode, ACTION_MODES)
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise UnknownNameError("render mode", render_mode, RENDER_MODES)
        if render_mode == "human":
            _require_display()
        if not (math.isfinite(residual_bound) and residual_bound > 0.0):
            raise HexgaitError(f"residual bound {residual_bound} rad: must be > 0")
        if not (math.isfinite(reset_noise_scale) and reset_noise_scale >= 0.0):
            raise HexgaitError(f"reset noise scale {reset_noise_scale} rad: must be >= 0")
        parse_terrain(terrain.replace(SEED_FIELD, "0"))  # a bad terrain string is refused now, not at reset
        self.terrain, self.action_mode, self.render_mode = terrain, action_mode, render_mode
        self.residual_bound, self.reset_noise_scale, self.record = residual_bound, reset_noise_scale, record
        self.weights = {"progress": progress_weight, "energy": energy_weight, "fall": fall_weight}
        self.robot = load_robot(robot)
        self._walk = _walk_parameters(walk or {}, servo, controller)
        self.settings = walk_settings({**self._walk, "terrain": terrain.replace(SEED_FIELD, "0")})
        if not self.settings.senses_imu:
            raise HexgaitError(
                f"walk parameter sensing {self.settings.sensing!r}: the observation holds the IMU's orientation and "
                "angular rate; give sensing ideal or estimated"
            )
        self.controller = make_controller(controller, self.robot, self.settings.gait)
        if isinstance(self.controller, OpenLoopController):  # unreachable targets are refused now, not mid-episode
            self.controller.plan(2 * self.settings.gait.ticks_per_cycle)
        self.rate, self.steps_per_tick = self.settings.gait.rate, self.settings.steps_per_tick
        self.metadata = {**self.metadata, "render_fps": self.rate}
        self.frame_size = (width, height)

        limits = self.robot.joint_limits().reshape(24, 2)
        self.joint_low, self.joint_high = limits[:, 0], limits[:, 1]
        if action_mode == "residual":
            self.action_space = spaces.Box(-1.0, 1.0, (24,), np.float32)
        else:
            self.action_space = spaces.Box(self.joint_low.astype(np.float32), self.joint_high.astype(np.float32))
        size = sum(OBSERVATION_STRUCTURE.values())
        self.observation_space = spaces.Box(-np.inf, np.inf, (size,), np.float64)
        self.observation_structure = dict(OBSERVATION_STRUCTURE)

        self.session: PhysicsSession | None = None
        self._renderer: FrameRenderer | LiveViewer | None = None
        self._tick = 0
        self._command: Command | None = None
        self._direction = np.zeros(3)
        self._position = np.zeros(3)
        self._series: list[tuple[Advanced, np.ndarray, np.ndarray]] = []

    # ---- the episode ----

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """A new episode on a newly built scene (see the module docstring, "Starting state and the seed")."""
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise HexgaitError(f"reset options {unknown}: unknown; the options are {', '.join(RESET_OPTIONS)}")
        terrain_seed = options.get("terrain_seed")
        if terrain_seed is not None and SEED_FIELD not in self.terrain:
            raise HexgaitError(f"reset option terrain_seed: terrain {self.terrain!r} has no {SEED_FIELD} to set")
        if SEED_FIELD in self.terrain and terrain_seed is None:
            terrain_seed = int(self.np_random.integers(_TERRAIN_SEEDS))
        terrain = self.terrain.replace(SEED_FIELD, str(terrain_seed))
        self.settings = walk_settings({**self._walk, "terrain": terrain})
        self._close_session()
        session = self.session = PhysicsSession(self.robot, self.settings)

        stance = self.controller.stance()
        noise = self.np_random.uniform(-self.reset_noise_scale, self.reset_noise_scale, stance.q.shape)
        q = np.clip(stance.q + noise, self.joint_low.reshape(6, 4), self.joint_high.reshape(6, 4))
        session.place(Command(q, stance.contact, stance.feet_body))
        if self.settings.settle_ticks:
            session.advance(np.repeat(q.reshape(1, 24), self.settings.settle_ticks, axis=0), 0)
        self.controller.reset()
        self._tick, self._series = 0, []
        self._position = self._sensor("torso_pos").copy()
        self._direction = _rotate(self._sensor("torso_quat"), _commanded_direction(self.settings))
        observation = self._observe()
        self._render_if_human()
        return observation, {"terrain": terrain, **self._where()}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One control tick under ``action``; the time limit truncates (``gymnasium.make``'s ``TimeLimit``)."""
        if self.session is None or self._command is None:
            raise HexgaitError("step() before reset(): call reset() first")
        session, scene = self.session, self.session.scene
        targets = np.clip(self._targets(np.asarray(action, dtype=float)), self.joint_low, self.joint_high)
        advanced = session.advance_measured(targets[None], self.settings.settle_ticks + self._tick)
        sensors = advanced.sensordata
        if self.record:
            self._series.append((advanced, targets, self._command.contact))

        position = scene.sensor(sensors[-1], "torso_pos").copy()
        progress = float((position - self._position) @ self._direction)
        self._position = position
        energy = _energy(scene, advanced)
        fell = _fell(scene, sensors)
        terms = {
            "reward_progress": self.weights["progress"] * progress,
            "reward_energy": -self.weights["energy"] * energy,
            "reward_fall": -self.weights["fall"] if fell else 0.0,
        }
        self._tick += 1
        observation = self._observe()
        self._render_if_human()
        info = {**terms, "progress_m": progress, "energy_j": energy, "fell": fell, **self._where()}
        return observation, sum(terms.values()), fell, False, info

    def episode_recording(self) -> Recording:
        """The time series of the episode so far, every physics step since the gait started (``record=True``): what
        :func:`hexgait.metrics.compute_metrics` judges and :func:`hexgait.physics.video.render_video` renders."""
        if not self.record:
            raise HexgaitError("the episode was not recorded: make the environment with record=True")
        if self.session is None or not self._series:
            raise HexgaitError("no step taken yet: the recording starts with the first step after reset()")
        advanced, targets, planned = zip(*self._series, strict=True)
        steps = self.steps_per_tick
        return recording(
            self.session.scene,
            self.rate,
            0,
            np.concatenate([a.sensordata for a in advanced]),
            np.concatenate([a.qpos for a in advanced]),
            np.repeat(np.stack(targets), steps, axis=0),
            np.repeat(np.stack(planned), steps, axis=0),
            (np.concatenate([a.tau_tick_end for a in advanced]), np.concatenate([a.omega_tick_end for a in advanced])),
        )

    @property
    def scene(self) -> Scene:
        """The compiled scene of the current episode."""
        if self.session is None:
            raise HexgaitError("no scene before reset(): call reset() first")
        return self.session.scene

    # ---- rendering ----

    def render(self) -> np.ndarray | None:
        """The frame of the current pose: (height, width, 3) uint8 in ``rgb_array``, (height, width) float32 m in
        ``depth_array``; ``human`` shows it in MuJoCo's viewer and returns None."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() without a render_mode: make the environment with render_mode='rgb_array'")
            return None
        if self.session is None:
            raise HexgaitError("render() before reset(): call reset() first")
        renderer = self._frame_source()
        qpos = self.session.data.qpos
        if isinstance(renderer, LiveViewer):
            renderer.show(qpos)
            return None
        return renderer.render(qpos)

    def close(self) -> None:
        self._close_session()

    # ---- the pieces ----

    def _targets(self, action: np.ndarray) -> np.ndarray:
        assert self._command is not None
        if self.action_mode == "joints":
            return action
        return self._command.q.reshape(24) + self.residual_bound * np.clip(action, -1.0, 1.0)

    def _observe(self) -> np.ndarray:
        """The observation of this tick; the base controller's command for it is computed from the same sensors."""
        assert self.session is not None
        seen = self.session.observe(self._tick)
        self._command = self.controller.step(seen)
        phase = 2.0 * math.pi * self._tick / self.settings.gait.ticks_per_cycle
        return np.concatenate(
            [
                seen.q.ravel(),
                seen.omega.ravel(),
                seen.tau.ravel(),
                _sensed(seen, "foot_force"),
                _sensed(seen, "orientation"),
                _sensed(seen, "angular_rate"),
                self._command.q.ravel(),
                self._command.contact.astype(float),
                [math.sin(phase), math.cos(phase)],
            ]
        )

    def _sensor(self, name: str) -> np.ndarray:
        assert self.session is not None
        return self.session.scene.sensor(self.session.sensordata, name)

    def _where(self) -> dict[str, Any]:
        return {"x_position": float(self._position[0]), "y_position": float(self._position[1]), "tick": self._tick}

    def _frame_source(self) -> FrameRenderer | LiveViewer:
        """The renderer of the current scene, made on first use (a new episode's scene needs a new one)."""
        assert self.session is not None
        scene = self.session.scene
        if self._renderer is not None and self._renderer.scene is scene:
            return self._renderer
        self._close_renderer()
        if self.render_mode == "human":
            self._renderer = LiveViewer(scene, self.rate)
        else:
            width, height = self.frame_size
            self._renderer = FrameRenderer(scene, width, height, depth=self.render_mode == "depth_array")
        return self._renderer

    def _render_if_human(self) -> None:
        if self.render_mode == "human":
            self.render()

    def _close_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _close_session(self) -> None:
        self._close_renderer()
        if self.session is not None:
            self.session.close()
            self.session = None


def _walk_parameters(walk: Mapping[str, Any], servo: str, controller: str) -> dict[str, Any]:
    """The named walk parameters of an episode; those the environment owns, or that measure a walk, are refused."""
    owned = sorted(set(walk) & set(_NOT_WALK_PARAMETERS))
    if owned:
        raise HexgaitError(f"walk parameters {owned}: give them as the environment's own arguments (terrain=, …)")
    windowed = sorted(set(walk) & set(_NOT_EPISODE_PARAMETERS))
    if windowed:
        raise HexgaitError(f"walk parameters {windowed}: an episode's length is max_episode_steps, in control ticks")
    return {**walk, "servo": servo, "controller": controller}


def _require_display() -> None:
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise HexgaitError(
            "render_mode='human' opens MuJoCo's viewer and needs a display (DISPLAY is not set); "
            "use 'rgb_array' or 'depth_array' without one"
        )


def _sensed(observation: Observation, name: str) -> np.ndarray:
    value = getattr(observation, name)
    if value is None:  # the simulated robot has every sensor; a hardware observation may not
        raise HexgaitError(f"the observation has no {name}: the environment needs the simulated sensors")
    return np.asarray(value, dtype=float).ravel()


def _commanded_direction(settings: WalkSettings) -> np.ndarray:
    """The gait's direction of travel in the body frame (its x axis if the gait stands still), as the metrics."""
    velocity = np.array([*settings.gait.velocity, 0.0])
    norm = float(np.linalg.norm(velocity))
    return velocity / norm if norm > 0.0 else np.array([1.0, 0.0, 0.0])


def _rotate(quat: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """``vector`` (3,) of the body frame in the world, for the body orientation ``quat`` (w, x, y, z)."""
    w, x, y, z = quat / np.linalg.norm(quat)
    rotation = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    return rotation @ vector


def _energy(scene: Scene, advanced: Advanced) -> float:
    """∫ Σ |τ ω| dt over the motors and the tick's physics steps, J: the metrics' ``energy_j`` of this tick, by the
    same trapezoidal rule (:func:`hexgait.metrics.trapezoid`)."""
    sensors = advanced.sensordata
    tau = np.concatenate([scene.sensor(sensors, f"tau_{joint}") for joint in JOINTS], axis=-1)
    omega = np.concatenate([scene.sensor(sensors, f"omega_{joint}") for joint in JOINTS], axis=-1)
    end = np.abs(advanced.tau_tick_end * advanced.omega_tick_end)
    return float(trapezoid(np.abs(tau * omega), end, scene.timestep).sum())


def _fell(scene: Scene, sensors: np.ndarray) -> bool:
    """Whether the body touched the ground in these physics steps, or ends them tilted more than the metrics' fall
    tilt (the metrics sample the tilt of a 20 s walk once a tick too)."""
    if np.any(scene.sensor(sensors, "body_ground_contacts") > 0):
        return True
    up = _rotate(scene.sensor(sensors[-1], "torso_quat"), np.array([0.0, 0.0, 1.0]))
    return bool(up @ scene.terrain.normal < math.cos(FALL_TILT))
