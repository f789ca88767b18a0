"""Walking on rough terrain (the paper's Sec. 4.5, Fig. 11), and past the paper: the controllers side by side.

The paper's part: the fixed gait on random heightfields of rising altitude, one cycle from the standing stance, as
an ensemble of seeds per altitude with confidence intervals (single rough walks are chaotic); its claim rests on
it. The closed-loop part: every compared controller walks :attr:`Plan.cycles` cycles on the paper's altitudes, a
smoothed rock field, a random block field, a curb and stairs (these two from several start headings); then the
reactive controller with each of its pieces switched off in turn (the ablation) and with foot forces estimated
from the joint torques and read late (the sensing comparison), with the study's servo law and with the MX-106's
(:data:`REAL_SERVO`), whose torques tell a moving leg's load as the real servos' readings do.

A walk *passes* when it does not fall, covers :data:`PROGRESS_BAND` of the commanded travel, and drifts sideways by
at most :data:`LATERAL_SHARE` of it. A row's part and group follow from its parameters alone, so the findings are a
function of the rows.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from hexgait.controllers.reflexes import PIECES
from hexgait.settings import WalkSettings
from hexgait.studies.statistics import SIGNIFICANCE, mean_interval, more_often, wilson_interval
from hexgait.studies.study import Claim, Row, Study, ok_rows

PROGRESS_BAND = (0.75, 1.25)  # distance over commanded travel
LATERAL_SHARE = 0.25  # largest sideways drift, as a share of the commanded travel
LOW, HIGH = 0.05, 0.075  # m: the paper's "fine" altitudes are ≤ LOW, its failing ones ≥ HIGH
HEIGHTS = [0.025, 0.05, 0.075, 0.1]  # m: the paper's maximum altitudes
PAPER_CYCLES = 1  # the paper measures one cycle: a row of that length belongs to the paper's part
ROCKS = "rocks:0.15:0.25"  # 150 mm rocks 250 mm across: a foot meets several heights, the body spans a few rocks
BLOCKS = "blocks:0.05:0.15"  # blocks up to 50 mm with vertical sides, 150 mm square: about a stride and a half
CURB = "curb:0.1:0.25"  # 100 mm, its edge just ahead of the front feet: they climb it, then the middle legs
STAIRS = "stairs:0.06:0.2:0.25"  # 60 mm risers, 200 mm treads, the first edge where the curb's is
SENSING = {"sensing": "estimated", "sensor_delay": 0.02}  # no foot sensors, every reading 20 ms old
IDEAL = {"sensing": "ideal", "sensor_delay": 0.0}
REAL_SERVO = "mx106"  # the MX-106 firmware's law; the paper's drives a moving joint at its torque limit
DEFAULT_CONTROLLERS = ("fixed", "reactive")


@dataclass(frozen=True)
class Plan:
    """The closed-loop part's walks: cycles measured, the ensembles of each terrain, the ablation and sensing."""

    cycles: int
    heights: tuple[float, ...]
    seeds: tuple[int, ...]
    field_seeds: tuple[int, ...]  # rock and block fields
    headings_deg: tuple[float, ...]  # start headings on the curb and the stairs (deterministic terrains)
    ablation_heights: tuple[float, ...]
    ablation_pieces: tuple[str, ...]
    sensing_heights: tuple[float, ...]


FULL = Plan(
    cycles=5,
    heights=tuple(HEIGHTS),
    seeds=tuple(range(20)),
    field_seeds=tuple(range(20)),
    headings_deg=tuple(float(a) for a in range(-20, 21, 2)),  # 21 (0° among them): no fewer than 20 seeds
    ablation_heights=(0.1,),
    ablation_pieces=tuple(PIECES),
    sensing_heights=(0.05, 0.1),
)
QUICK = Plan(
    cycles=2,
    heights=(0.1,),
    seeds=(0,),
    field_seeds=(0,),
    headings_deg=(0.0,),
    ablation_heights=(0.1,),
    ablation_pieces=tuple(PIECES),
    sensing_heights=(0.1,),
)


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
    """Pass rate and mean progress with 95 % intervals, falls, straightness, power and cost of transport of one
    group's walks (the cost over the walks that did not fall)."""
    ok = ok_rows(group)
    passes = sum(passed(r) for r in group)
    pass_low, pass_high = wilson_interval(passes, len(group))
    mean, low, high = mean_interval([r["progress"] for r in ok if r["progress"] is not None])
    costs = [r["cost_of_transport"] for r in ok if not r["fell"] and r["cost_of_transport"] is not None]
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
        "cost_of_transport_mean": float(np.mean(costs)) if costs else math.nan,
    }


def terrain_group(row: Row) -> str:
    """The ensemble a row belongs to: ``rough:H``, a rock or block field without its seed, or the terrain (a curb
    or stairs, walked from several headings)."""
    if row.get("rough_height") is not None:
        return f"rough:{row['rough_height']:g}"
    kind = row["terrain"].split(":", 1)[0]
    return row["terrain"].rsplit(":", 1)[0] if kind in ("rocks", "blocks") else row["terrain"]


def _closed_loop(row: Row) -> bool:
    return row["cycles"] != PAPER_CYCLES


def _plain(row: Row, servo: str) -> bool:
    """Every piece on, ideal sensors, the study's ``servo`` law: the controller as it is."""
    return (
        row["reactive_disable"] == "none"
        and row["sensing"] == "ideal"
        and row["sensor_delay"] == 0
        and row["servo"] == servo
    )


def _study_servo(rows: list[Row]) -> str:
    """The servo law of the study's walks: that of its paper's part."""
    return next((r["servo"] for r in rows if not _closed_loop(r)), WalkSettings.servo)


def _sensing_label(row: Row, servo: str) -> str:
    label = f"{row['sensing']}, {row['sensor_delay'] * 1000:g} ms"
    return label if row["servo"] == servo else f"{label}, {row['servo']} servos"


def _grouped(rows: list[Row], keep: Callable[[Row], bool], key: Callable[[Row], Any]) -> dict[Any, list[Row]]:
    groups: dict[Any, list[Row]] = {}
    for row in rows:
        if keep(row):
            groups.setdefault(key(row), []).append(row)
    return groups


def _summaries(groups: dict[Any, list[Row]]) -> dict[Any, dict[str, Any]]:
    return {key: summarise(group) for key, group in groups.items()}


class Rough(Study):
    name = "rough"
    title = "Walking on rough terrain (Sec. 4.5, Fig. 11), and the controllers beyond the paper"
    fixed: ClassVar[dict[str, Any]] = {"foot_radius": 0.3, "step_height": 0.025}
    grid: ClassVar[dict[str, list[Any]]] = {"rough_height": HEIGHTS, "seed": list(range(20))}
    quick_grid: ClassVar[dict[str, list[Any]]] = {"rough_height": HEIGHTS, "seed": list(range(5))}
    table_order: ClassVar[list[str]] = ["cycles", "controller", "reactive_disable", "sensing", "terrain", "heading_deg"]
    default_controllers: ClassVar[tuple[str, ...] | None] = DEFAULT_CONTROLLERS
    plan: ClassVar[Plan] = FULL
    quick_plan: ClassVar[Plan] = QUICK

    def scenarios(
        self, quick: bool, fixed: dict[str, Any], controllers: tuple[str, ...] | None
    ) -> list[dict[str, Any]]:
        """The paper's part (the fixed gait, one cycle), then the closed-loop part of every controller, then the
        reactive controller's ablation and sensing walks (when it is compared)."""
        grid = self.quick_grid if quick else self.grid
        claim = [{**fixed, "rough_height": h, "seed": s} for h in grid["rough_height"] for s in grid["seed"]]
        plan = self.quick_plan if quick else self.plan
        loop = {**fixed, "cycles": plan.cycles}
        walks = []
        for controller in controllers or DEFAULT_CONTROLLERS:
            walks += _ensembles(plan, {**loop, "controller": controller})
        if "reactive" in (controllers or DEFAULT_CONTROLLERS):
            reactive = {**loop, "controller": "reactive"}
            walks += [
                {**reactive, "reactive_disable": piece, "rough_height": h, "seed": s}
                for piece in plan.ablation_pieces
                for h in plan.ablation_heights
                for s in plan.seeds
            ]
            sensings = [SENSING]
            if fixed.get("servo", WalkSettings.servo) != REAL_SERVO:
                sensings += [{**IDEAL, "servo": REAL_SERVO}, {**SENSING, "servo": REAL_SERVO}]
            walks += [
                {**reactive, **sensing, "rough_height": h, "seed": s}
                for sensing in sensings
                for h in plan.sensing_heights
                for s in plan.seeds
            ]
        return _unique(claim + walks)

    def swept(self, quick: bool) -> set[str]:
        # not the servo: a study fixed to one law walks its sensing comparison with that law alone
        return {"rough_height", "seed", "terrain", "heading_deg", "cycles", "controller", "reactive_disable", *SENSING}

    def axes(self) -> list[str]:
        return [
            "controller",
            "cycles",
            "terrain",
            "heading_deg",
            "reactive_disable",
            "sensing",
            "sensor_delay",
            "servo",
        ]

    def analyse(self, rows: list[Row]) -> dict[str, Any]:
        servo = _study_servo(rows)
        claim = _grouped(rows, lambda r: not _closed_loop(r), lambda r: r["rough_height"])
        loop = _grouped(
            rows, lambda r: _closed_loop(r) and _plain(r, servo), lambda r: (r["controller"], terrain_group(r))
        )
        ablation = _grouped(
            rows,
            lambda r: _closed_loop(r) and r["reactive_disable"] != "none" and r["servo"] == servo,
            lambda r: (r["reactive_disable"], terrain_group(r)),
        )
        sensing = _grouped(
            rows,
            lambda r: (
                _closed_loop(r)
                and r["controller"] == "reactive"
                and r["reactive_disable"] == "none"
                and not _plain(r, servo)
            ),
            lambda r: (_sensing_label(r, servo), terrain_group(r)),
        )
        by_controller: dict[str, dict[str, Any]] = {}
        for (controller, terrain), summary in _summaries(loop).items():
            by_controller.setdefault(controller, {})[terrain] = summary
        return {
            "by_height_m": dict(sorted(_summaries(claim).items())),
            "closed_loop": by_controller,
            "ablation": {f"without {piece} on {terrain}": s for (piece, terrain), s in _summaries(ablation).items()},
            "sensing": {f"{mode} on {terrain}": s for (mode, terrain), s in _summaries(sensing).items()},
        }

    def plot(self, rows: list[Row], findings: dict[str, Any], path: Path) -> None:
        from hexgait.plots.studies import plot_rough  # matplotlib only when a figure is drawn

        plot_rough(findings["by_height_m"], findings["closed_loop"], path)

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
            "The paper's protocol: the fixed gait, one cycle from the standing stance.",
            "",
            "| max altitude (mm) | walks | pass (95 % CI) | fell | progress (95 % CI) | lateral (mm) | "
            "heading (°) | Σ RMS power (W) |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        for h, s in findings["by_height_m"].items():
            lines.append(
                f"| {h * 1000:g} | {s['runs']} | {s['passed']} ({s['pass_low']:.0%}–{s['pass_high']:.0%}) | "
                f"{s['fell']} | {_progress(s)} | {s['lateral_mean_m'] * 1000:.1f} | {s['heading_mean_deg']:.1f} | "
                f"{s['power_mean_w']:.3f} |"
            )
        return lines + _closed_loop_tables(rows, findings)


def _ensembles(plan: Plan, base: dict[str, Any]) -> list[dict[str, Any]]:
    """One controller's closed-loop walks: the paper's altitudes, the rock and block fields, curb and stairs."""
    walks = [{**base, "rough_height": h, "seed": s} for h in plan.heights for s in plan.seeds]
    walks += [{**base, "terrain": f"{field}:{s}"} for field in (ROCKS, BLOCKS) for s in plan.field_seeds]
    walks += [{**base, "terrain": step, "heading_deg": a} for step in (CURB, STAIRS) for a in plan.headings_deg]
    return walks


def _unique(scenarios: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The scenarios without repeats (a quick plan of one cycle would repeat the paper's walks), in order."""
    seen: set[tuple[tuple[str, Any], ...]] = set()
    unique = []
    for scenario in scenarios:
        identity = tuple(sorted(scenario.items()))
        if identity not in seen:
            seen.add(identity)
            unique.append(scenario)
    return unique


def _progress(s: dict[str, Any]) -> str:
    """Mean progress and its interval (none for a single walk)."""
    if math.isnan(s["progress_low"]):
        return f"{s['progress_mean']:.0%}"
    return f"{s['progress_mean']:.0%} ({s['progress_low']:.0%}–{s['progress_high']:.0%})"


def _cells(s: dict[str, Any] | None) -> str:
    """A group's pass rate, progress, falls and cost of transport as four table cells."""
    if s is None:
        return "— | — | — | —"
    cost = "—" if math.isnan(s["cost_of_transport_mean"]) else f"{s['cost_of_transport_mean']:.1f}"
    return (
        f"{s['passed']}/{s['runs']} ({s['pass_low']:.0%}–{s['pass_high']:.0%}) | {_progress(s)} | {s['fell']} | {cost}"
    )


def _closed_loop_tables(rows: list[Row], findings: dict[str, Any]) -> list[str]:
    """What the paper could not do and what we do, then the controllers side by side, the ablation and the
    sensing comparison."""
    by_controller = findings["closed_loop"]
    if not by_controller:
        return []
    cycles = next(r["cycles"] for r in rows if _closed_loop(r))
    controllers = list(by_controller)
    terrains = list(dict.fromkeys(t for groups in by_controller.values() for t in groups))
    lines = [
        "",
        "### Beyond the paper: the controllers side by side",
        "",
        "The paper could not make its robot walk rough ground: its gait is open loop, and its conclusion names the "
        "lack of feedback on the environment as the reason. We now close the loop: the `reactive` controller senses "
        "each foot's contact force and the body's attitude every tick (docs/reactive.md) and walks the same "
        f"schedule. Every walk below is {cycles} measured cycles, wave gait at 10 mm/s, T = 6 s, R = 0.3 m, step "
        f"25 mm; rough and field terrains over seeds, `{CURB}` and `{STAIRS}` from several start headings. Pass "
        "as above (95 % Wilson interval); progress is the mean with its Student-t 95 % interval; cost of "
        "transport (energy over m g d) is the mean over the walks that did not fall.",
        "",
        "| terrain | " + " | ".join(f"{c}: pass | {c}: progress | {c}: fell | {c}: CoT" for c in controllers) + " |",
        "| --- |" + " --- | --- | --- | --- |" * len(controllers),
    ]
    for terrain in terrains:
        lines.append(
            f"| `{terrain}` | " + " | ".join(_cells(by_controller[c].get(terrain)) for c in controllers) + " |"
        )
    if findings["ablation"]:
        reference = by_controller.get("reactive", {})
        lines += [
            "",
            "### Ablation: the reactive controller with one piece switched off",
            "",
            "| reactive controller | pass | progress | fell | CoT |",
            "| --- | --- | --- | --- | --- |",
        ]
        ablated = {name.split(" on ", 1)[1] for name in findings["ablation"]}
        for terrain in sorted(ablated):
            lines.append(f"| every piece on `{terrain}` | {_cells(reference.get(terrain))} |")
        lines += [f"| {name.replace(' on ', ' on `')}` | {_cells(s)} |" for name, s in findings["ablation"].items()]
    if findings["sensing"]:
        reference = by_controller.get("reactive", {})
        lines += [
            "",
            "### Sensing: estimated foot forces and late readings beside ideal foot sensors",
            "",
            "Estimated: each foot's force from the joint torques through the leg Jacobian, every reading 20 ms old. "
            f"The rows marked {REAL_SERVO} walk with the MX-106 firmware's servo law, whose torques tell a moving "
            "leg's load as the real servos' load readings do; the paper's law drives a moving joint at its torque "
            "limit, so there a swinging foot's estimate reads tens of newtons.",
            "",
            "| reactive controller | pass | progress | fell | CoT |",
            "| --- | --- | --- | --- | --- |",
        ]
        sensed = list(dict.fromkeys(name.split(" on ", 1)[1] for name in findings["sensing"]))
        for terrain in sensed:
            lines.append(f"| ideal, 0 ms on `{terrain}` | {_cells(reference.get(terrain))} |")
            lines += [
                f"| {name.replace(' on ', ' on `')}` | {_cells(s)} |"
                for name, s in findings["sensing"].items()
                if name.endswith(f" on {terrain}")
            ]
    return lines
