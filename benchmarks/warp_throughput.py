"""Throughput of MuJoCo Warp's batched worlds against C MuJoCo on CPU threads, in worlds × physics steps per second,
for batches of walks that share a model, in one run.

    python benchmarks/warp_throughput.py [--device cuda:0|cpu] [--worlds 1 8 64 512 4096] [--servo coppeliasim]
        [--duration 0.5] [--settle-time 0.2] [--threads N] [--c-max-worlds 512]

Each batch is simulated end to end as a sweep runs it: the start states, the stepping, the recordings read back
(``hexgait.physics.warp.simulate_worlds`` on the device; ``hexgait.physics.simulation.simulate`` of each walk on a
pool of ``--threads`` CPU threads, as the local backend runs a sweep's open-loop walks). The walks differ in step
height, one world each. Warp's kernels are compiled (or loaded from its kernel cache) by a warm-up batch before
anything is timed; each timed batch still builds its model and captures its graph, as in a sweep. C MuJoCo runs at
most ``--c-max-worlds`` walks (its throughput no longer grows once every thread has a few); the table says when it
ran fewer. The device defaults to the first GPU when there is one, else the CPU (where Warp is slow: that is for the
tests, not for sweeps).
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor

import hexgait
from hexgait.description import RobotDescription
from hexgait.physics.simulation import simulate
from hexgait.physics.warp import default_device, describe_device, simulate_worlds
from hexgait.scenario import walk_settings
from hexgait.settings import WalkSettings

GPU_WORLDS = (1, 8, 64, 512, 4096)
CPU_WORLDS = (1, 8, 64)


def walks(count: int, servo: str, duration: float, settle_time: float) -> list[WalkSettings]:
    """``count`` walks of one model, their step heights spread over 20–40 mm."""
    heights = [0.02 + 0.02 * k / max(1, count - 1) for k in range(count)]
    return [
        walk_settings({"servo": servo, "duration": duration, "settle_time": settle_time, "step_height": round(h, 6)})
        for h in heights
    ]


def simulate_on_threads(robot: RobotDescription, batch: Sequence[WalkSettings], threads: int) -> list[object]:
    """Each walk simulated by C MuJoCo, ``threads`` at a time: its result, or its error."""

    def one(settings: WalkSettings) -> object:
        try:
            return simulate(robot, settings)
        except Exception as exc:
            return exc

    with ThreadPoolExecutor(max_workers=threads) as pool:
        return list(pool.map(one, batch))


def timed(run: Callable[..., Sequence[object]], *args: object) -> float:
    """Wall time of one batch, s; a walk that fails stops the benchmark."""
    started = time.perf_counter()
    results = run(*args)
    wall = time.perf_counter() - started
    failed = [r for r in results if isinstance(r, Exception)]
    if failed:
        raise SystemExit(f"{len(failed)} walks failed: {failed[0]}")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default=None, help="Warp device (default: the first GPU, else cpu)")
    parser.add_argument(
        "--worlds", type=int, nargs="+", help=f"batch sizes (default {GPU_WORLDS}; on cpu {CPU_WORLDS})"
    )
    parser.add_argument("--servo", default="coppeliasim")
    parser.add_argument("--duration", type=float, default=0.5, help="measured walk, s")
    parser.add_argument("--settle-time", type=float, default=0.2, help="standing before the walk, s")
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1, help="C MuJoCo's threads")
    parser.add_argument("--c-max-worlds", type=int, default=512)
    args = parser.parse_args()
    device = args.device or default_device()
    sizes = args.worlds or (CPU_WORLDS if device == "cpu" else GPU_WORLDS)
    robot = hexgait.load_robot()
    batch = walks(max(sizes), args.servo, args.duration, args.settle_time)
    first = batch[0]
    steps = (first.settle_ticks + first.warmup_ticks + first.walk_ticks) * first.steps_per_tick
    timed(simulate_worlds, robot, batch[:1], device)  # compiles Warp's kernels, or loads them from its cache
    print(
        f"Warp on {describe_device(device)} against C MuJoCo on {args.threads} threads; {args.servo}, "
        f"{steps} physics steps a walk ({args.settle_time:g} s settling, {args.duration:g} s walking)"
    )
    print(f"{'worlds':>7} {'Warp s':>9} {'Warp worlds·steps/s':>20} {'C s':>9} {'C worlds·steps/s':>17} {'Warp/C':>7}")
    for size in sizes:
        warp_wall = timed(simulate_worlds, robot, batch[:size], device)
        c_size = min(size, args.c_max_worlds)
        c_wall = timed(simulate_on_threads, robot, batch[:c_size], args.threads)
        warp_rate, c_rate = size * steps / warp_wall, c_size * steps / c_wall
        note = "" if c_size == size else f"  (C ran {c_size} walks)"
        print(
            f"{size:>7} {warp_wall:>9.2f} {warp_rate:>20,.0f} {c_wall:>9.2f} {c_rate:>17,.0f} "
            f"{warp_rate / c_rate:>7.2f}{note}"
        )


if __name__ == "__main__":
    main()
