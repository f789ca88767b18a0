"""Figures of a physics walk: motor power, torques, foot forces and the body's path."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hexgait.description import JOINT_NAMES, LEG_NAMES
from hexgait.walk import WalkResult


def plot_walk(result: WalkResult, path: Path) -> None:
    """Write a PNG of four panels: |power| by joint type, torques by joint type, foot forces, body path."""
    rec, m = result.recording, result.metrics
    assert rec.foot_force is not None and rec.body_pos is not None  # a simulated recording has them
    figure, axes = plt.subplots(2, 2, figsize=(14, 8))
    figure.suptitle(
        f"{result.settings.gait.pattern.name} gait on {result.settings.terrain.spec}: "
        f"Σ RMS power {m.sum_rms_power_w:.2f} W, distance {m.distance_m * 1000:.1f} mm"
    )
    power = np.abs(rec.power).reshape(len(rec.t), 6, 4).sum(axis=1)
    torque = np.abs(rec.tau).reshape(len(rec.t), 6, 4).max(axis=1)
    for k, joint in enumerate(JOINT_NAMES):
        axes[0, 0].plot(rec.t, power[:, k], label=joint, lw=0.8)
        axes[0, 1].plot(rec.t, torque[:, k], label=joint, lw=0.8)
    axes[0, 0].set(xlabel="time (s)", ylabel="|τ ω| summed over legs (W)", title="motor power by joint")
    axes[0, 1].axhline(result.scene.robot.servo.torque_limit, color="k", ls=":", lw=0.8)
    axes[0, 1].set(xlabel="time (s)", ylabel="largest |τ| over legs (N·m)", title="torque by joint (dotted: limit)")
    for leg, name in enumerate(LEG_NAMES):
        axes[1, 0].plot(rec.t, rec.foot_force[:, leg], label=name, lw=0.8)
    axes[1, 0].set(xlabel="time (s)", ylabel="normal force (N)", title="foot forces")
    axes[1, 1].plot(rec.body_pos[:, 0] * 1000, rec.body_pos[:, 1] * 1000)
    axes[1, 1].plot(rec.body_pos[0, 0] * 1000, rec.body_pos[0, 1] * 1000, "go")
    axes[1, 1].set(xlabel="x (mm)", ylabel="y (mm)", title="body path, top view (world)")
    axes[1, 1].set_aspect("equal", adjustable="datalim")
    for ax in (axes[0, 0], axes[0, 1], axes[1, 0]):
        ax.legend(fontsize="small")
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100)
    plt.close(figure)
