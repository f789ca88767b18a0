"""What the model's sensors say: a controller's :class:`~hexgait.controllers.base.Observation` at one tick, and the
:class:`~hexgait.recording.Recording` of a measured window, both from MuJoCo's ``sensordata``."""

from __future__ import annotations

import numpy as np

from hexgait.controllers.base import Observation
from hexgait.description import JOINTS, LEG_NAMES
from hexgait.physics.model import Scene
from hexgait.recording import Recording


def _stack(scene: Scene, sensordata: np.ndarray, prefix: str, names: tuple[str, ...]) -> np.ndarray:
    """The sensors ``prefix_NAME`` for every name, stacked on the second-to-last axis."""
    return np.stack([scene.sensor(sensordata, f"{prefix}_{name}") for name in names], axis=-2)


def observation(scene: Scene, sensordata: np.ndarray, tick: int, rate: float) -> Observation:
    """The observation of one row of ``sensordata`` (nsensordata,): joints, ideal foot force sensors, the IMU."""
    return Observation(
        tick=tick,
        t=tick / rate,
        q=_stack(scene, sensordata, "q", JOINTS)[..., 0].reshape(6, 4),
        omega=_stack(scene, sensordata, "omega", JOINTS)[..., 0].reshape(6, 4),
        tau=_stack(scene, sensordata, "tau", JOINTS)[..., 0].reshape(6, 4),
        foot_force=_stack(scene, sensordata, "touch", LEG_NAMES)[..., 0],
        orientation=scene.sensor(sensordata, "torso_quat").copy(),
        angular_rate=scene.sensor(sensordata, "gyro").copy(),
    )


def recording(
    scene: Scene,
    rate: float,
    first_step: int,
    sensordata: np.ndarray,
    qpos: np.ndarray,
    q_target: np.ndarray,
    planned: np.ndarray,
) -> Recording:
    """The recording of a measured window: ``sensordata`` (n, nsensordata) and ``qpos`` (n, nq) of its physics
    steps, the joint targets (n, 24) and planned contacts (n, 6) they ran under; ``first_step`` is the number of
    gait steps before it (the warm-up)."""
    tau = _stack(scene, sensordata, "tau", JOINTS)[..., 0]
    omega = _stack(scene, sensordata, "omega", JOINTS)[..., 0]
    steps = len(sensordata)
    return Recording(
        source="simulation",
        dt=scene.timestep,
        rate=rate,
        ground_normal=scene.terrain.normal,
        ground_extent=np.array(scene.terrain.half_extent),
        t=np.arange(first_step + 1, first_step + steps + 1) * scene.timestep,
        q=_stack(scene, sensordata, "q", JOINTS)[..., 0],
        omega=omega,
        tau=tau,
        q_target=q_target,
        power=tau * omega,
        contact_planned=planned,
        body_pos=scene.sensor(sensordata, "torso_pos"),
        body_quat=scene.sensor(sensordata, "torso_quat"),
        com=scene.sensor(sensordata, "com"),
        foot_force=_stack(scene, sensordata, "touch", LEG_NAMES)[..., 0],
        foot_pos=_stack(scene, sensordata, "tip", LEG_NAMES),
        foot_contact_force=_stack(scene, sensordata, "grf", LEG_NAMES),
        self_contacts=scene.sensor(sensordata, "self_contacts")[..., 0],
        body_ground_contacts=scene.sensor(sensordata, "body_ground_contacts")[..., 0],
        qpos=qpos,
    )
