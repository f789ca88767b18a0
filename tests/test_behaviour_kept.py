"""Restructuring keeps the numbers: the paper's walk and four others, the gait's joint targets and the goal ticks a
hardware walk sends are those recorded in ``tests/data/behaviour_recorded.json``. The file says when and why it was
last recorded: only a deliberate change of physics or of the gait records it again (the restructuring of the code
into a controller seam, a physics package and registries kept the values recorded before it, at 05b3ea6)."""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from hexgait.gait import GaitGenerator, GaitParameters, named_pattern
from hexgait.hardware.mapping import ServoMap
from hexgait.scenario import walk_settings
from hexgait.walk import simulate_walk

RECORDED = json.loads((Path(__file__).parent / "data" / "behaviour_recorded.json").read_text())
GAITS = {
    "wave": GaitParameters(),
    "tripod_turn": GaitParameters(pattern=named_pattern("tripod"), velocity=(0.02, 0.005), yaw_rate=0.05),
    "ripple": GaitParameters(pattern=named_pattern("ripple"), cycle_time=3.0),
}
HARDWARE_GAITS = {"wave": GaitParameters(), "fast": GaitParameters(cycle_time=1.2, velocity=(0.04, 0.0))}


def _sha256(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()


@pytest.mark.parametrize("name", list(RECORDED["walks"]))
def test_a_walk_has_the_recorded_metrics(robot, name):
    recorded = RECORDED["walks"][name]
    walk = simulate_walk(robot, walk_settings(recorded["params"]))
    now = {**walk.metrics.as_dict(), **walk.statistics.as_dict()}
    for metric, value in recorded["metrics"].items():
        assert now[metric] == (value if value is None else pytest.approx(value, rel=1e-9, abs=1e-12)), metric


@pytest.mark.parametrize("name", list(GAITS))
def test_the_gait_has_the_recorded_joint_targets(robot, name):
    trajectory = GaitGenerator(robot, GAITS[name]).run(2)
    assert _sha256(trajectory.q) == RECORDED["gaits"][name]["q_sha256"]


@pytest.mark.parametrize("name", list(HARDWARE_GAITS))
def test_a_hardware_walk_sends_the_recorded_goal_ticks(robot, name):
    gait = HARDWARE_GAITS[name]
    generator = GaitGenerator(robot, gait)
    q = np.array([generator.step().q.ravel() for _ in range(gait.ticks_per_cycle)])
    ticks = ServoMap.from_robot(robot).to_ticks(q).astype(np.int64)
    assert _sha256(ticks) == RECORDED["hardware_goal_ticks_sha256"][name]


REPRODUCTION = Path(__file__).parents[1] / "docs" / "reproduction"
COMMITTED_ROWS = [("body-height.csv", 0), ("body-height.csv", 1), ("foot-radius.csv", 5), ("slope.csv", 3)]


@pytest.mark.parametrize(("table", "row"), COMMITTED_ROWS)
def test_the_committed_reproduction_tables_are_what_the_code_computes(robot, table, row):
    """A row of the committed report's tables, walked again from its own parameters, gives its own metrics."""
    import pandas as pd

    from hexgait.parameters import PARAMETERS

    committed = pd.read_csv(REPRODUCTION / table).iloc[row].to_dict()
    params = {k: v for k, v in committed.items() if k in PARAMETERS and not pd.isna(v) and k != "cycles"}
    if "slope_deg" in params or "rough_height" in params:
        del params["terrain"]  # the shorthand stands for it
    walk = simulate_walk(robot, walk_settings(params))
    for metric in ("sum_rms_power_w", "energy_j", "electrical_energy_j", "distance_m", "max_slip_m"):
        assert walk.metrics.as_dict()[metric] == pytest.approx(committed[metric], rel=1e-9, abs=1e-12), metric
