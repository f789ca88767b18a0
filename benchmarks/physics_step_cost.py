"""Cost of one physics step of `hexgait walk` against bare `mujoco.mj_step` on the exported model.

    python benchmarks/physics_step_cost.py [--servo coppeliasim|mx106] [--cycles N] [--repeats K]

Both run the same scene and the same joint targets, tick by tick: the walk through hexgait's simulation (rollout
in chunks, sensors, metrics), the bare run by loading the exported MJCF in plain MuJoCo and calling
``mj_step(model, data, nstep)`` once per control tick. The ratio bare / walk is 1 when hexgait adds nothing.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

import hexgait
from hexgait.controllers.fixed import FixedGait
from hexgait.description import RobotDescription
from hexgait.physics.simulation import place_standing
from hexgait.settings import WalkSettings
from hexgait.walk import WalkResult, simulate_walk


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--servo", default="coppeliasim")
    parser.add_argument("--cycles", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    robot = hexgait.load_robot()
    settings = WalkSettings(servo=args.servo, cycles=args.cycles)

    walk_costs, bare_costs = [], []
    for _ in range(args.repeats):
        result = simulate_walk(robot, settings)
        walk_costs.append(result.statistics.wall_time_s / result.statistics.physics_steps)
        bare_costs.append(_bare_cost(result, robot))
    walk, bare = min(walk_costs), min(bare_costs)
    statistics = result.statistics
    print(
        f"servo {args.servo}, timestep {settings.physics_timestep * 1000:g} ms, "
        f"{statistics.physics_steps} steps per run, best of {args.repeats}"
    )
    print(
        f"  hexgait walk: {walk * 1e6:.2f} µs per physics step "
        f"(real-time factor {statistics.sim_time_s / (walk * statistics.physics_steps):.1f})"
    )
    print(f"  bare mj_step: {bare * 1e6:.2f} µs per physics step")
    print(f"  ratio bare / walk = {bare / walk:.3f}")


def _bare_cost(result: WalkResult, robot: RobotDescription) -> float:
    settings = result.settings
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "scene.xml"
        result.scene.export(path)
        model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    controller = FixedGait(robot, settings.gait)
    stance = controller.stance()
    place_standing(result.scene, data, stance, settings.heading)
    plan = controller.plan(settings.warmup_ticks + settings.walk_ticks)
    targets = [stance.q.reshape(24)] * settings.settle_ticks + [q.reshape(24) for q in plan.q]
    steps = settings.steps_per_tick
    start = time.perf_counter()
    for target in targets:
        data.ctrl[:] = target
        mujoco.mj_step(model, data, nstep=steps)
    elapsed = time.perf_counter() - start
    if not np.all(np.isfinite(data.qpos)):
        raise SystemExit("error: the bare run diverged")
    return elapsed / (len(targets) * steps)


if __name__ == "__main__":
    main()
