"""MuJoCo Warp's batched worlds against C MuJoCo, walk by walk: the parity table of docs/warp.md.

    python benchmarks/warp_parity.py [--device cpu|cuda:0] [--duration 1.0]

For each servo law and terrain (flat, ``slope:20``) three worlds — the paper's walk, 30 mm steps, a 70 mm body
height — walk ``--duration`` s after the paper's 1 s of settling, as the worlds of one Warp model; each is compared
with ``hexgait.walk.simulate_walk`` (C MuJoCo, float64) of the same settings. Columns: the largest |Δ| at the walk's
end of the body position, of its orientation quaternion and of the joint angles; the largest joint |Δ| over the
measured window; the metric with the largest relative difference (differences below 1e-6 taken as none), and the
largest among the energies, distance and costs of transport. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys

import numpy as np

import hexgait
from hexgait.metrics import compute_metrics
from hexgait.physics.warp import describe_device, simulate_worlds
from hexgait.scenario import walk_settings
from hexgait.walk import simulate_walk

GAITS = {"paper's": {}, "step height 30 mm": {"step_height": 0.03}, "body height 70 mm": {"body_height": 0.07}}
SCENES = [(servo, terrain) for servo in ("coppeliasim", "mx106") for terrain in ("flat", "slope:20")]
TOTALS = ("energy_j", "electrical_energy_j", "distance_m", "cost_of_transport", "electrical_cost_of_transport")
NEGLIGIBLE = 1e-6  # an absolute difference below this is none


def relative_differences(warp: dict[str, object], c: dict[str, object]) -> dict[str, float]:
    """|Δ| / |C value| of each numeric metric: differences below :data:`NEGLIGIBLE` as 0, a value that is finite on
    one side only (or any difference from a C value of 0) as infinite."""
    out = {}
    for name, value in c.items():
        other = warp[name]
        if isinstance(value, bool) or not isinstance(value, float) or not isinstance(other, float):
            continue
        difference = abs(other - value)
        if math.isnan(value) and math.isnan(other):
            out[name] = 0.0
        elif not math.isfinite(difference):
            out[name] = math.inf
        elif difference < NEGLIGIBLE:
            out[name] = 0.0
        else:
            out[name] = difference / abs(value) if value != 0.0 else math.inf
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu", help="Warp device (default cpu)")
    parser.add_argument("--duration", type=float, default=1.0, help="walking after the 1 s of settling, s")
    args = parser.parse_args()
    robot = hexgait.load_robot()
    print(f"Warp on {describe_device(args.device)}; {args.duration:g} s of walking after 1 s of settling\n")
    print("| servo | terrain | gait | body | orientation | joints | joints, worst step | metrics: largest rel. Δ |")
    print("|---|---|---|---|---|---|---|---|")
    for servo, terrain in SCENES:
        walks = [
            walk_settings({"servo": servo, "terrain": terrain, "duration": args.duration, **gait})
            for gait in GAITS.values()
        ]
        with contextlib.redirect_stdout(sys.stderr):  # Warp reports what it compiles and loads on standard output
            worlds = simulate_worlds(robot, walks, device=args.device)
        for name, world, settings in zip(GAITS, worlds, walks, strict=True):
            if isinstance(world, Exception):
                raise SystemExit(f"{servo}, {terrain}, {name}: {world}")
            reference = simulate_walk(robot, settings)
            qpos, expected, joints = world.recording.qpos, reference.recording.qpos, world.scene.qpos_index
            assert qpos is not None and expected is not None  # simulated walks record their states
            body = np.abs(qpos[-1, :3] - expected[-1, :3]).max()
            orientation = np.abs(qpos[-1, 3:7] - expected[-1, 3:7]).max()
            end = np.abs(qpos[-1, joints] - expected[-1, joints]).max()
            worst = np.abs(qpos[:, joints] - expected[:, joints]).max()
            warp_metrics = compute_metrics(world.recording, robot, world.settings.gait).as_dict()
            relative = relative_differences(warp_metrics, reference.metrics.as_dict())
            largest = max(relative, key=relative.__getitem__)
            total = max(TOTALS, key=relative.__getitem__)
            metrics = f"{relative[largest]:.1e} {largest}; {relative[total]:.1e} {total}"
            print(
                f"| {servo} | {terrain} | {name} | {body:.1e} m | {orientation:.1e} | {end:.1e} rad | "
                f"{worst:.1e} rad | {metrics} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
