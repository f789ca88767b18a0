"""`hexgait sweep`, `results`, `study`, `reproduce`: parameter studies at scale."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

from hexgait.cli.arguments import add_json_option, add_robot_option, whole_number
from hexgait.cli.gait import add_gait_options
from hexgait.cli.options import add_parameter_options, parameter_options
from hexgait.cli.output import emit_json
from hexgait.cli.paths import output_file, output_folder
from hexgait.cli.walk import (
    add_measurement_options,
    add_physics_options,
    measurement_options,
    physics_options,
    walk_options,
)
from hexgait.controllers.registry import CONTROLLERS
from hexgait.errors import HexgaitError
from hexgait.studies.grid import grid_points, load_study_file, parse_param, parse_values
from hexgait.studies.optimize import DEFAULT_WARMUP_CYCLES
from hexgait.studies.paper.rough import DEFAULT_CONTROLLERS
from hexgait.studies.registry import STUDIES, study_named
from hexgait.studies.report import compared, reproduce, timing_line
from hexgait.studies.runner import BACKENDS, Execution, SweepSummary, check_execution, make_points, run_sweep
from hexgait.studies.store import EXPORT_FORMATS, ResultsStore
from hexgait.studies.study import check_study, run_study


def register(commands: argparse._SubParsersAction) -> None:
    sweep = commands.add_parser("sweep", help="run a grid of walks in parallel into a results store")
    sweep.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUES",
        help="a swept parameter: NAME=START:STOP:COUNT or NAME=A,B,C (repeat for a grid)",
    )
    sweep.add_argument("--study", metavar="FILE.toml", help="a study file with [grid] and [fixed] tables")
    sweep.add_argument("--db", default="results.sqlite", metavar="FILE", help="results store (default results.sqlite)")
    sweep.add_argument("--retry-failed", action="store_true", help="run again the points stored as failed")
    _add_execution_options(sweep)
    add_gait_options(sweep)
    add_physics_options(sweep)
    add_measurement_options(sweep)
    add_robot_option(sweep)
    add_json_option(sweep)
    sweep.set_defaults(handler=run_sweep_command)

    results = commands.add_parser("results", help="read a results store")
    actions = results.add_subparsers(dest="action", required=True, metavar="ACTION")
    export = actions.add_parser("export", help="write the rows as CSV or Parquet")
    export.add_argument("--db", default="results.sqlite", metavar="FILE", help="results store (default results.sqlite)")
    export.add_argument("--format", default="csv", choices=EXPORT_FORMATS, help="csv or parquet (default csv)")
    export.add_argument("--output", required=True, metavar="FILE", help="where to write")
    export.set_defaults(handler=run_export)

    study = commands.add_parser("study", help="one of the paper's studies: " + ", ".join(STUDIES))
    study.add_argument("name", choices=list(STUDIES), help="the study")
    study.add_argument("--quick", action="store_true", help="a coarser grid, for a first look")
    study.add_argument("--out", metavar="DIR", help="where the figure, table and store go (default out/NAME)")
    add_measurement_options(study, duration=False)
    add_parameter_options(study, "gait", only=("rate",))
    _add_controller_option(study)
    _add_execution_options(study)
    add_robot_option(study)
    add_json_option(study)
    study.set_defaults(handler=run_study_command)

    again = commands.add_parser("reproduce", help="run all four studies and write REPORT.md against the paper")
    again.add_argument("--quick", action="store_true", help="coarser grids (about a minute on 2 cores)")
    again.add_argument("--out", default="out/reproduce", metavar="DIR", help="output folder (default out/reproduce)")
    add_measurement_options(again, duration=False)
    _add_controller_option(again)
    _add_execution_options(again)
    add_robot_option(again)
    again.set_defaults(handler=run_reproduce)

    search = commands.add_parser("optimize", help="search the gait that minimises electrical cost of transport")
    search.add_argument("--trials", default="40", metavar="N", help="trials to run (default 40)")
    search.add_argument("--db", default="optimize.sqlite", metavar="FILE", help="store of the search and its walks")
    search.add_argument("--seed", default="0", metavar="N", help="sampler seed (default 0)")
    add_parameter_options(search, "gait", only=("speed",))
    add_physics_options(search)
    add_measurement_options(search, duration=False, warmup_default=DEFAULT_WARMUP_CYCLES)
    add_robot_option(search)
    add_json_option(search)
    search.set_defaults(handler=run_optimize)


def _add_controller_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--controller",
        metavar="NAME,…",
        help=f"controllers, comma-separated ({', '.join(CONTROLLERS)}); the rough study compares each (default "
        f"{','.join(DEFAULT_CONTROLLERS)}), another study walks the one given (default fixed)",
    )


def _controllers(args: argparse.Namespace) -> tuple[str, ...] | None:
    """The ``--controller`` list, checked; None when not given (each study's default)."""
    return None if args.controller is None else tuple(parse_values("controller", args.controller))


def _add_execution_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("execution")
    group.add_argument(
        "--backend",
        default="local",
        choices=BACKENDS,
        help="this machine's cores, a Ray cluster or MuJoCo Warp (default local)",
    )
    group.add_argument("--workers", metavar="N", help=f"parallel workers (default: every core, {os.cpu_count()})")
    group.add_argument("--address", metavar="HOST:PORT", help="an existing Ray cluster (default: start a local one)")


def _execution(args: argparse.Namespace, progress: bool = True) -> Execution:
    workers = None if args.workers is None else whole_number(args.workers, "workers", 1)
    execution = Execution(args.backend, workers, args.address, progress)
    check_execution(execution)  # before any file is opened
    return execution


def _store(text: str) -> Path:
    """A results store's path, checked before any work: an existing store must be one, a new one writable."""
    path = Path(text)
    if path.exists():
        ResultsStore(path).close()  # refuses a file that is not a store, or not hexgait's
        return path
    return output_file(text, "--db")


def run_sweep_command(args: argparse.Namespace) -> None:
    grid: dict[str, list[Any]] = {}
    fixed: dict[str, Any] = {}
    if args.study:
        grid, fixed = load_study_file(Path(args.study))
    for text in args.param:
        name, values = parse_param(text)
        if name in grid:
            raise HexgaitError(f"parameter {name} is swept twice; give it once")
        grid[name] = values
    if not grid:
        raise HexgaitError("nothing to sweep: give --param NAME=VALUES or --study FILE.toml")
    options = walk_options(args)
    clash = sorted(set(options) & set(fixed))
    if clash:
        raise HexgaitError(f"parameter {clash[0]} is fixed both by an option and by the study file; give it once")
    points = make_points(grid_points(grid, {**fixed, **options}), args.robot)
    execution = _execution(args, progress=not args.json)
    with ResultsStore(_store(args.db)) as store:
        summary = run_sweep(points, store, execution, args.retry_failed)
    if args.json:
        emit_json({**vars(summary), "throughput": summary.throughput, "db": args.db})
        return
    _print_summary(summary, args.db)


def _print_summary(summary: SweepSummary, db: str) -> None:
    stale = f"; {summary.stale} stored rows were stale (computed by other code) and were run again" * bool(
        summary.stale
    )
    print(
        f"{summary.total} points: {summary.skipped} already in {db}, {summary.ran} run ({summary.failed} failed) in "
        f"{summary.wall_time_s:.1f} s; {summary.simulated_s:.0f} simulated seconds, "
        f"{summary.throughput:.1f} simulated seconds per wall second{stale}"
    )


def run_export(args: argparse.Namespace) -> None:
    with ResultsStore(Path(args.db), read_only=True) as store:
        output = output_file(args.output, "--output", (f".{args.format}",))
        count = store.export(output, args.format)
    print(f"{count} rows written to {args.output}")


def run_study_command(args: argparse.Namespace) -> None:
    study = study_named(args.name)
    out = output_folder(args.out or f"out/{study.name}", "--out")
    overrides = {**measurement_options(args), **parameter_options(args, "gait")}
    controllers = _controllers(args)
    execution = _execution(args, progress=not args.json)
    check_study(study, args.quick, overrides, args.robot, controllers)  # a refused study leaves no file behind
    with ResultsStore(out / "results.sqlite") as store:
        run = run_study(study, store, out, args.quick, execution, args.robot, overrides, controllers)
    if args.json:
        emit_json({"study": run.name, "findings": run.findings, "figure": str(run.figure), "table": str(run.table)})
        return
    _print_summary(SweepSummary.combine(run.sweeps), str(out / "results.sqlite"))
    print(f"{study.title}: figure {run.figure}, table {run.table}")
    for key, value in run.findings.items():
        if key not in ("power_w", "collisions"):
            print(f"  {key}: {value}")


def run_optimize(args: argparse.Namespace) -> None:
    from hexgait.studies.optimize import OBJECTIVE, check_search_store, optimize

    conditions = {**parameter_options(args, "gait"), **physics_options(args), **measurement_options(args)}
    trials = whole_number(args.trials, "trials", 1)
    seed = whole_number(args.seed, "seed", 0)
    check_search_store(Path(args.db))  # before the results store is opened, which would change it
    db = _store(args.db)
    result = optimize(db, trials, conditions, args.robot, seed, Execution(workers=1, progress=not args.json))
    document = {
        "objective": OBJECTIVE,
        "best": result.best,
        "best_value": result.best_value,
        "paper_choice_value": result.paper_value,
        "improvement": result.improvement,
        "numerical_uncertainty": result.uncertainty,
        "significant": result.significant,
        "trials": result.trials,
        "study_name": result.study_name,
        "db": args.db,
    }
    if args.json:
        emit_json(document)
        return
    print(
        f"search {result.study_name} (stored in {args.db}): {result.trials} trials; best {OBJECTIVE} "
        f"{result.best_value:.3f} with"
    )
    for name, value in result.best.items():
        print(f"  {name} = {value:.4g}")
    if result.paper_value is None or result.improvement is None or result.uncertainty is None:
        print("  the paper's choice (h 62.5 mm, R 300 mm, step 25 mm, β 5/6, T 6 s) fell or failed here")
        return
    print(
        f"  the paper's choice gives {result.paper_value:.3f}; "
        f"numerical error of the difference ±{result.uncertainty:.3f}"
    )
    if not result.significant:
        print("  no significant difference: the two differ by less than their numerical error")
        return
    verdict = "better" if result.improvement >= 0 else "worse"
    print(f"  the best found is {abs(result.improvement):.1%} {verdict} than the paper's choice")


def run_reproduce(args: argparse.Namespace) -> None:
    out = output_folder(args.out, "--out")
    overrides = measurement_options(args)
    controllers = _controllers(args)
    execution = _execution(args)
    for study in STUDIES.values():  # a refused reproduction leaves no file behind
        check_study(study, args.quick, overrides, args.robot, compared(study, controllers))
    result = reproduce(out, args.quick, execution, args.robot, overrides, controllers)
    walks = sum(s.total for s in result.sweeps)
    print(f"{walks} walks; report written to {result.report}")
    print(timing_line(result.sweeps, result.elapsed_s))
