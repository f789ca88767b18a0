"""A two-parameter sweep on every core into a results store, read back as a table.

python examples/sweep.py
"""

from pathlib import Path

from hexgait.studies import ResultsStore, grid_points, load_results, run_sweep
from hexgait.studies.runner import Execution, make_points


def main() -> None:
    store = Path("out/examples/sweep.sqlite")
    grid = {"body_height": [0.05, 0.0625, 0.075], "step_height": [0.025, 0.05]}
    points = make_points(grid_points(grid, {"servo": "mx106"}))  # the cheaper servo model: a quick look
    with ResultsStore(store) as results:
        summary = run_sweep(points, results, Execution())
    print(f"{summary.ran} walks run, {summary.skipped} reused from {store}")
    table = load_results(store).pivot(index="body_height", columns="step_height", values="sum_rms_power_w")
    print(table.round(3))


if __name__ == "__main__":  # the worker processes import this file again: only the main process sweeps
    main()
