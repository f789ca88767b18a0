"""IK throughput: leg solutions per second for a batch of 10⁶ foot targets (all six legs mixed).

python benchmarks/ik_throughput.py [--points N] [--repeats K]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import hexgait
from hexgait.kinematics import LegGeometry, forward_kinematics, inverse_kinematics


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    geometry = LegGeometry.from_robot(hexgait.load_robot())
    rng = np.random.default_rng(0)
    legs = rng.integers(0, 6, args.points)
    # Reachable targets: joint angles drawn around a standing posture, tarsus vertical.
    q = np.column_stack(
        [
            rng.uniform(-0.3, 0.3, args.points),
            rng.uniform(-1.2, -0.4, args.points),
            rng.uniform(1.4, 2.2, args.points),
            np.zeros(args.points),
        ]
    )
    q[:, 3] = np.pi / 2 - q[:, 1] - q[:, 2]
    points = forward_kinematics(q, geometry, legs)

    times = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        inverse_kinematics(points, geometry, legs)
        times.append(time.perf_counter() - start)
    best = min(times)
    print(
        f"IK, {args.points:,} points, best of {args.repeats}: {best * 1000:.1f} ms "
        f"= {args.points / best / 1e6:.2f} million leg solutions per second"
    )


if __name__ == "__main__":
    main()
