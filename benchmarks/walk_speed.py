"""The paper's walk at today's default physics against the first release's (implicitfast with 3 noslip iterations at
0.25 ms), timed as paired ratios in one run: each repeat walks both, one after the other, on flat and on slope:20,
and the ratio of the pair is taken, so that a change in the machine's speed between repeats falls on both.

    python benchmarks/walk_speed.py [--repeats 8] [--servo coppeliasim]

Each walk is ``hexgait.walk.simulate_walk`` whole (planning, physics, metrics) in this process; CPU time, which
other jobs disturb less than wall time, is reported beside it.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import hexgait.physics.simulation as simulation
from hexgait.description import RobotDescription, load_robot
from hexgait.physics.model import Scene
from hexgait.scenario import walk_settings
from hexgait.walk import simulate_walk
from timestep_convergence import CANDIDATES, FIRST_RELEASE_STEPS, TODAY, apply_options

_BUILD_SCENE = simulation.build_scene


def walk_seconds(robot: RobotDescription, servo: str, terrain: str, first_release: bool) -> tuple[float, float]:
    """(wall, CPU) seconds of one whole walk, at the first release's formulation or at today's default."""
    params: dict[str, Any] = {"servo": servo, "terrain": terrain}
    if first_release:
        params["timestep"] = FIRST_RELEASE_STEPS[servo]

        def build(*args: Any) -> Scene:
            scene = _BUILD_SCENE(*args)
            apply_options(scene.model, CANDIDATES[TODAY].opt)
            return scene

        simulation.build_scene = build
    try:
        settings = walk_settings(params, accuracy_checked=False)
        wall, cpu = time.perf_counter(), time.process_time()
        simulate_walk(robot, settings)
        return time.perf_counter() - wall, time.process_time() - cpu
    finally:
        simulation.build_scene = _BUILD_SCENE


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=8)
    parser.add_argument("--servo", default="coppeliasim")
    args = parser.parse_args()
    robot = load_robot()
    for terrain in ("flat", "slope:20"):
        walk_seconds(robot, args.servo, terrain, False)  # a first walk warms the caches up
        pairs = [
            (walk_seconds(robot, args.servo, terrain, True), walk_seconds(robot, args.servo, terrain, False))
            for _ in range(args.repeats)
        ]
        for kind, k in (("wall", 0), ("CPU", 1)):
            ratios = sorted(old[k] / new[k] for old, new in pairs)
            best = min(old[k] for old, _ in pairs) / min(new[k] for _, new in pairs)
            print(
                f"{args.servo} {terrain}, {kind}: first release {min(o[k] for o, _ in pairs):.2f} s, today "
                f"{min(n[k] for _, n in pairs):.2f} s (best of {args.repeats}); paired ratio median "
                f"{statistics.median(ratios):.2f}× (range {ratios[0]:.2f}–{ratios[-1]:.2f}), best over best {best:.2f}×"
            )


if __name__ == "__main__":
    main()
