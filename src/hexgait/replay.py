"""A recording shown again without re-simulating it: its video and its figure, from the ``.npz`` file alone.

The file carries everything a replay needs (docs/physics.md): the robot it was made with (``robot_toml``), the walk's
named parameters (``settings``) and, for a simulation, MuJoCo's ``qpos`` of every sample. A simulated recording
replays its ``qpos`` in the scene rebuilt from those; a hardware log has no body pose, so its joints are shown
with the body held level at the gait's standing height (:func:`standing_body`) on flat ground. Also the checked
reading of a recording file that the browser viewer shares: a missing, corrupt or foreign file is one
:class:`~hexgait.errors.HexgaitError`, never a traceback.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from hexgait.description import JOINT_NAMES, LEG_NAMES, RobotDescription
from hexgait.errors import HexgaitError
from hexgait.recording import Recording, load_recording, recorded_robot
from hexgait.scenario import walk_settings
from hexgait.settings import WalkSettings


@dataclass(frozen=True, eq=False)
class RecordedWalk:
    """A recording file read back: the time series, its metadata, the robot and the settings it was made with."""

    path: Path
    recording: Recording
    meta: dict[str, Any]
    robot: RobotDescription
    settings: WalkSettings

    @property
    def simulated(self) -> bool:
        """Whether it comes from the simulation (it then has the body pose, foot forces and qpos)."""
        return self.recording.source == "simulation"


def read_recording(path: Path) -> RecordedWalk:
    """Read a ``.npz`` written by ``--record``; a file that is missing, corrupt or not a hexgait recording raises
    :class:`HexgaitError` naming the file and what is wrong."""
    if not path.is_file():
        raise HexgaitError(f"{path}: no such file")
    try:
        recording, meta = load_recording(path)
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as exc:
        raise HexgaitError(f"{path}: not a readable .npz recording ({exc})") from None
    except (KeyError, TypeError) as exc:
        raise HexgaitError(f"{path}: not a hexgait recording (no {exc} in it; see docs/physics.md)") from None
    if recording.source not in ("simulation", "hardware") or "robot_toml" not in meta:
        raise HexgaitError(f"{path}: not a hexgait recording (no robot description or source in its metadata)")
    try:
        robot = recorded_robot(meta)
        settings = walk_settings(meta.get("settings", {}))
    except (json.JSONDecodeError, AttributeError) as exc:
        raise HexgaitError(f"{path}: its metadata cannot be read ({exc})") from None
    except HexgaitError as exc:
        raise HexgaitError(f"{path}: the robot or settings it records cannot be used: {exc}") from None
    return RecordedWalk(path, recording, meta, robot, settings)


def measured_joints(recording: Recording) -> np.ndarray:
    """The joint angles, (n, 24) rad: measured where measured, the target sent where a hardware log has no read."""
    return np.where(np.isfinite(recording.q), recording.q, recording.q_target)


def standing_body(walk: RecordedWalk) -> np.ndarray:
    """Where a hardware log's body is shown: level, its frame at the gait's body height above flat ground, (3,) m."""
    return np.array([0.0, 0.0, walk.settings.gait.body_height])


def replay_video(walk: RecordedWalk, path: Path, fps: int = 30, progress: Callable[[float], None] | None = None) -> int:
    """Render the recording as an MP4 in the scene it was made in (a hardware log: its joints, the body held at its
    standing height on flat ground), at ``fps`` or the recording's own rate if slower, so that it plays in real
    time; returns the frame count, equal to that of the walk's own ``--video``."""
    from hexgait.physics.model import build_scene
    from hexgait.physics.video import check_offscreen_gl, render_video

    check_offscreen_gl()
    settings = walk.settings
    scene = build_scene(walk.robot, settings.terrain, settings.servo, settings.friction, settings.physics_timestep)
    recording = walk.recording
    if recording.qpos is None:
        qpos = np.zeros((len(recording.t), scene.model.nq))
        qpos[:, :3] = standing_body(walk)
        qpos[:, 3] = 1.0  # the identity quaternion (w, x, y, z)
        qpos[:, scene.qpos_index] = measured_joints(recording)
        recording = replace(recording, qpos=qpos)
    return render_video(scene, recording, path, fps=min(fps, round(1.0 / recording.dt)), progress=progress)


def replay_plot(walk: RecordedWalk, path: Path) -> None:
    """Write the walk's figure: a simulated recording gets ``hexgait walk --plot``'s own, its metrics recomputed
    from the recording; a hardware log, which has no body pose or foot forces, what it has (:func:`plot_log`)."""
    if not walk.simulated:
        plot_log(walk, path)
        return
    from hexgait.metrics import compute_metrics
    from hexgait.physics.model import build_scene
    from hexgait.physics.simulation import RunStatistics
    from hexgait.plots.walk import plot_walk
    from hexgait.walk import WalkResult

    settings = walk.settings
    scene = build_scene(walk.robot, settings.terrain, settings.servo, settings.friction, settings.physics_timestep)
    metrics = compute_metrics(walk.recording, walk.robot, settings.gait)
    run = walk.meta.get("metrics", {})
    statistics = RunStatistics(run.get("sim_time_s", 0.0), run.get("physics_steps", 0), run.get("wall_time_s", 0.0))
    plot_walk(WalkResult(metrics, walk.recording, statistics, scene, settings), path)


def plot_log(walk: RecordedWalk, path: Path) -> None:
    """A hardware log's figure: |power| and |torque| by joint type, the worst joint-tracking error, and the legs'
    planned support phases (the gait diagram); NaN where the servos were not read."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rec = walk.recording
    n = len(rec.t)
    figure, axes = plt.subplots(2, 2, figsize=(14, 8))
    figure.suptitle(f"hardware log {walk.path.name}: {n} ticks at {rec.rate:g} Hz, {walk.meta.get('stop_reason', '')}")
    # Ticks without a read are NaN in every joint: they stay NaN here, gaps in the lines.
    power = np.abs(rec.power).reshape(n, 6, 4).sum(axis=1)
    torque = np.abs(rec.tau).reshape(n, 6, 4).max(axis=1)
    error = np.abs(rec.q - rec.q_target).reshape(n, 6, 4).max(axis=1)
    for k, joint in enumerate(JOINT_NAMES):
        axes[0, 0].plot(rec.t, power[:, k], label=joint, lw=0.8)
        axes[0, 1].plot(rec.t, torque[:, k], label=joint, lw=0.8)
        axes[1, 0].plot(rec.t, np.degrees(error[:, k]), label=joint, lw=0.8)
    axes[0, 0].set(xlabel="time (s)", ylabel="|τ ω| summed over legs (W)", title="motor power by joint")
    axes[0, 1].axhline(walk.robot.servo.torque_limit, color="k", ls=":", lw=0.8)
    axes[0, 1].set(xlabel="time (s)", ylabel="largest |τ| over legs (N·m)", title="torque by joint (dotted: limit)")
    axes[1, 0].set(xlabel="time (s)", ylabel="largest |q − q_target| over legs (°)", title="joint tracking error")
    for leg in range(len(LEG_NAMES)):
        support = np.where(rec.contact_planned[:, leg], leg, np.nan)
        axes[1, 1].plot(rec.t, support, lw=6, solid_capstyle="butt", color="k")
    axes[1, 1].set(xlabel="time (s)", title="planned support phases (gait diagram)", ylim=(-0.5, 5.5))
    axes[1, 1].set_yticks(range(6), LEG_NAMES)
    for ax in (axes[0, 0], axes[0, 1], axes[1, 0]):
        ax.legend(fontsize="small")
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100)
    plt.close(figure)
