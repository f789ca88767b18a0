"""MuJoCo Warp's batched worlds against C MuJoCo, on Warp's CPU device (what CI has): the paper's walk on flat
ground and on a 20° slope, for both servo laws, a few worlds with different gaits each; refusals; a divergent world;
and `hexgait sweep --backend warp` end to end.

Warp compiles its kernels on first use, about a minute on two cores, into its kernel cache (~/.cache/warp, or
WARP_CACHE_PATH), which later runs reuse: keep that folder between CI runs.
"""

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("warp", reason="the warp backend's tests need Warp: pip install 'hexgait[gpu]'")
pytest.importorskip("mujoco_warp", reason="the warp backend's tests need MuJoCo Warp: pip install 'hexgait[gpu]'")

import hexgait.physics.warp as warp_backend
from hexgait.errors import HexgaitError
from hexgait.metrics import compute_metrics
from hexgait.physics.simulation import DivergenceError
from hexgait.physics.warp import simulate_worlds
from hexgait.scenario import walk_settings
from hexgait.studies import ResultsStore
from hexgait.studies.runner import Execution, make_points, run_sweep
from hexgait.walk import simulate_walk

POSITION_TOLERANCE = 1e-5  # m and rad, after 1 s of walking (measured: 3e-7 m for the body, 6e-6 rad for joints)
METRIC_TOLERANCE = {"rel": 1e-2, "abs": 1e-6}  # measured: 7e-3 at most (small lateral deviations), most below 1e-3
GAITS = ({}, {"step_height": 0.03}, {"body_height": 0.07})  # the paper's walk and two others, one world each
FAST = {"servo": "mx106", "duration": 0.5, "settle_time": 0.2}


@pytest.fixture(
    scope="module",
    params=[(s, t) for s in ("coppeliasim", "mx106") for t in ("flat", "slope:20")],
    ids=lambda p: f"{p[0]}-{p[1]}",
)
def pairs(request, robot):
    """(Warp's simulation, C MuJoCo's walk) of each gait: 1 s of walking after the paper's 1 s of settling."""
    servo, terrain = request.param
    walks = [walk_settings({"servo": servo, "terrain": terrain, "duration": 1.0, **gait}) for gait in GAITS]
    worlds = simulate_worlds(robot, walks, device="cpu")
    return [(world, simulate_walk(robot, walk)) for world, walk in zip(worlds, walks, strict=True)]


def test_body_and_joint_positions_match_c_mujoco_after_a_second_of_walking(pairs):
    for world, reference in pairs:
        assert not isinstance(world, Exception), world
        qpos, expected = world.recording.qpos, reference.recording.qpos
        assert qpos.shape == expected.shape
        joints = world.scene.qpos_index
        assert np.abs(qpos[-1, :7] - expected[-1, :7]).max() < POSITION_TOLERANCE  # body position, orientation
        assert np.abs(qpos[-1, joints] - expected[-1, joints]).max() < POSITION_TOLERANCE


def test_metrics_match_c_mujoco(pairs, robot):
    for world, reference in pairs:
        metrics = compute_metrics(world.recording, robot, world.settings.gait).as_dict()
        assert metrics == pytest.approx(reference.metrics.as_dict(), **METRIC_TOLERANCE)


def test_a_heightfield_a_terrain_of_boxes_and_an_unknown_device_are_refused(robot):
    with pytest.raises(HexgaitError, match="heightfield"):
        simulate_worlds(robot, [walk_settings({"terrain": "rough:0.01"})], device="cpu")
    with pytest.raises(HexgaitError, match="boxes"):
        simulate_worlds(robot, [walk_settings({"terrain": "curb:0.05"})], device="cpu")
    with pytest.raises(HexgaitError, match=r"available: .*cpu"):
        simulate_worlds(robot, [walk_settings(FAST)], device="tpu:7")


def test_a_world_that_diverges_fails_alone(robot, monkeypatch):
    prepare = warp_backend._prepare

    def poisoned(robot, scene, key, index, settings):  # the second world starts with a non-finite joint angle
        world = prepare(robot, scene, key, index, settings)
        return (
            world if index == 0 else replace(world, qpos=np.where(np.arange(len(world.qpos)) == 9, np.nan, world.qpos))
        )

    walks = [walk_settings(FAST), walk_settings({**FAST, "step_height": 0.03})]
    monkeypatch.setattr(warp_backend, "_prepare", poisoned)
    healthy, diverged = simulate_worlds(robot, walks, device="cpu")
    assert isinstance(diverged, DivergenceError) and "non-finite" in str(diverged)
    assert not isinstance(healthy, Exception)
    alone = simulate_walk(robot, walks[0]).recording.qpos
    assert np.abs(healthy.recording.qpos[-1] - alone[-1]).max() < POSITION_TOLERANCE


def test_a_warp_sweep_gives_the_rows_of_a_local_one(tmp_path):
    # Two mx106 points share a model (one Warp batch); the coppeliasim one runs alone, on the local backend.
    scenarios = [{**FAST, "step_height": h} for h in (0.025, 0.05)] + [{**FAST, "servo": "coppeliasim"}]
    points = make_points(scenarios)
    rows = {}
    for backend in ("local", "warp"):
        with ResultsStore(tmp_path / f"{backend}.sqlite") as store:
            run_sweep(points, store, Execution(backend, workers=1, progress=False))
            rows[backend] = sorted(store.rows(), key=lambda row: row["key"])
    assert [r.keys() for r in rows["warp"]] == [r.keys() for r in rows["local"]]
    assert all(row["status"] == "ok" for row in rows["warp"])
    for warp_row, local_row in zip(rows["warp"], rows["local"], strict=True):
        assert warp_row["key"] == local_row["key"]
        assert warp_row["sum_rms_power_w"] == pytest.approx(local_row["sum_rms_power_w"], rel=1e-2)
        assert warp_row["distance_m"] == pytest.approx(local_row["distance_m"], rel=1e-2)


def test_rows_computed_on_warp_are_never_reused_by_c_mujoco(tmp_path):
    points = make_points([{**FAST, "step_height": h} for h in (0.025, 0.05)])  # one Warp batch
    with ResultsStore(tmp_path / "r.sqlite") as store:
        run_sweep(points, store, Execution("warp", workers=1, progress=False))
        again_on_warp = run_sweep(points, store, Execution("warp", workers=1, progress=False))
        on_c = run_sweep(points, store, Execution("local", workers=1, progress=False))
        after_c_on_warp = run_sweep(points, store, Execution("warp", workers=1, progress=False))
    assert again_on_warp.ran == 0  # a Warp sweep reuses its own rows ...
    assert on_c.ran == 2 and on_c.stale == 2  # ... C MuJoCo does not: float32, 1e-3 apart
    assert after_c_on_warp.ran == 0  # and a Warp sweep takes C MuJoCo's rows, the more accurate


def test_sweep_command_line_on_warp(tmp_path):
    db = str(tmp_path / "r.sqlite")
    common = ["sweep", "--db", db, "--backend", "warp", "--servo", "mx106", "--duration", "0.5", "--settle-time"]
    result = _cli(*common, "0.2", "--param", "gait=wave,tripod", "--json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["failed"] == 0  # Warp's compile messages went to standard error
    rough = _cli(*common, "0.2", "--param", "gait=wave,tripod", "--terrain", "rough:0.01")
    assert rough.returncode == 2 and "heightfield" in rough.stderr


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "hexgait", *args], capture_output=True, text=True, timeout=600)
