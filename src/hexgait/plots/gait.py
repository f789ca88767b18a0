"""The gait diagram (the paper's Fig. 4) and the foot paths (its Fig. 3)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hexgait.description import LEG_NAMES
from hexgait.gait import GaitTrajectory


def plot_gait(trajectory: GaitTrajectory, path: Path) -> None:
    """Write a PNG: gait diagram, side view of each foot path, top view of all feet.

    The foot paths are those of the trajectory's last cycle, a steady one: the first cycle is the entry from the
    standing stance, whose strokes are longer. ``trajectory`` must hold at least two cycles.
    """
    p = trajectory.parameters
    cycle = p.ticks_per_cycle
    if len(trajectory.t) < 2 * cycle:
        raise ValueError(f"plot_gait needs two gait cycles ({2 * cycle} ticks), got {len(trajectory.t)}")
    steady = slice(len(trajectory.t) - cycle, None)
    figure, (diagram, side, top) = plt.subplots(1, 3, figsize=(16, 5), gridspec_kw={"width_ratios": [1.3, 1, 1]})
    figure.suptitle(
        f"{p.pattern.name} gait: β = {p.pattern.duty_factor:.3f}, T = {p.cycle_time:g} s, "
        f"V = ({p.velocity[0]:g}, {p.velocity[1]:g}) m/s, ω_z = {p.yaw_rate:g} rad/s"
    )
    dt = 1.0 / p.rate
    for row in range(len(LEG_NAMES)):
        starts = trajectory.t[trajectory.contact[:, row]]
        diagram.broken_barh([(t, dt) for t in starts], (row - 0.35, 0.7), color="0.15")
    diagram.set_yticks(range(6), LEG_NAMES)
    diagram.invert_yaxis()
    diagram.set_xlabel("time (s)")
    diagram.set_title("gait diagram (dark: support phase)")
    diagram.set_xlim(trajectory.t[0], trajectory.t[-1] + dt)

    feet = trajectory.feet_body[steady]
    relative = feet - trajectory.home
    for row, leg in enumerate(LEG_NAMES):
        height = feet[:, row, 2] + p.body_height
        side.plot(relative[:, row, 0] * 1000, height * 1000, label=leg)
    side.set_xlabel("x from home (mm)")
    side.set_ylabel("foot height above ground (mm)")
    side.set_title("foot paths of a steady cycle, side view (Fig. 3)")
    side.set_aspect("equal", adjustable="datalim")
    side.legend(fontsize="small")

    for row, leg in enumerate(LEG_NAMES):
        path_xy = feet[:, row, :2] * 1000
        top.plot(path_xy[:, 0], path_xy[:, 1], lw=1.5)
        top.annotate(leg, trajectory.home[row, :2] * 1000, textcoords="offset points", xytext=(4, 4))
    circle = np.linspace(0, 2 * np.pi, 200)
    top.plot(p.foot_radius * 1000 * np.cos(circle), p.foot_radius * 1000 * np.sin(circle), "k:", lw=0.8)
    top.plot(0, 0, "k+")
    top.set_aspect("equal")
    top.set_xlabel("x (mm, body frame)")
    top.set_ylabel("y (mm)")
    top.set_title(f"feet, top view; min stability margin {trajectory.stability_margin.min() * 1000:.0f} mm")
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    plt.close(figure)
