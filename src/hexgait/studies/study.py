"""A study: a grid of walks (and optionally points it chooses as it goes), the analysis of their rows, a figure, a
table and, for a study of the paper, its claims with the test each verdict rests on.

A study's findings, table and figure are a function of its inputs alone: its rows are exactly the points it asked
for — the grid, then the refinement — whether they were run now or reused from the store.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from hexgait.errors import HexgaitError
from hexgait.scenario import effective_parameters
from hexgait.studies.grid import grid_points
from hexgait.studies.runner import Execution, SweepSummary, make_points, run_sweep, walks_at_once
from hexgait.studies.store import FIXED_COLUMNS, METRIC_COLUMNS, ResultsStore

Row = dict[str, Any]
Runner = Callable[[list[dict[str, Any]]], list[Row]]
"""Runs scenarios (or reuses their stored rows) and returns their rows, in the order given."""

RUN_STATISTICS = ("point_wall_time_s", "wall_time_s", "real_time_factor")
"""Columns that measure the computer, not the robot: left out of study tables, which must not change on a rerun."""


@dataclass(frozen=True)
class Claim:
    """One of the paper's claims, our value, the verdict, the test it rests on, and why they differ if they do."""

    claim: str
    paper: str
    ours: str
    agrees: bool
    test: str
    reason: str


class Study(ABC):
    """A parameter study. Subclasses set the class attributes and implement the analysis, figure and claims."""

    name: ClassVar[str]
    title: ClassVar[str]
    fixed: ClassVar[dict[str, Any]]
    grid: ClassVar[dict[str, list[Any]]]
    quick_grid: ClassVar[dict[str, list[Any]]]
    table_order: ClassVar[list[str]]
    default_controllers: ClassVar[tuple[str, ...] | None] = None
    """The controllers the study compares (each a part of its grid), or None: one controller, the ``controller``
    parameter (the paper's fixed gait unless overridden)."""

    def scenarios(
        self, quick: bool, fixed: dict[str, Any], controllers: tuple[str, ...] | None
    ) -> list[dict[str, Any]]:
        """The grid's scenarios, each with the fixed parameters. A study that compares controllers lays out one
        part per controller; the others walk the controller in ``fixed``."""
        return grid_points(self.quick_grid if quick else self.grid, fixed)

    def swept(self, quick: bool) -> set[str]:
        """The parameters the study sweeps: none of them can also be fixed."""
        return set(self.quick_grid if quick else self.grid)

    def axes(self) -> list[str]:
        """The parameters that tell the study's walks apart, for listing those that could not run."""
        return list(self.grid)

    def refine(self, rows: list[Row], fixed: dict[str, Any], run: Runner, at_once: int = 1) -> list[Row]:
        """Further points chosen from the grid's rows (none by default); returns their rows. ``run`` walks
        ``at_once`` points side by side, so a search may walk the point it will want next, if it guesses it, beside
        the one it needs now; the rows returned are still exactly those a search one point at a time asks for."""
        return []

    @abstractmethod
    def analyse(self, rows: list[Row]) -> dict[str, Any]:
        """The findings of the study's rows (plain data: numbers, lists, dicts)."""

    @abstractmethod
    def plot(self, rows: list[Row], findings: dict[str, Any], path: Path) -> None:
        """Write the study's figure (PNG)."""

    def claims(self, findings: dict[str, Any], relative_error: float) -> list[Claim]:
        """The paper's claims against the findings; ``relative_error`` is the measured numerical error of the
        Σ RMS power (a fraction). None for a study that is not the paper's."""
        return []

    @abstractmethod
    def report_table(self, rows: list[Row]) -> list[str]:
        """The study's rows as a Markdown table (lines)."""


@dataclass
class StudyRun:
    """A finished study: its rows, its findings, the files it wrote and what the sweeps did."""

    study: Study
    rows: list[Row]
    findings: dict[str, Any]
    figure: Path
    table: Path
    sweeps: list[SweepSummary] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.study.name


def scenario_runner(
    store: ResultsStore, execution: Execution, robot: str | None, label: str, sweeps: list[SweepSummary]
) -> Runner:
    """A :data:`Runner` on ``store`` that appends the summary of each sweep it runs to ``sweeps``."""

    def run(scenarios: list[dict[str, Any]]) -> list[Row]:
        points = make_points(scenarios, robot)
        sweeps.append(run_sweep(points, store, execution, label=label))
        rows = [store.row(p.key, row_columns(p.params)) for p in points]
        if any(row is None for row in rows):  # run_sweep stores every point it is given
            raise RuntimeError("a point of the sweep was not stored")
        return rows  # type: ignore[return-value]

    return run


def study_scenarios(
    study: Study,
    quick: bool = False,
    overrides: dict[str, Any] | None = None,
    controllers: tuple[str, ...] | None = None,
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The grid's scenarios of a study and its fixed parameters with ``overrides``, for ``controllers`` (None: the
    study's default); a parameter both swept and overridden is refused, and so are several controllers for a study
    that compares none."""
    overrides = dict(overrides or {})
    swept = sorted(set(overrides) & study.swept(quick))
    if swept:
        raise HexgaitError(f"{swept[0]} is swept by the {study.name} study; it cannot also be fixed")
    if study.default_controllers is None and controllers is not None:
        if len(controllers) > 1:
            raise HexgaitError(
                f"the {study.name} study walks one controller; give one --controller (only rough compares several)"
            )
        overrides["controller"] = controllers[0]
    fixed = {**study.fixed, **overrides}
    return study.scenarios(quick, fixed, controllers or study.default_controllers), fixed


def check_study(
    study: Study,
    quick: bool,
    overrides: dict[str, Any],
    robot: str | None,
    controllers: tuple[str, ...] | None = None,
) -> None:
    """Refuse now, before a file is written, a study whose points could not all be made (a bad override, robot or
    parameter)."""
    make_points(study_scenarios(study, quick, overrides, controllers)[0], robot)


def row_columns(params: dict[str, Any]) -> list[str]:
    """The columns of a scenario's row: the store's own, its effective parameters, the metrics."""
    return [*FIXED_COLUMNS, *effective_parameters(params), *METRIC_COLUMNS]


def run_study(
    study: Study,
    store: ResultsStore,
    out: Path,
    quick: bool = False,
    execution: Execution | None = None,
    robot: str | None = None,
    overrides: dict[str, Any] | None = None,
    controllers: tuple[str, ...] | None = None,
) -> StudyRun:
    """Run a study (its quick grid if ``quick``), with ``overrides`` added to its fixed parameters, for
    ``controllers`` (None: the study's default), and write its figure and table into ``out``."""
    scenarios, fixed = study_scenarios(study, quick, overrides, controllers)
    sweeps: list[SweepSummary] = []
    execution = execution or Execution()
    run = scenario_runner(store, execution, robot, study.name, sweeps)
    rows = run(scenarios)
    rows += study.refine(rows, fixed, run, walks_at_once(execution, fixed))
    out.mkdir(parents=True, exist_ok=True)
    findings = study.analyse(rows)
    figure, table = out / f"{study.name}.png", out / f"{study.name}.csv"
    study.plot(rows, findings, figure)
    write_table(rows, study.table_order, table)
    return StudyRun(study, rows, findings, figure, table, sweeps)


def write_table(rows: list[Row], order: list[str], path: Path) -> None:
    """The rows as CSV, sorted by ``order`` (stably), without the run statistics."""
    import pandas as pd

    frame = pd.DataFrame(rows).drop(columns=list(RUN_STATISTICS), errors="ignore")
    frame.sort_values(order, kind="mergesort").to_csv(path, index=False)


def ok_rows(rows: list[Row]) -> list[Row]:
    return [r for r in rows if r["status"] == "ok"]


def failures(rows: list[Row]) -> list[str]:
    return [r["error"] for r in rows if r["status"] == "failed"]


def power_curves(rows: list[Row], axis: str, metric: str = "sum_rms_power_w") -> dict[float, list[tuple[float, Any]]]:
    """Step height → [(axis value, metric)] over the rows that ran, sorted by the axis."""
    curves: dict[float, list[tuple[float, Any]]] = {}
    for row in sorted(ok_rows(rows), key=lambda r: (r["step_height"], r[axis])):
        curves.setdefault(row["step_height"], []).append((row[axis], row[metric]))
    return curves
