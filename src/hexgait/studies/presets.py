"""The paper's four studies as presets (Sec. 4.2–4.5), with its axes and its other parameters: wave gait, 10 mm/s,
6 s cycle, μ = 1, one full gait cycle measured. Each runs its grid into a results store, then writes its figure
(sum of RMS power against the parameter, one curve per step height, as in the paper) and its table, and returns
its findings."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexgait.errors import HexgaitError
from hexgait.studies.grid import grid_points
from hexgait.studies.runner import Execution, SweepSummary, make_points, run_sweep
from hexgait.studies.store import ResultsStore

STEP_HEIGHTS = [0.025, 0.05, 0.075, 0.1]  # m, the paper's four curves
SLOPE_RESOLUTION = 0.5  # degrees, for the largest climbable slope


@dataclass
class StudyRun:
    """A finished study: its rows, its findings, the files it wrote and what the sweeps did."""

    name: str
    rows: list[dict[str, Any]]
    findings: dict[str, Any]
    figure: Path
    table: Path
    sweeps: list[SweepSummary] = field(default_factory=list)


@dataclass(frozen=True)
class Study:
    """A preset: its grids (full and quick), fixed parameters, and how its rows are read."""

    name: str
    title: str
    fixed: dict[str, Any]
    grid: dict[str, list[Any]]
    quick_grid: dict[str, list[Any]]
    analyse: Callable[[list[dict[str, Any]], Path], dict[str, Any]]
    refine: Callable[..., list[SweepSummary]] | None = None


def run_study(
    study: Study,
    store: ResultsStore,
    out: Path,
    quick: bool = False,
    execution: Execution | None = None,
    robot: str | None = None,
) -> StudyRun:
    """Run a preset (its quick grid if ``quick``) and write its figure and table into ``out``."""
    execution = execution or Execution()
    scenarios = grid_points(study.quick_grid if quick else study.grid, study.fixed)
    points = make_points(scenarios, robot)
    sweeps = [run_sweep(points, store, execution, label=study.name)]
    keys = {p.key for p in points}
    if study.refine is not None:
        refined = study.refine(store, robot, execution)
        sweeps.extend(summary for summary, _ in refined)
        keys |= {key for _, extra in refined for key in extra}
    rows = [row for row in store.rows() if row["key"] in keys]
    out.mkdir(parents=True, exist_ok=True)
    findings = study.analyse(rows, out)
    return StudyRun(study.name, rows, findings, out / f"{study.name}.png", out / f"{study.name}.csv", sweeps)


# --- body height (Fig. 8) ---------------------------------------------------------------------------------------


def _analyse_body_height(rows: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    curves = _curves(rows, "body_height")
    optimum = {s: _argmin(curve) for s, curve in curves.items()}
    _plot_curves(curves, "body height (mm)", out / "body-height.png", "Sum of RMS motor powers vs body height (Fig. 8)")
    _table(rows, ["step_height", "body_height"], out / "body-height.csv")
    return {"optimal_body_height_m": optimum, "failed": _failures(rows)}


# --- foot radius (Fig. 9) ---------------------------------------------------------------------------------------


def _analyse_foot_radius(rows: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    curves = _curves(rows, "foot_radius")
    collisions = _curves(rows, "foot_radius", "collisions")
    minimal = {}
    for step, points in collisions.items():
        clear = [r for r, c in points if c == 0]
        # the smallest radius from which every larger radius is collision-free
        hits = [r for r, c in points if c > 0]
        minimal[step] = min((r for r in clear if all(h < r for h in hits)), default=None)
    _plot_curves(
        curves,
        "foot circle radius (mm)",
        out / "foot-radius.png",
        "Sum of RMS motor powers vs foot radius (Fig. 9); × self-collisions",
        marks=collisions,
    )
    _table(rows, ["step_height", "foot_radius"], out / "foot-radius.csv")
    return {
        "minimal_collision_free_radius_m": minimal,
        "optimal_radius_m": {s: _argmin(c) for s, c in curves.items()},
        "failed": _failures(rows),
    }


# --- slope (Fig. 10) --------------------------------------------------------------------------------------------


def _climbed(row: dict[str, Any]) -> bool:
    return row["status"] == "ok" and not row["fell"] and not row["slipped"] and row["distance_m"] > 0


def _refine_slope(store: ResultsStore, robot: str | None, execution: Execution) -> list[tuple[SweepSummary, set[str]]]:
    """Bisect between the steepest slope climbed and the gentlest one failed, to SLOPE_RESOLUTION degrees."""
    fixed = dict(SLOPE.fixed)
    refined: list[tuple[SweepSummary, set[str]]] = []
    rows = [r for r in store.rows() if r.get("slope_deg") is not None and _matches(r, fixed)]
    climbed = sorted(r["slope_deg"] for r in rows if _climbed(r))
    failed = sorted(r["slope_deg"] for r in rows if not _climbed(r))
    if not climbed or not failed:
        return refined
    low = max(climbed)
    high = min((f for f in failed if f > low), default=None)
    while high is not None and high - low > SLOPE_RESOLUTION:
        middle = float(f"{(low + high) / 2:.6g}")
        points = make_points([{**fixed, "slope_deg": middle}], robot)
        summary = run_sweep(points, store, execution, label="slope bisection")
        refined.append((summary, {points[0].key}))
        row = store.row(points[0].key)
        low, high = (middle, high) if _climbed(row) else (low, middle)
    return refined


def _analyse_slope(rows: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    rows = sorted((r for r in rows if r["status"] == "ok"), key=lambda r: r["slope_deg"])
    angles = [r["slope_deg"] for r in rows]
    climbed = [a for a, r in zip(angles, rows, strict=True) if _climbed(r)]
    first_slip = min((r["slope_deg"] for r in rows if r["slipped"]), default=None)
    first_fall = min((r["slope_deg"] for r in rows if r["fell"]), default=None)
    steepest = max(climbed, default=None)
    gentlest_failure = min((a for a in angles if steepest is not None and a > steepest), default=None)
    power = [(a, r["sum_rms_power_w"]) for a, r in zip(angles, rows, strict=True) if a in climbed]
    _plot_slope(rows, out / "slope.png")
    _table(rows, ["slope_deg"], out / "slope.csv")
    rising = len(power) >= 3 and float(np.corrcoef([a for a, _ in power], [p for _, p in power])[0, 1]) > 0.5
    return {
        "max_climbable_slope_deg": steepest,
        "first_failure_deg": gentlest_failure,
        "first_slip_deg": first_slip,
        "first_fall_deg": first_fall,
        "power_rises_with_slope": rising,
        "power_w": power,
    }


# --- rough terrain (Fig. 11) ------------------------------------------------------------------------------------

ROUGH_SUCCESS = 0.5  # share of the commanded travel a walk must cover to count as getting through


def _analyse_rough(rows: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    by_height: dict[float, list[dict[str, Any]]] = {}
    for row in rows:
        by_height.setdefault(row["rough_height"], []).append(row)
    summary = {}
    for height, group in sorted(by_height.items()):
        ok = [r for r in group if r["status"] == "ok"]
        travel = [r["speed"] * r["cycle_time"] * (r["cycles"] or 1) for r in ok]
        success = [not r["fell"] and r["distance_m"] >= ROUGH_SUCCESS * t for r, t in zip(ok, travel, strict=True)]
        summary[height] = {
            "runs": len(group),
            "failed_to_simulate": len(group) - len(ok),
            "success_rate": float(np.mean(success)) if ok else 0.0,
            "fell_rate": float(np.mean([r["fell"] for r in ok])) if ok else 0.0,
            "mean_progress_share": float(np.mean([r["distance_m"] / t for r, t in zip(ok, travel, strict=True)]))
            if ok
            else 0.0,
            "mean_lateral_deviation_m": float(np.mean([r["lateral_deviation_m"] for r in ok])) if ok else 0.0,
            "mean_abs_heading_change_deg": float(np.mean([abs(r["heading_change_deg"]) for r in ok])) if ok else 0.0,
            "mean_sum_rms_power_w": float(np.mean([r["sum_rms_power_w"] for r in ok])) if ok else 0.0,
        }
    _plot_rough(summary, out / "rough.png")
    _table(rows, ["rough_height", "seed"], out / "rough.csv")
    return {"by_height_m": summary}


BODY_HEIGHT = Study(
    name="body-height",
    title="Optimal body height (Sec. 4.2, Fig. 8)",
    fixed={"foot_radius": 0.35},
    grid={"step_height": STEP_HEIGHTS, "body_height": [round(0.025 + 0.0125 * k, 6) for k in range(15)]},
    quick_grid={"step_height": [0.025, 0.1], "body_height": [0.025, 0.05, 0.0625, 0.075, 0.1, 0.15, 0.2]},
    analyse=_analyse_body_height,
)
FOOT_RADIUS = Study(
    name="foot-radius",
    title="Optimal foot placement (Sec. 4.3, Fig. 9)",
    fixed={"body_height": 0.0625},
    grid={"step_height": STEP_HEIGHTS, "foot_radius": [round(0.275 + 0.0125 * k, 6) for k in range(11)]},
    quick_grid={"step_height": [0.025, 0.1], "foot_radius": [0.275, 0.3, 0.325, 0.35, 0.4]},
    analyse=_analyse_foot_radius,
)
SLOPE = Study(
    name="slope",
    title="Walking on a slope (Sec. 4.4, Fig. 10)",
    fixed={"foot_radius": 0.3, "step_height": 0.025},
    grid={"slope_deg": [float(a) for a in range(0, 51, 5)]},
    quick_grid={"slope_deg": [0.0, 10.0, 20.0, 30.0, 40.0, 50.0]},
    analyse=_analyse_slope,
    refine=_refine_slope,
)
ROUGH = Study(
    name="rough",
    title="Walking on rough terrain (Sec. 4.5, Fig. 11)",
    fixed={"foot_radius": 0.3, "step_height": 0.025},
    grid={"rough_height": [0.025, 0.05, 0.075, 0.1], "seed": list(range(5))},
    quick_grid={"rough_height": [0.025, 0.05, 0.075, 0.1], "seed": [0, 1]},
    analyse=_analyse_rough,
)
STUDIES: dict[str, Study] = {s.name: s for s in (BODY_HEIGHT, FOOT_RADIUS, SLOPE, ROUGH)}


def study_named(name: str) -> Study:
    if name not in STUDIES:
        raise HexgaitError(f"study {name!r} does not exist; available studies: {', '.join(STUDIES)}")
    return STUDIES[name]


# --- helpers ----------------------------------------------------------------------------------------------------


def _matches(row: dict[str, Any], fixed: dict[str, Any]) -> bool:
    return all(row.get(k) == v for k, v in fixed.items())


def _curves(rows: list[dict[str, Any]], axis: str, metric: str = "sum_rms_power_w") -> dict[float, list[tuple]]:
    curves: dict[float, list[tuple]] = {}
    for row in sorted(rows, key=lambda r: (r["step_height"], r[axis])):
        if row["status"] == "ok":
            curves.setdefault(row["step_height"], []).append((row[axis], row[metric]))
    return curves


def _argmin(curve: list[tuple]) -> float | None:
    return min(curve, key=lambda p: p[1])[0] if curve else None


def _failures(rows: list[dict[str, Any]]) -> list[str]:
    return [r["error"] for r in rows if r["status"] == "failed"]


def _table(rows: list[dict[str, Any]], order: list[str], path: Path) -> None:
    import pandas as pd

    frame = pd.DataFrame(rows).sort_values(order)
    frame.to_csv(path, index=False)


def _figure() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _plot_curves(curves: dict, xlabel: str, path: Path, title: str, marks: dict | None = None) -> None:
    plt = _figure()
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


def _plot_slope(rows: list[dict[str, Any]], path: Path) -> None:
    plt = _figure()
    figure, axis = plt.subplots(figsize=(7, 4.5))
    angles = [r["slope_deg"] for r in rows]
    axis.plot(angles, [r["sum_rms_power_w"] for r in rows], "k-", lw=0.8)
    for r in rows:
        style = "o" if _climbed(r) else ("v" if r["fell"] else "s")
        color = "tab:green" if _climbed(r) else ("tab:red" if r["fell"] else "tab:orange")
        axis.plot(r["slope_deg"], r["sum_rms_power_w"], style, color=color)
    axis.plot([], [], "o", color="tab:green", label="climbed")
    axis.plot([], [], "s", color="tab:orange", label="slipped")
    axis.plot([], [], "v", color="tab:red", label="fell")
    axis.set(xlabel="slope (°)", ylabel="sum of RMS motor powers (W)", title="Power vs slope (Fig. 10)")
    axis.set_yscale("log")
    axis.grid(alpha=0.3)
    axis.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def _plot_rough(summary: dict[float, dict[str, Any]], path: Path) -> None:
    plt = _figure()
    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    heights = [h * 1000 for h in summary]
    left.bar(heights, [s["mean_progress_share"] for s in summary.values()], width=12, label="mean progress share")
    left.plot(heights, [s["success_rate"] for s in summary.values()], "ko-", label="success rate")
    left.axhline(ROUGH_SUCCESS, color="k", ls=":", lw=0.8)
    left.set(xlabel="terrain maximum altitude (mm)", ylabel="share", title="progress on rough terrain (Fig. 11)")
    left.legend()
    right.plot(heights, [s["mean_lateral_deviation_m"] * 1000 for s in summary.values()], "o-", label="lateral (mm)")
    right.plot(heights, [s["mean_abs_heading_change_deg"] for s in summary.values()], "s-", label="|heading| (°)")
    right.set(xlabel="terrain maximum altitude (mm)", title="straightness")
    right.legend()
    for axis in (left, right):
        axis.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
