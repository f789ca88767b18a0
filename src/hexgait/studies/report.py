"""`hexgait reproduce`: the paper's four studies in one command, and a report that puts each of its claims beside
ours — whether they agree, and the physical reason where they differ."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hexgait import __version__
from hexgait.studies.presets import STEP_HEIGHTS, STUDIES, StudyRun, run_study
from hexgait.studies.runner import Execution
from hexgait.studies.store import ResultsStore


@dataclass(frozen=True)
class Claim:
    """One of the paper's claims, our value, and the verdict."""

    claim: str
    paper: str
    ours: str
    agrees: bool
    reason: str


def reproduce(
    out: Path, quick: bool = False, execution: Execution | None = None, robot: str | None = None
) -> tuple[Path, list[StudyRun], float]:
    """Run the four studies into ``out/results.sqlite``, write ``out/REPORT.md``; returns it, the runs, the time."""
    started = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    runs = []
    with ResultsStore(out / "results.sqlite") as store:
        for study in STUDIES.values():
            runs.append(run_study(study, store, out, quick, execution, robot))
    elapsed = time.perf_counter() - started
    report = out / "REPORT.md"
    report.write_text(render_report(runs, quick, elapsed), encoding="utf-8")
    return report, runs, elapsed


def claims(runs: dict[str, StudyRun]) -> list[Claim]:
    """The paper's claims against our findings."""
    return [
        _body_height_claim(runs["body-height"].findings),
        _foot_radius_claim(runs["foot-radius"].findings),
        *_slope_claims(runs["slope"].findings),
        _rough_claim(runs["rough"].findings),
    ]


def _mm(value: float | None) -> str:
    return "—" if value is None else f"{value * 1000:g} mm"


def _body_height_claim(findings: dict[str, Any]) -> Claim:
    optimum = findings["optimal_body_height_m"]
    near = [s for s, h in optimum.items() if h is not None and abs(h - 0.0625) <= 0.0125 + 1e-9]
    agrees = len(near) * 2 > len(optimum)
    ours = "; ".join(f"step {s * 1000:g} mm: {_mm(h)}" for s, h in optimum.items())
    reason = (
        "The minimum comes from how the load is shared between the joints as the legs fold or stretch; the paper's "
        "link lengths are unknown and ours are estimates, so the posture at a given height, and with it the optimum, "
        "can differ."
        if not agrees
        else "Same mechanism: at the extremes one joint carries most of the load (the femur when folded low, the "
        "tibia and tarsus when stretched high)."
    )
    return Claim("optimal body height", "≈ 62.5 mm for most step heights", ours, agrees, reason)


def _foot_radius_claim(findings: dict[str, Any]) -> Claim:
    minimal = findings["minimal_collision_free_radius_m"]
    values = [r for r in minimal.values() if r is not None]
    agrees = bool(values) and all(0.2875 - 1e-9 <= r <= 0.325 + 1e-9 for r in values)
    ours = "; ".join(f"step {s * 1000:g} mm: {_mm(r)}" for s, r in minimal.items())
    if not values:
        reason = "No radius in the grid was free of self-collisions."
    elif agrees:
        reason = "Same mechanism: below it the legs hit the body (counted as self-collisions)."
    else:
        reason = (
            "Leg–body interference depends on the body's outline and the servo housings, which the paper does not "
            "give; with our estimated geometry the legs clear the body down to a different radius, and below "
            "275 mm the leg's joint limits, not collisions, end the range."
        )
    return Claim("minimal foot radius, set by leg–body interference", "300–312.5 mm", ours, agrees, reason)


def _slope_claims(findings: dict[str, Any]) -> list[Claim]:
    steepest = findings["max_climbable_slope_deg"]
    slip = findings["first_slip_deg"]
    rising = findings["power_rises_with_slope"]
    power = findings["power_w"]
    power_text = ", ".join(f"{a:g}°: {p:.2f} W" for a, p in power[:: max(1, len(power) // 5)])
    climb_ok = steepest is not None and 40.0 <= steepest <= 47.5
    slip_ok = slip is not None and 35.0 <= slip <= 47.5
    return [
        Claim(
            "power rises with the slope",
            "clearly rising with the slope (dipping at 40–45° only because the robot slips)",
            power_text,
            rising,
            "Same mechanism: the joints hold a growing share of the weight against gravity."
            if rising
            else "The torques that hold the body up are spread over more joints as the slope grows, and the "
            "servos' PI loops add power of their own at every target step; the rise is small next to that.",
        ),
        Claim(
            "largest slope climbed (no fall, no slip)",
            "45° (slipping at 40–45°, falling beyond)",
            f"{steepest:g}° (first slip at {slip if slip is not None else '—'}°)" if steepest is not None else "none",
            climb_ok and slip_ok,
            "Same mechanism: at μ = 1 the feet reach the edge of the friction cone near 45°."
            if climb_ok and slip_ok
            else "The feet slide earlier than tan θ = μ predicts because the stance legs already press sideways "
            "against each other (internal forces of an over-constrained stance held by stiff position servos), "
            "using up part of the friction; see docs/physics.md.",
        ),
    ]


def _rough_claim(findings: dict[str, Any]) -> Claim:
    by_height = findings["by_height_m"]
    low = [by_height[h]["success_rate"] for h in by_height if h <= 0.05 + 1e-9]
    high = [by_height[h]["success_rate"] for h in by_height if h >= 0.075 - 1e-9]
    agrees = bool(low and high) and min(low) >= 0.5 and max(high) < min(low)
    ours = "; ".join(
        f"{h * 1000:g} mm: {s['success_rate']:.0%} get through, progress {s['mean_progress_share']:.0%}"
        for h, s in by_height.items()
    )
    reason = (
        "Same mechanism: the blind gait puts feet down at a fixed height; on high rocks they land early or late, "
        "the body tilts and drags."
        if agrees
        else "The success threshold (half the commanded travel, no fall) and our foot and body geometry decide "
        "where the fixed gait gives out; it degrades with the altitude, but not at the same altitude as the "
        "paper's robot."
    )
    return Claim("fixed gait on rough terrain", "fine at 25–50 mm, fails at 75–100 mm", ours, agrees, reason)


def render_report(runs: list[StudyRun], quick: bool, elapsed: float) -> str:
    """REPORT.md: the claims table, the figures and the numbers of every study."""
    by_name = {run.name: run for run in runs}
    points = sum(len(run.rows) for run in runs)
    simulated = sum(s.simulated_s for run in runs for s in run.sweeps)
    wall = sum(s.wall_time_s for run in runs for s in run.sweeps)
    lines = [
        "# Reproduction of Sion, Birglen & Vande Wouwer, *Gait simulation of an hexapodal robot*",
        "",
        f"Generated by `hexgait reproduce{' --quick' if quick else ''}` (hexgait {__version__}): {points} walks, "
        f"{elapsed:.0f} s in all, sweep throughput {simulated / wall if wall else 0:.1f} simulated seconds per wall "
        "second. Every walk: wave gait, 10 mm/s, 6 s cycle, μ = 1, one full cycle measured from the standing "
        "stance, the `coppeliasim` servo model (the paper's PID gains and limits), MuJoCo at the default timestep. "
        "The robot is `robots/eye_on_juliet.toml`, whose link lengths and masses are estimates (the paper gives "
        "none): a disagreement below is a finding about that robot, not an error to tune away — nothing was tuned "
        "to the paper's numbers.",
        "",
        "## The paper's claims",
        "",
        "| claim | paper | ours | agrees | why |",
        "| --- | --- | --- | --- | --- |",
    ]
    for c in claims(by_name):
        lines.append(f"| {c.claim} | {c.paper} | {c.ours} | {'yes' if c.agrees else 'no'} | {c.reason} |")
    for run in runs:
        study = STUDIES[run.name]
        lines += ["", f"## {study.title}", "", f"![{run.name}]({run.figure.name})", ""]
        ok = [r for r in run.rows if r["status"] == "ok"]
        failed = [r for r in run.rows if r["status"] == "failed"]
        lines.append(
            f"{len(run.rows)} walks ({len(failed)} could not run); table: [{run.table.name}]({run.table.name})."
        )
        if failed:
            axes = list(study.grid)
            lines += ["", "Walks that could not run:", ""]
            lines += [f"- {', '.join(f'{a} = {r.get(a)}' for a in axes)}: {r['error']}" for r in failed[:8]]
        lines += ["", *_study_table(run.name, ok)]
    return "\n".join(lines) + "\n"


def _study_table(name: str, rows: list[dict[str, Any]]) -> list[str]:
    if name in ("body-height", "foot-radius"):
        axis = "body_height" if name == "body-height" else "foot_radius"
        values = sorted({r[axis] for r in rows})
        steps = [s for s in STEP_HEIGHTS if any(r["step_height"] == s for r in rows)]
        header = f"| {axis.replace('_', ' ')} (mm) | " + " | ".join(f"step {s * 1000:g} mm (W)" for s in steps) + " |"
        out = [header, "| --- |" + " --- |" * len(steps)]
        for value in values:
            cells = []
            for s in steps:
                row = next((r for r in rows if r[axis] == value and r["step_height"] == s), None)
                mark = "" if row is None or not row["collisions"] else f" ({row['collisions']} collisions)"
                cells.append("—" if row is None else f"{row['sum_rms_power_w']:.3f}{mark}")
            out.append(f"| {value * 1000:g} | " + " | ".join(cells) + " |")
        return out
    if name == "slope":
        out = [
            "| slope (°) | Σ RMS power (W) | distance (mm) | largest slide (mm) | slipped | fell |",
            "| --- | --- | --- | --- | --- | --- |",
        ]
        for r in sorted(rows, key=lambda r: r["slope_deg"]):
            out.append(
                f"| {r['slope_deg']:g} | {r['sum_rms_power_w']:.3f} | {r['distance_m'] * 1000:.1f} | "
                f"{r['max_slip_m'] * 1000:.1f} | {'yes' if r['slipped'] else 'no'} | {'yes' if r['fell'] else 'no'} |"
            )
        return out
    out = [
        "| max altitude (mm) | seed | distance (mm) | lateral (mm) | heading (°) | fell | Σ RMS power (W) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in sorted(rows, key=lambda r: (r["rough_height"], r["seed"])):
        out.append(
            f"| {r['rough_height'] * 1000:g} | {r['seed']} | {r['distance_m'] * 1000:.1f} | "
            f"{r['lateral_deviation_m'] * 1000:.1f} | {r['heading_change_deg']:.1f} | {'yes' if r['fell'] else 'no'} | "
            f"{r['sum_rms_power_w']:.3f} |"
        )
    return out
