"""Energy-optimal gait search: Optuna's TPE sampler over body height, foot radius, step height, duty factor and
cycle time, minimising the electrical cost of transport at a given speed and terrain, subject to not falling.

The search is stored in the same SQLite file as the results (Optuna's own tables beside ``results``), so it can be
stopped and continued; every walk it tries is also a row of the results store. Cycle time and duty factor are
searched on whole control ticks — the cycle a multiple of six ticks so the wave gait's lift-offs fall on ticks —
because the gait refuses anything else.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hexgait.errors import HexgaitError
from hexgait.studies.runner import make_points, run_point
from hexgait.studies.store import ResultsStore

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


@dataclass(frozen=True)
class SearchResult:
    """The best parameters found, their objective, the paper's choice under the same conditions, and the count."""

    best: dict[str, Any]
    best_value: float
    paper_value: float | None
    trials: int

    @property
    def improvement(self) -> float | None:
        """How much lower the best objective is than the paper's choice's, as a fraction."""
        if self.paper_value is None:
            return None
        return 1.0 - self.best_value / self.paper_value


def optimize(
    db: Path,
    trials: int,
    conditions: dict[str, Any],
    robot: str | None = None,
    seed: int = 0,
    study_name: str = "hexgait-optimize",
) -> SearchResult:
    """Run ``trials`` more trials (continuing a stored search of the same name) and return the best."""
    try:
        import optuna
    except ImportError:
        raise HexgaitError("optimize needs Optuna: pip install optuna") from None
    if trials < 1:
        raise HexgaitError(f"trials {trials}: must be >= 1")
    clash = sorted(set(conditions) & (set(SPACE) | {"cycle_time", "duty_factor", "gait"}))
    if clash:
        raise HexgaitError(f"{clash[0]} is searched; it cannot also be fixed")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    db.parent.mkdir(parents=True, exist_ok=True)
    study = optuna.create_study(
        study_name=study_name,
        storage=f"sqlite:///{db}",
        load_if_exists=True,
        direction="minimize",
        sampler=optuna.samplers.TPESampler(seed=seed),
    )
    with ResultsStore(db) as store:
        rate = conditions.get("rate", 20.0)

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
            row = _walk(params, store, robot)
            if row["status"] != "ok" or row["fell"] or row[OBJECTIVE] is None:
                raise optuna.TrialPruned(row["error"] or "fell or made no progress")
            trial.set_user_attr("params", {k: params[k] for k in (*SPACE, "cycle_time", "duty_factor")})
            return float(row[OBJECTIVE])

        study.optimize(objective, n_trials=trials, catch=())
        paper = _walk({**conditions, "gait": "wave", **PAPER_CHOICE}, store, robot)
    completed = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    if not completed:
        raise HexgaitError(f"none of the {len(study.trials)} trials walked without falling; widen the conditions")
    best = study.best_trial
    paper_value = paper[OBJECTIVE] if paper["status"] == "ok" and not paper["fell"] else None
    return SearchResult(best.user_attrs["params"], float(best.value), paper_value, len(study.trials))


def _walk(params: dict[str, Any], store: ResultsStore, robot: str | None) -> dict[str, Any]:
    (point,) = make_points([params], robot)
    stored = store.row(point.key)
    if stored is not None:
        return stored
    row = run_point(point)
    store.write(row)
    return row
