"""Walking on rough terrain (the paper's Sec. 4.5, Fig. 11): the fixed gait on random heightfields of rising
altitude, as an ensemble of seeds per altitude with confidence intervals (single rough walks are chaotic).

A walk *passes* when it does not fall, covers :data:`PROGRESS_BAND` of the commanded travel, and drifts sideways by
at most :data:`LATERAL_SHARE` of it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from hexgait.studies.statistics import SIGNIFICANCE, mean_interval, more_often, wilson_interval
from hexgait.studies.study import Claim, Row, Study, ok_rows

PROGRESS_BAND = (0.75, 1.25)  # distance over commanded travel
LATERAL_SHARE = 0.25  # largest sideways drift, as a share of the commanded travel
LOW, HIGH = 0.05, 0.075  # m: the paper's "fine" altitudes are ≤ LOW, its failing ones ≥ HIGH


def passed(row: Row) -> bool:
    """No fall, progress within the band, lateral drift within its share of the commanded travel."""
    if row["status"] != "ok" or row["fell"]:
        return False
    low, high = PROGRESS_BAND
    return (
        row["progress"] is not None
        and low <= row["progress"] <= high
        and row["lateral_deviation_m"] <= LATERAL_SHARE * row["commanded_distance_m"]
    )


def summarise(group: list[Row]) -> dict[str, Any]:
    """Pass rate and mean progress with 95 % intervals, falls and straightness of one altitude's walks."""
    ok = ok_rows(group)
    passes = sum(passed(r) for r in group)
    pass_low, pass_high = wilson_interval(passes, len(group))
    mean, low, high = mean_interval([r["progress"] for r in ok if r["progress"] is not None])
    return {
        "runs": len(group),
        "failed_to_simulate": len(group) - len(ok),
        "passed": passes,
        "pass_rate": passes / len(group) if group else math.nan,
        "pass_low": pass_low,
        "pass_high": pass_high,
        "fell": sum(bool(r["fell"]) for r in ok),
        "progress_mean": mean,
        "progress_low": low,
        "progress_high": high,
        "lateral_mean_m": float(np.mean([r["lateral_deviation_m"] for r in ok])) if ok else math.nan,
        "heading_mean_deg": float(np.mean([abs(r["heading_change_deg"]) for r in ok])) if ok else math.nan,
        "power_mean_w": float(np.mean([r["sum_rms_power_w"] for r in ok])) if ok else math.nan,
    }


class Rough(Study):
    name = "rough"
    title = "Walking on rough terrain (Sec. 4.5, Fig. 11)"
    fixed: ClassVar[dict[str, Any]] = {"foot_radius": 0.3, "step_height": 0.025}
    grid: ClassVar[dict[str, list[Any]]] = {"rough_height": [0.025, 0.05, 0.075, 0.1], "seed": list(range(20))}
    quick_grid: ClassVar[dict[str, list[Any]]] = {"rough_height": [0.025, 0.05, 0.075, 0.1], "seed": list(range(5))}
    table_order: ClassVar[list[str]] = ["rough_height", "seed"]

    def analyse(self, rows: list[Row]) -> dict[str, Any]:
        groups: dict[float, list[Row]] = {}
        for row in rows:
            groups.setdefault(row["rough_height"], []).append(row)
        return {"by_height_m": {h: summarise(g) for h, g in sorted(groups.items())}}

    def plot(self, rows: list[Row], findings: dict[str, Any], path: Path) -> None:
        from hexgait.plots.studies import plot_rough  # matplotlib only when a figure is drawn

        plot_rough(findings["by_height_m"], path)

    def claims(self, findings: dict[str, Any], relative_error: float) -> list[Claim]:
        by_height = findings["by_height_m"]
        low = [s for h, s in by_height.items() if h <= LOW + 1e-9]
        high = [s for h, s in by_height.items() if h >= HIGH - 1e-9]
        low_passed, low_runs = sum(s["passed"] for s in low), sum(s["runs"] for s in low)
        high_passed, high_runs = sum(s["passed"] for s in high), sum(s["runs"] for s in high)
        p_value = more_often(low_passed, low_runs, high_passed, high_runs) if low_runs and high_runs else 1.0
        agrees = p_value < SIGNIFICANCE and low_runs > 0 and low_passed * 2 >= low_runs
        ours = (
            "; ".join(
                f"{h * 1000:g} mm: {s['passed']}/{s['runs']} pass ({s['pass_low']:.0%}–{s['pass_high']:.0%}), "
                f"progress {s['progress_mean']:.0%}"
                for h, s in by_height.items()
            )
            + f"; Fisher p = {p_value:.3g}"
        )
        reason = (
            "Same mechanism: the blind gait puts feet down at a fixed height; on high rocks they land early or "
            "late, the body tilts and drags."
            if agrees
            else "The fixed gait degrades with the altitude, but with our foot and body geometry not at the same "
            "altitude as the paper's robot, or not clearly enough for this many seeds."
        )
        low_band, high_band = PROGRESS_BAND
        test = (
            f"a walk passes with no fall, progress in [{low_band:.0%}, {high_band:.0%}] of the commanded travel and "
            f"lateral drift ≤ {LATERAL_SHARE:.0%} of it; walks at ≤ {LOW * 1000:g} mm pass more often than at "
            f"≥ {HIGH * 1000:g} mm (Fisher's exact test, one-sided p < {SIGNIFICANCE:g}) and at least half of "
            "them pass; intervals are 95 % (Wilson for rates, Student t for means)"
        )
        return [
            Claim("fixed gait on rough terrain", "fine at 25–50 mm, fails at 75–100 mm", ours, agrees, test, reason)
        ]

    def report_table(self, rows: list[Row]) -> list[str]:
        findings = self.analyse(rows)
        lines = [
            "| max altitude (mm) | walks | pass (95 % CI) | fell | progress (95 % CI) | lateral (mm) | "
            "heading (°) | Σ RMS power (W) |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        for h, s in findings["by_height_m"].items():
            lines.append(
                f"| {h * 1000:g} | {s['runs']} | {s['passed']} ({s['pass_low']:.0%}–{s['pass_high']:.0%}) | "
                f"{s['fell']} | {s['progress_mean']:.0%} ({s['progress_low']:.0%}–{s['progress_high']:.0%}) | "
                f"{s['lateral_mean_m'] * 1000:.1f} | {s['heading_mean_deg']:.1f} | {s['power_mean_w']:.3f} |"
            )
        return lines
