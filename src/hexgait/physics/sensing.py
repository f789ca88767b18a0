"""What the model's sensors say: a controller's :class:`~hexgait.controllers.base.Observation` at one tick, and the
:class:`~hexgait.recording.Recording` of a measured window, both from MuJoCo's ``sensordata``; and what no sensor
row holds, the servos' torques and speeds at the end of each control tick (:func:`tick_ends`)."""

from __future__ import annotations

import mujoco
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


def tick_ends(
    scene: Scene, data: mujoco.MjData, qpos: np.ndarray, qvel: np.ndarray, act: np.ndarray, targets: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The joint torques and speeds (ticks, 24) at the end of each control tick, still under that tick's targets.

    A physics step's sensors are read at its start, so the row after a tick's last step already holds the next
    tick's targets: a servo's torque jumps there, and the step-wise quadrature of the metrics needs the value
    before the jump. ``qpos`` (ticks, nq), ``qvel`` (ticks, nv) and ``act`` (ticks, na) are the state at each
    tick's end, ``targets`` (ticks, 24) what the ticks held; ``data`` is scratch. Only the actuation is evaluated
    (kinematics, velocities, actuator forces), not the dynamics.
    """
    model = scene.model
    actuators = [model.actuator(joint).id for joint in JOINTS]
    dofs = [model.jnt_dofadr[model.joint(joint).id] for joint in JOINTS]
    tau, omega = np.empty((len(targets), 24)), np.empty((len(targets), 24))
    for tick in range(len(targets)):
        data.qpos, data.qvel, data.act = qpos[tick], qvel[tick], act[tick]
        data.ctrl[actuators] = targets[tick]
        mujoco.mj_fwdPosition(model, data)
        mujoco.mj_fwdVelocity(model, data)
        mujoco.mj_fwdActuation(model, data)
        tau[tick], omega[tick] = data.actuator_force[actuators], data.qvel[dofs]
    return tau, omega


def state_tick_ends(
    scene: Scene, data: mujoco.MjData, states: np.ndarray, targets: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`tick_ends` from MuJoCo's full physics states (steps, nstate) after each step of whole ticks."""
    nq, nv, na = scene.model.nq, scene.model.nv, scene.model.na
    steps = len(states) // len(targets)
    ends = states[steps - 1 :: steps]
    qpos, qvel, act = ends[:, 1 : 1 + nq], ends[:, 1 + nq : 1 + nq + nv], ends[:, 1 + nq + nv : 1 + nq + nv + na]
    return tick_ends(scene, data, qpos, qvel, act, targets)


def recording(
    scene: Scene,
    rate: float,
    first_step: int,
    sensordata: np.ndarray,
    qpos: np.ndarray,
    q_target: np.ndarray,
    planned: np.ndarray,
    tick_end: tuple[np.ndarray, np.ndarray] | None = None,
) -> Recording:
    """The recording of a measured window: ``sensordata`` (n, nsensordata) and ``qpos`` (n, nq) of its physics
    steps, the joint targets (n, 24) and planned contacts (n, 6) they ran under, and the torques and speeds at the
    end of each of its ticks (:func:`tick_ends`; without them the metrics sum the samples); ``first_step`` is the
    number of gait steps before it (the warm-up)."""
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
        tau_tick_end=None if tick_end is None else tick_end[0],
        omega_tick_end=None if tick_end is None else tick_end[1],
    )
