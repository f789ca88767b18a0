"""Walking on a slope (the paper's Sec. 4.4, Fig. 10): Σ RMS power against the slope, the largest slope climbed
without slipping (bisected to :data:`RESOLUTION`), and where the feet start to slip and the robot stops climbing."""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from hexgait.studies.statistics import SIGNIFICANCE, increasing_trend
from hexgait.studies.study import Claim, Row, Runner, Study, failures, ok_rows

RESOLUTION = 0.5  # degrees, for the largest slope climbed without slipping
PAPER_GRID = 5.0  # degrees between the paper's slopes
PAPER_TRAVERSED, PAPER_FIRST_SLIP = 45.0, 40.0


def climbed(row: Row) -> bool:
    """Up the slope without falling or slipping."""
    return row["status"] == "ok" and not row["fell"] and not row["slipped"] and row["distance_m"] > 0


def traversed(row: Row) -> bool:
    """Up the slope without falling, slipping or not (the paper's robot climbs 40–45° while slipping)."""
    return row["status"] == "ok" and not row["fell"] and row["distance_m"] > 0


def outcome(row: Row) -> str:
    return "climbed" if climbed(row) else ("fell" if row["fell"] else "slipped")


class Slope(Study):
    name = "slope"
    title = "Walking on a slope (Sec. 4.4, Fig. 10)"
    fixed: ClassVar[dict[str, Any]] = {"foot_radius": 0.3, "step_height": 0.025}
    grid: ClassVar[dict[str, list[Any]]] = {"slope_deg": [float(a) for a in range(0, 51, 5)]}
    quick_grid: ClassVar[dict[str, list[Any]]] = {"slope_deg": [0.0, 10.0, 20.0, 30.0, 40.0, 50.0]}
    table_order: ClassVar[list[str]] = ["slope_deg"]

    def refine(self, rows: list[Row], fixed: dict[str, Any], run: Runner, at_once: int = 1) -> list[Row]:
        """Bisect between the steepest slope of the grid climbed and the gentlest steeper one not climbed. With two
        walks at once, each bisection walks beside its middle the next middle if that one is climbed."""
        angles = [r["slope_deg"] for r in ok_rows(rows)]
        up = [r["slope_deg"] for r in ok_rows(rows) if climbed(r)]
        if not up:
            return []
        low = max(up)
        high = min((a for a in angles if a > low), default=None)
        refined: list[Row] = []
        ahead: dict[float, Row] = {}
        while high is not None and high - low > RESOLUTION:
            middle = _middle(low, high)
            if middle not in ahead:
                guess = _middle(middle, high)
                slopes = [middle, guess] if at_once > 1 and high - middle > RESOLUTION else [middle]
                ahead = dict(zip(slopes, run([{**fixed, "slope_deg": a} for a in slopes]), strict=True))
            row = ahead.pop(middle)
            refined.append(row)
            low, high = (middle, high) if climbed(row) else (low, middle)
        return refined

    def analyse(self, rows: list[Row]) -> dict[str, Any]:
        ok = sorted(ok_rows(rows), key=lambda r: r["slope_deg"])
        up = [r["slope_deg"] for r in ok if climbed(r)]
        steepest = max(up, default=None)
        power = [(r["slope_deg"], r["sum_rms_power_w"]) for r in ok if climbed(r)]
        rho, p_value = increasing_trend([a for a, _ in power], [w for _, w in power])
        return {
            "max_climbable_slope_deg": steepest,
            "first_failure_deg": min(
                (r["slope_deg"] for r in ok if steepest is not None and r["slope_deg"] > steepest), default=None
            ),
            "max_traversed_slope_deg": max((r["slope_deg"] for r in ok if traversed(r)), default=None),
            "first_slip_deg": min((r["slope_deg"] for r in ok if r["slipped"]), default=None),
            "first_fall_deg": min((r["slope_deg"] for r in ok if r["fell"]), default=None),
            "power_trend_spearman_rho": rho,
            "power_trend_p_value": p_value,
            "power_rise_fraction": _fitted_rise(power),
            "power_w": power,
            "failed": failures(rows),
        }

    def plot(self, rows: list[Row], findings: dict[str, Any], path: Path) -> None:
        from hexgait.plots.studies import plot_slope  # matplotlib only when a figure is drawn

        ok = sorted(ok_rows(rows), key=lambda r: r["slope_deg"])
        plot_slope([(r["slope_deg"], r["sum_rms_power_w"], outcome(r)) for r in ok], path)

    def claims(self, findings: dict[str, Any], relative_error: float) -> list[Claim]:
        return [self._power_claim(findings, relative_error), self._climb_claim(findings)]

    def _power_claim(self, findings: dict[str, Any], relative_error: float) -> Claim:
        rho, p_value, rise = (
            findings["power_trend_spearman_rho"],
            findings["power_trend_p_value"],
            findings["power_rise_fraction"],
        )
        power = findings["power_w"]
        significant = p_value < SIGNIFICANCE and rise is not None and rise > 2.0 * relative_error
        values = ", ".join(f"{a:g}°: {w:.2f} W" for a, w in power[:: max(1, len(power) // 5)])
        rise_text = "—" if rise is None else f"{rise:+.1%}"
        ours = f"{values}; Spearman ρ = {rho:.2f} (p = {p_value:.3f}), fitted rise {rise_text}"
        reason = (
            "Same mechanism: the joints hold a growing share of the weight against gravity."
            if significant
            else "The rise is not larger than the numerical error, or not consistent in rank: the torques that hold "
            "the body up are spread over more joints as the slope grows, and the servos' PI loops add power of their "
            "own at every target step, so the slope's share is small next to that."
        )
        test = (
            f"over the slopes climbed, Spearman's ρ > 0 with one-sided p < {SIGNIFICANCE:g}, and the least-squares "
            f"rise from the gentlest to the steepest exceeds twice the measured numerical error ({relative_error:.1%})"
        )
        return Claim(
            "power rises with the slope",
            "clearly rising with the slope (dipping at 40–45° only because the robot slips)",
            ours,
            significant,
            test,
            reason,
        )

    def _climb_claim(self, findings: dict[str, Any]) -> Claim:
        steepest, traversed_deg, slip = (
            findings["max_climbable_slope_deg"],
            findings["max_traversed_slope_deg"],
            findings["first_slip_deg"],
        )
        agrees = (
            traversed_deg is not None
            and slip is not None
            and abs(traversed_deg - PAPER_TRAVERSED) <= PAPER_GRID
            and abs(slip - PAPER_FIRST_SLIP) <= PAPER_GRID
        )

        def deg(value: float | None) -> str:
            return "—" if value is None else f"{value:g}°"

        ours = (
            f"climbed up to {deg(traversed_deg)}, feet slipping from {deg(slip)}; without any slip up to "
            f"{deg(steepest)} (bisected to {RESOLUTION:g}°)"
        )
        reason = (
            "Same mechanism: at μ = 1 the feet reach the edge of the friction cone as the slope nears 45°."
            if agrees
            else "The feet slide earlier than tan θ = μ predicts because the stance legs already press sideways "
            "against each other (internal forces of an over-constrained stance held by stiff position servos), "
            "using up part of the friction; see docs/physics.md."
        )
        test = (
            f"the steepest slope climbed without falling (slipping allowed) within ±{PAPER_GRID:g}° (the paper's "
            f"grid) of 45°, and the first slip within ±{PAPER_GRID:g}° of 40°"
        )
        return Claim(
            "largest slope climbed",
            "45°, the feet slipping from 40°; beyond 45° the robot falls",
            ours,
            agrees,
            test,
            reason,
        )

    def report_table(self, rows: list[Row]) -> list[str]:
        lines = [
            "| slope (°) | Σ RMS power (W) | distance (mm) | largest slide (mm) | slipped | fell |",
            "| --- | --- | --- | --- | --- | --- |",
        ]
        for r in sorted(ok_rows(rows), key=lambda r: r["slope_deg"]):
            lines.append(
                f"| {r['slope_deg']:g} | {r['sum_rms_power_w']:.3f} | {r['distance_m'] * 1000:.1f} | "
                f"{r['max_slip_m'] * 1000:.1f} | {'yes' if r['slipped'] else 'no'} | {'yes' if r['fell'] else 'no'} |"
            )
        return lines


def _middle(low: float, high: float) -> float:
    return float(f"{(low + high) / 2:.6g}")


def _fitted_rise(power: list[tuple[float, float]]) -> float | None:
    """Rise of the least-squares line through (slope, power) from the gentlest to the steepest slope, relative to
    the line's value at the gentlest; None with fewer than two points."""
    if len(power) < 2:
        return None
    angles, watts = np.array(power).T
    slope, intercept = np.polyfit(angles, watts, 1)
    start = slope * angles.min() + intercept
    return float(slope * (angles.max() - angles.min()) / start)
