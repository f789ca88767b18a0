"""The first release's reproduction timed with today's code, against the first release itself, in one run.

    python benchmarks/reproduce_speed.py [--workers 2] [--first-release DIR] [--repeats 1]

The first release's ``hexgait reproduce`` (c0eaa5f, 2026-12-13) walked 139 walks: the body-height (60), foot-radius
(44) and slope (11 and its bisection) studies, and the paper's rough terrain at 4 heights with 5 seeds (20), fixed
gait. Today's reproduction is larger (ensembles of 20 seeds, the closed loop, the numerical-error walks), so this
runs those same studies with today's code: the three studies as ``hexgait study`` runs them (figure and table
included) and the rough walks as a sweep, each into a fresh store. With ``--first-release`` (a checkout of c0eaa5f,
``git worktree add DIR c0eaa5f``) each repeat also runs that checkout's ``hexgait reproduce`` in this environment,
just before, and prints the paired ratio: this machine's speed varies from minute to minute.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hexgait.studies import ResultsStore
from hexgait.studies.registry import STUDIES
from hexgait.studies.runner import Execution, make_points, run_sweep
from hexgait.studies.study import run_study, study_scenarios

FIRST_RELEASE_SEEDS = 5  # the rough study's ensemble in the first release
FIRST_RELEASE_HEIGHTS = (0.025, 0.05, 0.075, 0.1)


def today(workers: int) -> tuple[float, list[str]]:
    """Wall time of the first release's studies run by today's code, s, and a line for each part."""
    execution = Execution(workers=workers, progress=False)
    lines, total = [], 0.0
    with tempfile.TemporaryDirectory() as folder:
        for name in ("body-height", "foot-radius", "slope"):
            with ResultsStore(Path(folder) / f"{name}.sqlite") as store:
                started = time.perf_counter()
                result = run_study(STUDIES[name], store, Path(folder) / name, execution=execution)
                wall = time.perf_counter() - started
            simulated = sum(s.simulated_s for s in result.sweeps)
            lines.append(_line(name, len(result.rows), wall, simulated))
            total += wall
        scenarios, _ = study_scenarios(STUDIES["rough"], controllers=("fixed",))
        paper = [  # the paper's protocol, one cycle: not the closed-loop comparison's five-cycle walks
            s
            for s in scenarios
            if "cycles" not in s
            and s.get("rough_height") in FIRST_RELEASE_HEIGHTS
            and s.get("seed", 0) < FIRST_RELEASE_SEEDS
        ]
        with ResultsStore(Path(folder) / "rough.sqlite") as store:
            started = time.perf_counter()
            summary = run_sweep(make_points(paper), store, execution)
            wall = time.perf_counter() - started
        lines.append(_line("rough (paper's heights, 5 seeds)", len(paper), wall, summary.simulated_s))
        total += wall
    return total, lines


def first_release(checkout: Path, workers: int) -> float:
    """Wall time of the first release's own ``hexgait reproduce``, s."""
    environment = {**os.environ, "PYTHONPATH": str(checkout / "src")}
    with tempfile.TemporaryDirectory() as folder:
        started = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "hexgait", "reproduce", "--out", folder, "--workers", str(workers)],
            env=environment,
            cwd=checkout,
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        return time.perf_counter() - started


def _line(name: str, walks: int, wall: float, simulated: float) -> str:
    return f"  {name}: {walks} walks in {wall:.1f} s ({simulated / wall:.1f} simulated s per wall s)"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 2)
    parser.add_argument("--first-release", type=Path, help="a checkout of c0eaa5f, run in the same repeat")
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    for repeat in range(args.repeats):
        old = first_release(args.first_release, args.workers) if args.first_release else None
        wall, lines = today(args.workers)
        against = f"; the first release {old:.1f} s: {old / wall:.2f}×" if old is not None else ""
        print(f"repeat {repeat + 1}: today's code {wall:.1f} s{against}")
        print("\n".join(lines))


if __name__ == "__main__":
    main()
