"""The numerical error of a walk's metrics at its physics step, measured rather than assumed.

The walk is run at its step dt and at dt/4 and dt/8 (smaller is more accurate). The error estimate of a metric at
dt is the larger of its distance to the dt/8 value and the dt/4–dt/8 spread, relative to the dt/8 value; the
reference (dt/8) counts as converged when the two finest steps agree within :data:`CONVERGED_SPREAD`. A verdict that
compares two numbers calls a difference significant only when it exceeds these errors.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hexgait.scenario import effective_parameters

REFINEMENTS = (1, 4, 8)  # the step, then a quarter and an eighth of it
CONVERGED_SPREAD = 0.005
Row = dict[str, Any]


@dataclass(frozen=True)
class NumericalError:
    """One metric: its value at the step, at the finest step, the relative error estimate, and the relative spread
    of the two finest steps (the reference is converged when it is at most :data:`CONVERGED_SPREAD`)."""

    metric: str
    value: float
    reference: float
    relative_error: float
    reference_spread: float

    @property
    def converged(self) -> bool:
        return self.reference_spread <= CONVERGED_SPREAD


def refined_scenarios(params: dict[str, Any]) -> list[dict[str, Any]]:
    """The scenario at its own physics step and at each refinement of it."""
    step = effective_parameters(params)["timestep"]
    return [{**params, "timestep": float(f"{step / k:.12g}")} for k in REFINEMENTS]


def numerical_errors(
    params: dict[str, Any], metrics: tuple[str, ...], run: Callable[[list[dict[str, Any]]], list[Row]]
) -> dict[str, NumericalError]:
    """Run the scenario at its step and the refinements (``run`` returns their rows) and estimate each metric's
    error. A refinement that fails to simulate raises: no error estimate exists then."""
    rows = run(refined_scenarios(params))
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        raise RuntimeError(f"timestep refinement failed at {failed[0]['timestep']} s: {failed[0]['error']}")
    coarse, fine, finest = rows
    errors = {}
    for metric in metrics:
        value, middle, reference = coarse[metric], fine[metric], finest[metric]
        scale = abs(reference) or 1.0
        errors[metric] = NumericalError(
            metric,
            value,
            reference,
            max(abs(value - reference), abs(middle - reference)) / scale,
            abs(middle - reference) / scale,
        )
    return errors
