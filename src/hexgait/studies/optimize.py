"""Energy-optimal gait search: Optuna's TPE sampler over body height, foot radius, step height, duty factor and
cycle time, minimising the electrical cost of transport at given conditions (speed, terrain, servo model, …),
subject to not falling.

A search is identified by everything that defines its objective: the conditions with every default filled in
(speed, terrain, servo model, friction, timestep, measured window …), the robot file, the search space, the
objective and the source fingerprint. Running `optimize` again under identical conditions continues that search;
under any other conditions it is a separate search in the same file. The search lives in the same SQLite file as
the results (Optuna's own tables beside ``results``), and every walk it tries is a row of the results store.

Cycle time and duty factor are searched on whole control ticks — the cycle a multiple of six ticks so the wave
gait's lift-offs fall on ticks — because the gait refuses anything else. The best is compared with the paper's
choice under the same conditions, and called better only when the difference exceeds the objective's numerical
error at both points (:mod:`hexgait.studies.numerics`).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hexgait import budget
from hexgait.description import load_robot, robot_file
from hexgait.errors import HexgaitError
from hexgait.fingerprint import source_fingerprint
from hexgait.scenario import effective_parameters, walk_settings
from hexgait.settings import check_walk_budget
from hexgait.studies.numerics import NumericalError, numerical_errors
from hexgait.studies.progress import Progress
from hexgait.studies.runner import Execution, SweepSummary
from hexgait.studies.store import ResultsStore, table_columns
from hexgait.studies.study import Row, scenario_runner

OBJECTIVE = "electrical_cost_of_transport"
PAPER_CHOICE = {
    "body_height": 0.0625,
    "foot_radius": 0.3,
    "step_height": 0.025,
    "cycle_time": 6.0,
    "duty_factor": 5 / 6,
}
SPACE = {"body_height": (0.025, 0.2), "foot_radius": (0.275, 0.4), "step_height": (0.01, 0.1)}
CYCLE_SIXTHS = (7, 40)  # cycle of 6 m ticks: 2.1 to 12 s at 20 Hz
DEFAULT_WARMUP_CYCLES = 1  # steady state: the entry from the standing stance is not what a gait costs
SEARCHED = (*SPACE, "cycle_time", "duty_factor", "gait")
_SECONDS_PER_TRIAL = 0.5  # the cheapest trial (a short mx106 walk) on one core
MAX_SEED = 2**32 - 1  # the sampler's seed seeds NumPy's Mersenne Twister
_OPTUNA_COLUMNS = {  # Optuna's own tables, by the columns a search store's must have where it has the table
    "studies": {"study_id", "study_name"},
    "trials": {"trial_id", "study_id", "state"},
    "version_info": {"schema_version", "library_version"},
}


@dataclass(frozen=True)
class SearchResult:
    """The best parameters found and their objective; the paper's choice under the same conditions; the numerical
    error of the objective at both; how many trials the search holds; and its Optuna study name."""

    best: dict[str, Any]
    best_value: float
    paper_value: float | None
    best_error: NumericalError
    paper_error: NumericalError | None
    trials: int
    study_name: str

    @property
    def improvement(self) -> float | None:
        """How much lower the best objective is than the paper's choice's, as a fraction."""
        if self.paper_value is None:
            return None
        return 1.0 - self.best_value / self.paper_value

    @property
    def uncertainty(self) -> float | None:
        """The numerical error of the difference best − paper: the sum of both values' errors (absolute)."""
        if self.paper_value is None or self.paper_error is None:
            return None
        return self.best_error.relative_error * abs(self.best_value) + self.paper_error.relative_error * abs(
            self.paper_value
        )

    @property
    def significant(self) -> bool:
        """Whether best and paper differ by more than their numerical error."""
        if self.paper_value is None or self.uncertainty is None:
            return False
        return abs(self.paper_value - self.best_value) > self.uncertainty


def search_identity(conditions: dict[str, Any], robot: str | None) -> dict[str, Any]:
    """Everything that defines the search's objective; its hash names the Optuna study."""
    load_robot(robot)  # a robot file that does not exist or validate is refused here
    robot_hash = hashlib.sha256(robot_file(robot).read_bytes()).hexdigest()
    effective = effective_parameters({**conditions, "gait": "wave", **PAPER_CHOICE})
    return {
        "conditions": {k: v for k, v in effective.items() if k not in SEARCHED},
        "robot_sha256": robot_hash,
        "space": SPACE,
        "cycle_sixths": CYCLE_SIXTHS,
        "objective": OBJECTIVE,
        "source_fingerprint": source_fingerprint(),
    }


def check_search_store(db: Path) -> None:
    """Refuse a file whose tables that Optuna would use are not Optuna's (someone else's ``studies`` table, say):
    Optuna would fail on it, after changing it. The file is only read."""
    if not db.is_file() or db.stat().st_size == 0:
        return  # a new store; anything else but a file is refused by the results store
    tables = table_columns(db)
    for name, needed in _OPTUNA_COLUMNS.items():
        if name in tables and not needed <= tables[name]:
            shown = ", ".join(sorted(tables[name]))
            raise HexgaitError(
                f"{str(db)!r} is not a hexgait optimize store: its {name!r} table is not Optuna's (columns {shown}); "
                "give another --db"
            )


def study_name(identity: dict[str, Any]) -> str:
    digest = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()
    return f"hexgait-optimize-{digest[:16]}"


def optimize(
    db: Path,
    trials: int,
    conditions: dict[str, Any],
    robot: str | None = None,
    seed: int = 0,
    execution: Execution | None = None,
) -> SearchResult:
    """Run ``trials`` more trials of the search these conditions define (continuing it if ``db`` holds it) and
    return the best, compared with the paper's choice."""
    try:
        import optuna
    except ImportError:
        raise HexgaitError("optimize needs Optuna: pip install optuna") from None
    if trials < 1:
        raise HexgaitError(f"trials {trials}: must be >= 1")
    if not 0 <= seed <= MAX_SEED:
        raise HexgaitError(f"seed {seed}: must be a whole number in [0, {MAX_SEED}] (the sampler's seed)")
    budget.check(f"{trials:,} trials", seconds=trials * _SECONDS_PER_TRIAL)
    clash = sorted(set(conditions) & set(SEARCHED))
    if clash:
        raise HexgaitError(f"{clash[0]} is searched; it cannot also be fixed")
    conditions = {"warmup_cycles": DEFAULT_WARMUP_CYCLES, **conditions}
    identity = search_identity(conditions, robot)
    rate = conditions.get("rate", 20.0)
    longest = {**conditions, "gait": "wave", **PAPER_CHOICE, "cycle_time": 6 * CYCLE_SIXTHS[1] / rate}
    check_walk_budget(walk_settings(longest), "the longest trial, a walk")
    check_search_store(db)
    name = study_name(identity)
    execution = execution or Execution(workers=1)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    db.parent.mkdir(parents=True, exist_ok=True)
    try:
        study = optuna.create_study(
            study_name=name,
            storage=f"sqlite:///{db}",
            load_if_exists=True,
            direction="minimize",
            sampler=optuna.samplers.TPESampler(seed=seed),
        )
    except (optuna.exceptions.StorageInternalError, RuntimeError) as exc:  # a store of another Optuna schema, say
        raise HexgaitError(f"{db} cannot hold the search: {str(exc).splitlines()[0]}") from None
    study.set_user_attr("identity", identity)
    sweeps: list[SweepSummary] = []
    quiet = Execution(execution.backend, 1, execution.address, progress=False)
    meter = Progress(trials, f"optimize ({name})", enabled=execution.progress, unit="trial")
    with ResultsStore(db) as store:
        run = scenario_runner(store, quiet, robot, "optimize", sweeps)

        def objective(trial: Any) -> float:
            ticks = 6 * trial.suggest_int("cycle_sixths", *CYCLE_SIXTHS)
            support = trial.suggest_int("support_ticks", math.ceil(ticks / 2), ticks - 1)
            params = {
                **conditions,
                "gait": "wave",
                **{name: trial.suggest_float(name, low, high) for name, (low, high) in SPACE.items()},
                "cycle_time": ticks / rate,
                "duty_factor": support / ticks,
            }
            (row,) = run([params])
            if not _walked(row):
                trial.set_user_attr("outcome", _outcome(row))
                raise optuna.TrialPruned(_outcome(row))
            trial.set_user_attr("params", {k: params[k] for k in (*SPACE, "cycle_time", "duty_factor")})
            return float(row[OBJECTIVE])

        def report(study: Any, trial: Any) -> None:
            completed = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
            best = f"best {min(t.value for t in completed):.4g}" if completed else "no trial walked yet"
            meter.advance(trial.state != optuna.trial.TrialState.COMPLETE, best)

        study.optimize(objective, n_trials=trials, catch=(), callbacks=[report])
        completed = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
        meter.close(succeeded=bool(completed))
        if not completed:
            raise HexgaitError(_why_none_walked(study, conditions, run))
        best = study.best_trial
        paper_params = {**conditions, "gait": "wave", **PAPER_CHOICE}
        (paper,) = run([paper_params])
        best_error = numerical_errors({**conditions, "gait": "wave", **best.user_attrs["params"]}, (OBJECTIVE,), run)
        paper_error = numerical_errors(paper_params, (OBJECTIVE,), run)[OBJECTIVE] if _walked(paper) else None
    assert best.value is not None  # a completed trial has its value
    return SearchResult(
        best.user_attrs["params"],
        float(best.value),
        float(paper[OBJECTIVE]) if _walked(paper) else None,
        best_error[OBJECTIVE],
        paper_error,
        len(study.trials),
        name,
    )


def _walked(row: Row) -> bool:
    return row["status"] == "ok" and not row["fell"] and row[OBJECTIVE] is not None


def _outcome(row: Row) -> str:
    if row["status"] != "ok":
        return f"could not run: {row['error']}"
    return "fell" if row["fell"] else "made no progress"


def _why_none_walked(study: Any, conditions: dict[str, Any], run: Any) -> str:
    """How the trials ended, and which condition is to blame: the paper's gait is walked with each given condition
    put back to its default in turn; the conditions whose default lets it walk are named. One line."""
    outcomes = [str(trial.user_attrs.get("outcome", "did not finish")) for trial in study.trials]
    kinds: dict[str, int] = {}
    for outcome in outcomes:
        kind = outcome.partition(":")[0]
        kinds[kind] = kinds.get(kind, 0) + 1
    ended = ", ".join(f"{n} {kind}" for kind, n in sorted(kinds.items(), key=lambda item: -item[1]))
    first = outcomes[0] if outcomes else "none ran"
    given = {k: v for k, v in conditions.items() if k != "warmup_cycles"}
    paper = {"gait": "wave", **PAPER_CHOICE}
    blamed = [
        name
        for name in sorted(given)
        if _walked(run([{**{k: v for k, v in conditions.items() if k != name}, **paper}])[0])
    ]
    shown = ", ".join(f"{k} = {v}" for k, v in sorted(given.items())) or "the defaults"
    if blamed:
        culprits = " or ".join(f"{name} = {given[name]}" for name in blamed)
        verdict = f"{culprits} is what no gait of the search walks under (at its default, the paper's gait walks)"
    else:
        verdict = "putting any one condition back to its default does not let the paper's gait walk either"
    return f"none of the {len(outcomes)} trials walked under {shown}: {verdict}; {ended}; the first {first}"
