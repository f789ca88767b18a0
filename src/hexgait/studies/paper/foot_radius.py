"""Optimal foot placement (the paper's Sec. 4.3, Fig. 9): Σ RMS power against the radius of the foot circle, and
the smallest radius free of leg–body interference."""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

from hexgait.studies.paper import STEP_HEIGHTS
from hexgait.studies.paper.body_height import power_table
from hexgait.studies.study import Claim, Row, Study, failures, power_curves

PAPER_RANGE = (0.3, 0.3125)  # m: the paper's minimal radii (300 mm for steps below 50 mm, 312.5 mm above 75 mm)
GRID_STEP = 0.0125  # m, the paper's and ours


class FootRadius(Study):
    name = "foot-radius"
    title = "Optimal foot placement (Sec. 4.3, Fig. 9)"
    fixed: ClassVar[dict[str, Any]] = {"body_height": 0.0625}
    grid: ClassVar[dict[str, list[Any]]] = {
        "step_height": STEP_HEIGHTS,
        "foot_radius": [round(0.275 + GRID_STEP * k, 6) for k in range(11)],
    }
    quick_grid: ClassVar[dict[str, list[Any]]] = {
        "step_height": [0.025, 0.1],
        "foot_radius": [0.275, 0.3, 0.325, 0.35, 0.4],
    }
    table_order: ClassVar[list[str]] = ["step_height", "foot_radius"]

    def analyse(self, rows: list[Row]) -> dict[str, Any]:
        curves = power_curves(rows, "foot_radius")
        collisions = power_curves(rows, "foot_radius", "collisions")
        minimal = {}
        for step, points in collisions.items():
            hits = [r for r, c in points if c > 0]
            # the smallest radius from which every larger radius is collision-free
            minimal[step] = min((r for r, c in points if c == 0 and all(h < r for h in hits)), default=None)
        return {
            "minimal_collision_free_radius_m": minimal,
            "optimal_radius_m": {s: min(c, key=lambda p: p[1])[0] for s, c in curves.items()},
            "power_w": curves,
            "collisions": collisions,
            "failed": failures(rows),
        }

    def plot(self, rows: list[Row], findings: dict[str, Any], path: Path) -> None:
        from hexgait.plots.studies import plot_power_curves  # matplotlib only when a figure is drawn

        plot_power_curves(
            findings["power_w"],
            "foot circle radius (mm)",
            path,
            "Sum of RMS motor powers vs foot radius (Fig. 9); × self-collisions",
            marks=findings["collisions"],
        )

    def claims(self, findings: dict[str, Any], relative_error: float) -> list[Claim]:
        minimal = findings["minimal_collision_free_radius_m"]
        values = [r for r in minimal.values() if r is not None]
        low, high = PAPER_RANGE[0] - GRID_STEP, PAPER_RANGE[1] + GRID_STEP
        agrees = bool(values) and all(low - 1e-9 <= r <= high + 1e-9 for r in values)
        ours = "; ".join(
            f"step {s * 1000:g} mm: {'—' if r is None else f'{r * 1000:g} mm'}" for s, r in minimal.items()
        )
        if not values:
            reason = "No radius in the grid was free of self-collisions."
        elif agrees:
            reason = "Same mechanism: below it the legs hit the body (counted as self-collisions)."
        else:
            reason = (
                "Leg–body interference depends on the body's outline and the servo housings, which the paper does "
                "not give; with our estimated geometry the legs clear the body down to a different radius, and "
                "below 275 mm the leg's joint limits, not collisions, end the range."
            )
        test = (
            "every step height's smallest collision-free radius within one grid step (12.5 mm) of the paper's "
            f"300–312.5 mm, i.e. in [{low * 1000:g}, {high * 1000:g}] mm; collisions are counts, not subject to "
            "the numerical error"
        )
        return [Claim("minimal foot radius, set by leg–body interference", "300–312.5 mm", ours, agrees, test, reason)]

    def report_table(self, rows: list[Row]) -> list[str]:
        return power_table(rows, "foot_radius")
