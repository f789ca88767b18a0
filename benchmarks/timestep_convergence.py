"""Timestep convergence: each candidate physics step against half of it, on the paper's default walk.

    python benchmarks/timestep_convergence.py [--servo coppeliasim|mx106] [--terrain flat]

A step is accepted when every compared metric is within 2 % of its value at half the step (distances within 2 % of
the commanded travel V T, where the measured one can be near zero). Results and the defaults chosen: docs/physics.md.
"""

from __future__ import annotations

import argparse

import hexgait
from hexgait.simulation import WalkSettings, simulate_walk
from hexgait.terrain import parse_terrain

COMPARED = ("sum_rms_power_w", "energy_j", "electrical_energy_j", "distance_m", "peak_torque_nm")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--servo", default="coppeliasim")
    parser.add_argument("--terrain", default="flat")
    parser.add_argument("--steps", default="0.005,0.0025,0.002,0.001,0.0005,0.00025")
    args = parser.parse_args()
    robot = hexgait.load_robot()
    terrain = parse_terrain(args.terrain)
    steps = [float(s) for s in args.steps.split(",")]
    results = {}
    for dt in sorted(set(steps + [s / 2 for s in steps])):
        results[dt] = simulate_walk(robot, WalkSettings(terrain=terrain, servo_model=args.servo, timestep=dt)).metrics
    travel = WalkSettings().gait.velocity[0] * WalkSettings().gait.cycle_time
    print(f"servo {args.servo}, terrain {args.terrain}; worst relative change against half the step")
    print(f"{'timestep':>9}  " + "  ".join(f"{name:>20}" for name in COMPARED) + "  accepted")
    for dt in steps:
        fine, coarse = results[dt / 2], results[dt]
        changes = []
        for name in COMPARED:
            a, b = getattr(coarse, name), getattr(fine, name)
            scale = travel if name == "distance_m" else abs(b)
            changes.append(abs(a - b) / scale)
        accepted = max(changes) <= 0.02
        print(f"{dt:9.5f}  " + "  ".join(f"{c:20.2%}" for c in changes) + f"  {'yes' if accepted else 'no'}")
    for dt in sorted(results):
        m = results[dt]
        print(
            f"  dt {dt:.6f}: Σ RMS {m.sum_rms_power_w:.3f} W, energy {m.energy_j:.3f} J, "
            f"distance {m.distance_m * 1000:.1f} mm, real-time factor {m.real_time_factor:.0f}"
        )


if __name__ == "__main__":
    main()
