"""Sweep throughput on every core against one: the same points run with 1 worker and with N (the local backend:
open-loop walks on N threads, closed-loop ones on N processes), into fresh stores, timed in one run: each
repeat times one worker, then N, and takes their ratio (this machine's speed varies from minute to minute).

    python benchmarks/sweep_scaling.py [--workers 2] [--points 8] [--servo coppeliasim] [--repeats 2]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from hexgait.studies import ResultsStore, grid_points
from hexgait.studies.runner import Execution, make_points, run_sweep


def timed(points: list, workers: int) -> float:
    with tempfile.TemporaryDirectory() as folder, ResultsStore(Path(folder) / "r.sqlite") as store:
        started = time.perf_counter()
        summary = run_sweep(points, store, Execution(workers=workers, progress=False))
        assert summary.failed == 0
        return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 2)
    parser.add_argument("--points", type=int, default=8)
    parser.add_argument("--servo", default="coppeliasim")
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    heights = [round(0.05 + 0.005 * k, 6) for k in range(args.points)]  # the body-height study's kind of grid
    points = make_points(grid_points({"body_height": heights}, {"servo": args.servo}))
    pairs = [(timed(points, 1), timed(points, args.workers)) for _ in range(args.repeats)]
    ratios = sorted(one / many for one, many in pairs)
    one, many = min(p[0] for p in pairs), min(p[1] for p in pairs)
    print(
        f"{args.points} walks ({args.servo}): 1 worker {one:.2f} s, {args.workers} workers {many:.2f} s (best of "
        f"{args.repeats}): {one / many:.2f}×; paired ratios median {statistics.median(ratios):.2f}× "
        f"(range {ratios[0]:.2f}–{ratios[-1]:.2f})"
    )


if __name__ == "__main__":
    main()
