"""Optimal body height (the paper's Sec. 4.2, Fig. 8): Σ RMS power against body height, one curve per step height."""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

from hexgait.studies.paper import STEP_HEIGHTS
from hexgait.studies.study import Claim, Row, Study, failures, power_curves

PAPER_OPTIMUM = 0.0625  # m


def near_optimal(curve: list[tuple[float, float]], relative_error: float) -> list[float]:
    """The axis values whose power is within the numerical error of the curve's minimum: ``P ≤ P_min (1 + 2 e)``
    (either value may be off by e); the optimum cannot be placed more precisely than this band."""
    lowest = min(p for _, p in curve)
    return [x for x, p in curve if p <= lowest * (1.0 + 2.0 * relative_error)]


class BodyHeight(Study):
    name = "body-height"
    title = "Optimal body height (Sec. 4.2, Fig. 8)"
    fixed: ClassVar[dict[str, Any]] = {"foot_radius": 0.35}
    grid: ClassVar[dict[str, list[Any]]] = {
        "step_height": STEP_HEIGHTS,
        "body_height": [round(0.025 + 0.0125 * k, 6) for k in range(15)],
    }
    quick_grid: ClassVar[dict[str, list[Any]]] = {
        "step_height": [0.025, 0.1],
        "body_height": [0.025, 0.05, 0.0625, 0.075, 0.1, 0.15, 0.2],
    }
    table_order: ClassVar[list[str]] = ["step_height", "body_height"]

    def analyse(self, rows: list[Row]) -> dict[str, Any]:
        curves = power_curves(rows, "body_height")
        optimum = {step: min(curve, key=lambda p: p[1])[0] for step, curve in curves.items()}
        return {"optimal_body_height_m": optimum, "power_w": curves, "failed": failures(rows)}

    def plot(self, rows: list[Row], findings: dict[str, Any], path: Path) -> None:
        from hexgait.plots.studies import plot_power_curves  # matplotlib only when a figure is drawn

        plot_power_curves(
            findings["power_w"], "body height (mm)", path, "Sum of RMS motor powers vs body height (Fig. 8)"
        )

    def claims(self, findings: dict[str, Any], relative_error: float) -> list[Claim]:
        bands = {s: near_optimal(curve, relative_error) for s, curve in findings["power_w"].items()}
        holds = [s for s, band in bands.items() if min(band) - 1e-9 <= PAPER_OPTIMUM <= max(band) + 1e-9]
        agrees = len(holds) * 2 > len(bands)
        ours = "; ".join(
            f"step {s * 1000:g} mm: minimum at {findings['optimal_body_height_m'][s] * 1000:g} mm, "
            f"within the error {min(band) * 1000:g}–{max(band) * 1000:g} mm"
            for s, band in bands.items()
        )
        reason = (
            "Same mechanism: at the extremes one joint carries most of the load (the femur when folded low, the "
            "tibia and tarsus when stretched high)."
            if agrees
            else "The minimum comes from how the load is shared between the joints as the legs fold or stretch; "
            "the paper's link lengths are unknown and ours are estimates, so the posture at a given height, and "
            "with it the optimum, can differ."
        )
        test = (
            f"62.5 mm lies in the band of body heights whose power is within twice the measured numerical error "
            f"({relative_error:.1%}) of the curve's minimum, for more than half of the step heights"
        )
        return [Claim("optimal body height", "≈ 62.5 mm for most step heights", ours, agrees, test, reason)]

    def report_table(self, rows: list[Row]) -> list[str]:
        return power_table(rows, "body_height")


def power_table(rows: list[Row], axis: str) -> list[str]:
    """Σ RMS power by the axis (rows) and the step height (columns), with the self-collisions of each walk."""
    ok = [r for r in rows if r["status"] == "ok"]
    values = sorted({r[axis] for r in ok})
    steps = [s for s in STEP_HEIGHTS if any(r["step_height"] == s for r in ok)]
    header = f"| {axis.replace('_', ' ')} (mm) | " + " | ".join(f"step {s * 1000:g} mm (W)" for s in steps) + " |"
    lines = [header, "| --- |" + " --- |" * len(steps)]
    for value in values:
        cells = []
        for s in steps:
            row = next((r for r in ok if r[axis] == value and r["step_height"] == s), None)
            mark = "" if row is None or not row["collisions"] else f" ({row['collisions']} collisions)"
            cells.append("—" if row is None else f"{row['sum_rms_power_w']:.3f}{mark}")
        lines.append(f"| {value * 1000:g} | " + " | ".join(cells) + " |")
    return lines
