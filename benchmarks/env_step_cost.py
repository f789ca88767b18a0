"""Cost of a step of the Gymnasium environment against a control tick of `hexgait walk`, measured in the same run.

    python benchmarks/env_step_cost.py [--terrain rough:0.05] [--servo mx106] [--cycles N] [--repeats K]

Both walk the same gait on the same terrain with the same servo model: the walk through ``simulate_walk`` (what
`hexgait walk` runs: a gait cycle per ``rollout`` call, then the metrics), the environment one ``step`` a tick with a
zero residual (``gymnasium.make``'s wrappers included), which is the same walk bit for bit. Printed: control ticks
and physics steps per second of each, best of K, and the ratio env / walk (1 when the environment adds nothing).
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np

import hexgait
from hexgait.envs import ENV_ID
from hexgait.scenario import walk_settings
from hexgait.walk import WalkResult, simulate_walk


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--terrain", default="rough:0.05")
    parser.add_argument("--servo", default="mx106")
    parser.add_argument("--cycles", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    robot = hexgait.load_robot()
    settings = walk_settings({"terrain": args.terrain, "servo": args.servo, "cycles": args.cycles})
    ticks, steps_per_tick = settings.settle_ticks + settings.walk_ticks, settings.steps_per_tick

    walk_rates, env_rates, resets = [], [], []
    for _ in range(args.repeats):
        started = time.perf_counter()
        walk = simulate_walk(robot, settings)
        walk_rates.append(ticks / (time.perf_counter() - started))
        env_rate, reset, same = _env_rate(args.terrain, args.servo, settings.walk_ticks, walk)
        env_rates.append(env_rate)
        resets.append(reset)
    walk_rate, env_rate = max(walk_rates), max(env_rates)
    print(
        f"terrain {args.terrain}, servo {args.servo}, timestep {settings.physics_timestep * 1000:g} ms, "
        f"{steps_per_tick} physics steps a tick, {settings.walk_ticks} walked ticks, best of {args.repeats}"
    )
    print(
        f"  hexgait walk: {walk_rate:8.1f} ticks/s, {walk_rate * steps_per_tick:8.0f} physics steps/s "
        f"({settings.settle_ticks} settling ticks and the metrics included)"
    )
    print(
        f"  env.step    : {env_rate:8.1f} steps/s, {env_rate * steps_per_tick:8.0f} physics steps/s "
        f"(reset: {min(resets) * 1000:.0f} ms, settling included)"
    )
    print(f"  ratio env / walk = {env_rate / walk_rate:.3f}; the same walk bit for bit: {same}")


def _env_rate(terrain: str, servo: str, ticks: int, walk: WalkResult) -> tuple[float, float, bool]:
    """(steps per second, reset time in s, whether the zero residual walked ``walk``'s walk)."""
    env = gymnasium.make(
        ENV_ID, terrain=terrain, servo=servo, reset_noise_scale=0.0, record=True, max_episode_steps=ticks + 1
    )
    started = time.perf_counter()
    env.reset(seed=0)
    reset = time.perf_counter() - started
    action = np.zeros(24, np.float32)
    started = time.perf_counter()
    for _ in range(ticks):
        env.step(action)
    rate = ticks / (time.perf_counter() - started)
    same = bool(np.array_equal(env.unwrapped.episode_recording().qpos, walk.recording.qpos))
    env.close()
    return rate, reset, same


if __name__ == "__main__":
    main()
