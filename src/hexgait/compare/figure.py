"""The figure of :func:`hexgait.compare.compare`: two runs of the same gait, tick by tick."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hexgait.compare.analysis import TickSamples, both_read
from hexgait.description import JOINT_NAMES, JOINTS


def plot_comparison(a: TickSamples, b: TickSamples, report: dict[str, Any], rate: float, path: Path) -> None:
    """Write four panels: the joint the runs differ most on (target, A, B), B's torque against A's, the tracking
    error by joint type, and the ticks' lateness."""
    names = (Path(report["a"]["file"]).name, Path(report["b"]["file"]).name)
    read = both_read(a, b)
    figure, axes = plt.subplots(2, 2, figsize=(14, 8))
    figure.suptitle(f"A = {names[0]} ({report['a']['source']}), B = {names[1]} ({report['b']['source']})")

    worst = int(np.argmax(np.nanmax(np.abs(b.q - a.q), axis=0)))
    t = a.tick / rate
    axes[0, 0].plot(t, np.degrees(a.q_target[:, worst]), "k:", lw=0.8, label="target")
    axes[0, 0].plot(t[read], np.degrees(a.q[read, worst]), lw=0.8, label="A")
    axes[0, 0].plot(t[read], np.degrees(b.q[read, worst]), lw=0.8, label="B")
    axes[0, 0].set(xlabel="time (s)", ylabel="angle (°)", title=f"{JOINTS[worst]}: the joint they differ most on")
    axes[0, 0].legend(fontsize=8)

    tau_a, tau_b = a.tau[read].reshape(-1, 6, 4), b.tau[read].reshape(-1, 6, 4)
    for k, joint in enumerate(JOINT_NAMES):
        axes[0, 1].plot(tau_a[:, :, k].ravel(), tau_b[:, :, k].ravel(), ".", ms=2, label=joint)
    low, high = axes[0, 1].get_xlim()
    axes[0, 1].plot([low, high], [low, high], "k:", lw=0.8)
    axes[0, 1].set(xlabel="A torque (N·m)", ylabel="B torque (N·m)", title="torque, B against A (dotted: equal)")
    axes[0, 1].legend(fontsize=8, markerscale=4)

    x = np.arange(len(JOINT_NAMES))
    tracking = report["tracking"]
    axes[1, 0].bar(x - 0.2, [tracking[j]["a_rms_deg"] for j in JOINT_NAMES], 0.4, label="A")
    axes[1, 0].bar(x + 0.2, [tracking[j]["b_rms_deg"] for j in JOINT_NAMES], 0.4, label="B")
    axes[1, 0].set_xticks(x, JOINT_NAMES)
    axes[1, 0].set(ylabel="RMS of q − q_target (°)", title="tracking error by joint type")
    axes[1, 0].legend(fontsize=8)

    for samples, label in ((a, "A"), (b, "B")):
        axes[1, 1].plot(t, (samples.t - samples.tick / rate) * 1000.0, lw=0.8, label=label)
    axes[1, 1].set(xlabel="time (s)", ylabel="lateness (ms)", title="when each tick was sent, after its moment")
    axes[1, 1].legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
