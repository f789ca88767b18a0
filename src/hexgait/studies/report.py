"""`hexgait reproduce`: the paper's studies in one command, and a report that puts each of its claims beside ours —
the verdict, the test and tolerance it rests on, and the physical reason where they differ.

Everything in the report but its timing line is a function of the inputs (the code, the robot, the options):
rerunning it on a store that holds its walks gives the same report.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hexgait import __version__
from hexgait.fingerprint import platform_text, source_fingerprint
from hexgait.studies.numerics import REFINEMENTS, NumericalError, numerical_errors
from hexgait.studies.registry import STUDIES
from hexgait.studies.runner import Execution, SweepSummary
from hexgait.studies.store import ResultsStore
from hexgait.studies.study import Claim, Study, StudyRun, run_study, scenario_runner

ERROR_METRICS = ("sum_rms_power_w", "energy_j", "electrical_energy_j", "distance_m")
"""The metrics whose numerical error the report measures, on the paper's walk."""

FIRST_RELEASE = "c0eaa5f"
"""The first release's reproduction (2026-12-13), the figures of which the report says how they moved."""
FIRST_RELEASE_WALK = {
    "sum_rms_power_w": "1.901",
    "energy_j": "5.454",
    "electrical_energy_j": "91.46",
    "distance_m": "0.05981",
}
"""The paper's walk in the first release (its ``hexgait walk --json``)."""
FIRST_RELEASE_CLAIMS = {
    "optimal body height": "step 25 mm: 62.5 mm; step 50 mm: 25 mm; step 75 mm: 25 mm; step 100 mm: 25 mm",
    "minimal foot radius, set by leg–body interference": (
        "step 25 mm: 287.5 mm; step 50 mm: 287.5 mm; step 75 mm: 287.5 mm; step 100 mm: 300 mm"
    ),
    "power rises with the slope": (
        "0°: 2.39 W, 5°: 2.50 W, 10°: 2.50 W, 15°: 2.46 W, 20°: 2.57 W, 25°: 2.62 W, 30°: 2.54 W, 32.5°: 2.47 W"
    ),
    "largest slope climbed": "32.5° without any slip (first slip at 32.8125°)",
    "fixed gait on rough terrain": (
        "5 seeds a height, got through (no fall): 25 mm 100 %, progress 127 %; 50 mm 60 %, 69 %; 75 mm 20 %, 27 %; "
        "100 mm 20 %, −32 %"
    ),
}
"""Our side of each claim in the first release's report, paraphrased from its REPORT.md."""
_PHYSICS_MOVED = (
    "The physics: the first release's `noslip` pass (implicitfast, 0.25 ms) removed energy that the converged "
    "contact keeps, and its metrics did not converge with the step; now elliptic friction cones with impratio 100, "
    "RK4 at 2 ms, and each step integrated by the trapezoidal rule (docs/physics.md)."
)
_MOVED_WHY = {
    "optimal body height": (
        "The physics, as for the paper's walk; the verdict now also gives the heights within the numerical error of "
        "the minimum."
    ),
    "minimal foot radius, set by leg–body interference": (
        "The physics, as for the paper's walk; the smallest radius without a self-collision is set by the legs' and "
        "the body's geometry, which the contact model does not change."
    ),
    "power rises with the slope": _PHYSICS_MOVED,
    "largest slope climbed": (
        "The physics: the `noslip` pass held loaded feet harder (0.06 mm of creep in 6 s on 20°, now 0.37 mm), so "
        "a stance foot now slides past the slip limit on a gentler slope. Where the feet start to slip a walk is "
        "ill-conditioned: at some steps it moves by 15 % (docs/physics.md)."
    ),
    "fixed gait on rough terrain": (
        "The protocol: single rough walks are chaotic (seed-to-seed spread about 25 %), so each height is now an "
        "ensemble of 20 seeds with its 95 % interval, and a walk passes only with its progress within the band "
        "(the first release counted every walk that did not fall)."
    ),
}


@dataclass(frozen=True)
class Reproduction:
    """What `reproduce` did: the report's path, the studies, the numerical errors, the sweeps of the timestep
    check, and the wall time in all."""

    report: Path
    runs: list[StudyRun]
    errors: dict[str, NumericalError]
    checks: list[SweepSummary]
    elapsed_s: float

    @property
    def sweeps(self) -> list[SweepSummary]:
        return [s for run in self.runs for s in run.sweeps] + self.checks


def reproduce(
    out: Path,
    quick: bool = False,
    execution: Execution | None = None,
    robot: str | None = None,
    overrides: dict[str, Any] | None = None,
    controllers: tuple[str, ...] | None = None,
) -> Reproduction:
    """Run every registered study and the timestep check into ``out/results.sqlite``; write ``out/REPORT.md``.
    ``controllers`` (None: each study's default) are those the studies that compare controllers compare; the
    others walk the paper's fixed gait."""
    started = time.perf_counter()
    execution = execution or Execution()
    overrides = dict(overrides or {})
    out.mkdir(parents=True, exist_ok=True)
    checks: list[SweepSummary] = []
    with ResultsStore(out / "results.sqlite") as store:
        runs = [
            run_study(study, store, out, quick, execution, robot, overrides, compared(study, controllers))
            for study in STUDIES.values()
        ]
        check = scenario_runner(store, execution, robot, "timestep check", checks)
        errors = numerical_errors(overrides, ERROR_METRICS, check)
    elapsed = time.perf_counter() - started
    report = out / "REPORT.md"
    result = Reproduction(report, runs, errors, checks, elapsed)
    report.write_text(render_report(result, quick, overrides, controllers, robot), encoding="utf-8")
    return result


def compared(study: Study, controllers: tuple[str, ...] | None) -> tuple[str, ...] | None:
    """The controllers ``reproduce`` hands a study: the list to one that compares controllers, none to another."""
    return controllers if study.default_controllers is not None else None


def timing_line(sweeps: list[SweepSummary], elapsed: float) -> str:
    """How many walks were reused and run, and how fast: the one line of a report that may change on a rerun."""
    s = SweepSummary.combine(sweeps)
    if s.ran == 0:
        return f"Timing: all {s.total} walks reused from the store, none run; {elapsed:.0f} s in all."
    return (
        f"Timing: {s.total} walks, {s.skipped} reused from the store and {s.ran} run ({s.simulated_s:.0f} simulated "
        f"seconds in {s.wall_time_s:.0f} s of sweeps, {s.throughput:.1f} simulated seconds per wall second); "
        f"{elapsed:.0f} s in all."
    )


def render_report(
    result: Reproduction,
    quick: bool,
    overrides: dict[str, Any],
    controllers: tuple[str, ...] | None = None,
    robot: str | None = None,
) -> str:
    """REPORT.md: the protocol, the numerical error, what moved since the first release (a full run with the
    defaults only: the first release's figures are of one), the claims table, and every study's figure and
    table."""
    power_error = result.errors["sum_rms_power_w"].relative_error
    claims = [c for run in result.runs for c in run.study.claims(run.findings, power_error)]
    as_first_release = not quick and not overrides and controllers is None and robot is None
    warmup = overrides.get("warmup_cycles", 0)
    window = (
        "one full cycle measured from the standing stance (no warm-up: the paper's protocol)"
        if warmup == 0
        else f"one full cycle measured after {warmup} warm-up cycle(s)"
    )
    options = "".join(f" --{k.replace('_', '-')} {v}" for k, v in sorted(overrides.items()))
    options += f" --controller {','.join(controllers)}" if controllers else ""
    lines = [
        "# Reproduction of Sion, Birglen & Vande Wouwer, *Gait simulation of an hexapodal robot*",
        "",
        f"Generated by `hexgait reproduce{' --quick' if quick else ''}{options}` (hexgait {__version__}, source "
        f"fingerprint `{source_fingerprint()}`; {platform_text()}). Every walk: wave gait, 10 mm/s, 6 s cycle, "
        f"μ = 1, {window}, the `coppeliasim` servo model (the paper's PID gains and limits), MuJoCo at the default "
        "timestep. The robot is `robots/eye_on_juliet/`, whose link lengths and masses are estimates (the paper "
        "gives none): a disagreement below is a finding about that robot, not an error to tune away — nothing was "
        "tuned to the paper's numbers. Another CPU's vector paths change the walks' last bits and, through rough "
        "ground's chaos, which rough walks pass (within their intervals).",
        "",
        timing_line(result.sweeps, result.elapsed_s),
        "",
        "## Numerical error",
        "",
        *_error_table(result.errors),
        "",
        *([*_moved_table(result, claims), ""] if as_first_release else []),
        "## The paper's claims",
        "",
        "Each verdict states the test it rests on; a difference counts only when it exceeds the measured numerical "
        f"error (Σ RMS power: {power_error:.1%}).",
        "",
        "| claim | paper | ours | agrees | test | why |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for c in claims:
        lines.append(f"| {c.claim} | {c.paper} | {c.ours} | {'yes' if c.agrees else 'no'} | {c.test} | {c.reason} |")
    for run in result.runs:
        failed = [r for r in run.rows if r["status"] == "failed"]
        lines += ["", f"## {run.study.title}", "", f"![{run.name}]({run.figure.name})", ""]
        lines.append(
            f"{len(run.rows)} walks ({len(failed)} could not run); table: [{run.table.name}]({run.table.name})."
        )
        if failed:
            axes = run.study.axes()
            lines += ["", "Walks that could not run:", ""]
            lines += [f"- {', '.join(f'{a} = {r.get(a)}' for a in axes)}: {r['error']}" for r in failed[:8]]
        lines += ["", *run.study.report_table(run.rows)]
    return "\n".join(lines) + "\n"


def _moved_table(result: Reproduction, claims: list[Claim]) -> list[str]:
    """The first release's figures beside this report's, and why each moved (or that it did not)."""
    lines = [
        "## What moved since the first release",
        "",
        f"The first release's reproduction ({FIRST_RELEASE}, 2026-12-13) against this one: the paper's walk, then "
        "our side of each of the paper's claims.",
        "",
        "| figure | first release | this report | why |",
        "| --- | --- | --- | --- |",
    ]
    metrics = [m for m in FIRST_RELEASE_WALK if m in result.errors]
    names = ", ".join(f"`{m}`" for m in metrics)
    before = " / ".join(FIRST_RELEASE_WALK[m] for m in metrics)
    now = " / ".join(f"{result.errors[m].value:.4g}" for m in metrics)
    lines.append(f"| the paper's walk: {names} | {before} | {now} | {_PHYSICS_MOVED} |")
    for c in claims:
        if c.claim in FIRST_RELEASE_CLAIMS:
            lines.append(f"| {c.claim} | {FIRST_RELEASE_CLAIMS[c.claim]} | {c.ours} | {_MOVED_WHY[c.claim]} |")
    return lines


def _error_table(errors: dict[str, NumericalError]) -> list[str]:
    _, fine, finest = REFINEMENTS
    lines = [
        f"The paper's walk at the default physics step dt and at dt/{fine} and dt/{finest}. The error of a metric at "
        f"dt is its distance to the dt/{finest} value or the dt/{fine}–dt/{finest} spread, whichever is larger; the "
        f"reference counts as converged when dt/{fine} and dt/{finest} agree within 0.5 %.",
        "",
        f"| metric | at dt | at dt/{finest} | error at dt | dt/{fine}–dt/{finest} spread | reference converged |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for e in errors.values():
        lines.append(
            f"| `{e.metric}` | {e.value:.4g} | {e.reference:.4g} | {e.relative_error:.1%} | {e.reference_spread:.2%} "
            f"| {'yes' if e.converged else 'no'} |"
        )
    return lines
