"""Figures of the paper's studies: power against a parameter (Figs. 8–10) and progress on rough ground (Fig. 11)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def plot_power_curves(
    curves: dict[float, list[tuple[float, float]]],
    xlabel: str,
    path: Path,
    title: str,
    marks: dict[float, list[tuple[float, int]]] | None = None,
) -> None:
    """Σ RMS power against a parameter (m, drawn in mm), one curve per step height; ``marks`` crosses the points
    whose count (self-collisions) is not zero."""
    figure, axis = plt.subplots(figsize=(7, 4.5))
    for step, curve in curves.items():
        x, y = zip(*curve, strict=True)
        (line,) = axis.plot(np.array(x) * 1000, y, "o-", label=f"step height {step * 1000:g} mm")
        if marks:
            hit = {r for r, c in marks.get(step, []) if c > 0}
            hx = [xi * 1000 for xi in x if xi in hit]
            hy = [yi for xi, yi in zip(x, y, strict=True) if xi in hit]
            axis.plot(hx, hy, "x", color=line.get_color(), markersize=11, mew=2)
    axis.set(xlabel=xlabel, ylabel="sum of RMS motor powers (W)", title=title)
    axis.grid(alpha=0.3)
    axis.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def plot_slope(points: list[tuple[float, float, str]], path: Path) -> None:
    """Σ RMS power against the slope (°); each point (slope, power, outcome) with outcome climbed, slipped or fell."""
    styles = {"climbed": ("o", "tab:green"), "slipped": ("s", "tab:orange"), "fell": ("v", "tab:red")}
    figure, axis = plt.subplots(figsize=(7, 4.5))
    axis.plot([a for a, _, _ in points], [p for _, p, _ in points], "k-", lw=0.8)
    for angle, power, outcome in points:
        marker, color = styles[outcome]
        axis.plot(angle, power, marker, color=color)
    for outcome, (marker, color) in styles.items():
        axis.plot([], [], marker, color=color, label=outcome)
    axis.set(xlabel="slope (°)", ylabel="sum of RMS motor powers (W)", title="Power vs slope (Fig. 10)")
    axis.set_yscale("log")
    axis.grid(alpha=0.3)
    axis.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def plot_rough(
    summary: dict[float, dict[str, Any]], closed_loop: dict[str, dict[str, dict[str, Any]]], path: Path
) -> None:
    """The paper's part: pass rate and mean progress (with their 95 % intervals) and straightness against the
    terrain's altitude; then, with the closed-loop part, each controller's pass rate on each terrain."""
    panels = 3 if closed_loop else 2
    figure, axes = plt.subplots(1, panels, figsize=(5.5 * panels, 4.2))
    left, right = axes[0], axes[1]
    heights = np.array([h * 1000 for h in summary])
    groups = list(summary.values())
    progress = np.array([s["progress_mean"] for s in groups])
    progress_ci = np.array(
        [[s["progress_mean"] - s["progress_low"], s["progress_high"] - s["progress_mean"]] for s in groups]
    )
    rate = np.array([s["pass_rate"] for s in groups])
    rate_ci = np.array([[s["pass_rate"] - s["pass_low"], s["pass_high"] - s["pass_rate"]] for s in groups])
    left.bar(heights, progress, width=12, yerr=np.nan_to_num(progress_ci.T), capsize=3, label="mean progress")
    left.errorbar(heights, rate, yerr=rate_ci.T, fmt="ko-", capsize=3, label="pass rate")
    left.axhspan(0.75, 1.25, color="tab:green", alpha=0.08, lw=0)
    left.set(
        xlabel="terrain maximum altitude (mm)",
        ylabel="share (95 % intervals)",
        title="the fixed gait, one cycle (Fig. 11)",
    )
    left.legend()
    right.plot(heights, [s["lateral_mean_m"] * 1000 for s in groups], "o-", label="lateral (mm)")
    right.plot(heights, [s["heading_mean_deg"] for s in groups], "s-", label="|heading| (°)")
    right.set(xlabel="terrain maximum altitude (mm)", title="straightness (means)")
    right.legend()
    if closed_loop:
        _plot_pass_rates(axes[2], closed_loop)
    for axis in axes:
        axis.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def _plot_pass_rates(axis: Any, closed_loop: dict[str, dict[str, dict[str, Any]]]) -> None:
    """Each controller's pass rate (Wilson 95 % interval) on each terrain, as grouped bars."""
    terrains = list(dict.fromkeys(t for groups in closed_loop.values() for t in groups))
    width = 0.8 / len(closed_loop)
    for i, (controller, groups) in enumerate(closed_loop.items()):
        x = np.arange(len(terrains)) + (i - (len(closed_loop) - 1) / 2) * width
        shown = [groups.get(t) for t in terrains]
        rate = np.array([math.nan if s is None else s["pass_rate"] for s in shown])
        error = np.array(
            [
                [0.0, 0.0] if s is None else [s["pass_rate"] - s["pass_low"], s["pass_high"] - s["pass_rate"]]
                for s in shown
            ]
        )
        axis.bar(x, rate, width=width, yerr=error.T, capsize=2, label=controller)
    axis.set_xticks(np.arange(len(terrains)), terrains, rotation=30, ha="right", fontsize=8)
    axis.set(ylabel="pass rate (95 % intervals)", ylim=(0, 1.05), title="closed loop: pass rate by terrain")
    axis.legend()
