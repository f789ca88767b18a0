"""The reactive controller in the physics: each reflex on a scripted ground (a block, a hole, a wall under the
wave gait's first transfer, of RR), the sensing modes, determinism, and the command line and sweeps."""

import json
import subprocess
import sys

import numpy as np
import pytest

from hexgait.physics.sensing import observation
from hexgait.physics.simulation import PhysicsSession
from hexgait.scenario import walk_settings
from hexgait.studies import ResultsStore
from hexgait.studies.runner import Execution, make_points, run_sweep
from hexgait.walk import simulate_walk

RR = 5
SPACING = 0.01  # m: a fine grid, for sharp edges
SHORT = {"controller": "reactive", "speed": 0.02, "duration": 3.0, "settle_time": 0.5, "grid_spacing": SPACING}
# At 20 mm/s RR's first transfer goes from its home (-0.247, -0.247) to (-0.177, -0.247) m, t = 0 to 1 s.


def heightmap(tmp_path, shape):
    """A 1.2 m square heightmap CSV around the robot: ``shape(x, y)`` is the altitude, m."""
    half = 0.6
    xs = np.arange(-half, half + SPACING / 2, SPACING)
    ys = xs[::-1]  # the first line is the +y edge
    heights = np.array([[shape(x, y) for x in xs] for y in ys])
    path = tmp_path / "ground.csv"
    np.savetxt(path, heights, delimiter=",")
    return f"heightmap:{path}"


def box(x0, x1, y0, y1, height):
    return lambda x, y: height if x0 <= x <= x1 and y0 <= y <= y1 else 0.0


def foot_heights(walk, leg, start, end):
    t = walk.recording.t
    window = (t >= start) & (t <= end)
    return walk.recording.foot_pos[window, leg, 2]


def test_a_foot_meeting_a_block_touches_down_early_on_top_of_it(robot, tmp_path):
    terrain = heightmap(tmp_path, box(-0.205, -0.15, -0.27, -0.22, 0.02))
    walk = simulate_walk(robot, walk_settings({**SHORT, "terrain": terrain}))
    assert walk.events["early_touchdown"] >= 1
    assert not walk.metrics.fell
    assert np.median(foot_heights(walk, RR, 1.2, 2.5)) > 0.015  # it stands on the block


def test_a_foot_finding_a_hole_searches_down_into_it(robot, tmp_path):
    terrain = heightmap(tmp_path, box(-0.20, -0.13, -0.28, -0.21, -0.05))
    walk = simulate_walk(robot, walk_settings({**SHORT, "terrain": terrain}))
    assert walk.events["searching"] >= 1
    assert not walk.metrics.fell
    fixed = simulate_walk(robot, walk_settings({**SHORT, "controller": "fixed", "terrain": terrain}))
    deepest, fixed_deepest = (np.min(foot_heights(w, RR, 1.0, 3.0)) for w in (walk, fixed))
    assert deepest < -0.035 and deepest < fixed_deepest - 0.01, (deepest, fixed_deepest)  # down in the hole


def test_a_swing_foot_hitting_a_wall_lifts_over_it(robot, tmp_path):
    terrain = heightmap(tmp_path, box(-0.215, -0.10, -0.32, -0.18, 0.04))
    walk = simulate_walk(robot, walk_settings({**SHORT, "terrain": terrain}))
    assert walk.events["elevator"] >= 1
    assert not walk.metrics.fell
    assert np.median(foot_heights(walk, RR, 1.5, 3.0)) > 0.03  # it got on top of the step


def test_a_reactive_walk_is_the_same_for_the_same_seeds(robot):
    params = {"controller": "reactive", "terrain": "rough:0.05:4", "duration": 3.0, "settle_time": 0.5}
    noisy = {**params, "sensing": "estimated", "sensor_delay": 0.02, "sensor_noise": 1.0, "sensor_seed": 3}
    first, again = (simulate_walk(robot, walk_settings(noisy)) for _ in range(2))
    assert first.metrics == again.metrics and first.events == again.events
    other = simulate_walk(robot, walk_settings({**noisy, "sensor_seed": 4}))
    assert other.metrics.energy_j != first.metrics.energy_j


def _standing_reading(robot, params):
    from hexgait.controllers.registry import make_controller

    settings = walk_settings({"controller": "reactive", **params})
    with PhysicsSession(robot, settings) as session:
        stance = make_controller("reactive", robot, settings.gait).stance()
        session.place(stance)
        session.advance(np.repeat(stance.q.reshape(1, 24), settings.settle_ticks, axis=0), 0)
        return session.observe(0)


def test_the_torques_tell_the_foot_forces_of_a_standing_robot(robot):
    touch, torque = (_standing_reading(robot, {"sensing": s}).foot_force for s in ("ideal", "estimated"))
    weight = robot.mass * 9.81
    assert touch.sum() == pytest.approx(weight, rel=0.02)
    assert torque.sum() == pytest.approx(weight, rel=0.05)
    np.testing.assert_allclose(torque, touch, atol=0.1 * weight / 6)


def test_the_servos_alone_tell_the_foot_forces_without_an_imu(robot):
    # `--sensing joints`, what the servo bus gives `hw walk`: no IMU, the estimate taking the body's z for the
    # vertical. On flat ground that is the vertical, on a slope the ground's normal, as the body stands parallel to it
    level_imu, level = (_standing_reading(robot, {"sensing": s}) for s in ("estimated", "joints"))
    assert level.orientation is None and level.angular_rate is None and level_imu.orientation is not None
    np.testing.assert_allclose(level.foot_force, level_imu.foot_force, atol=0.01 * robot.mass * 9.81 / 6)
    touch, sloped = (_standing_reading(robot, {"sensing": s, "terrain": "slope:20"}) for s in ("ideal", "joints"))
    assert sloped.foot_force.sum() == pytest.approx(touch.foot_force.sum(), rel=0.05)  # normal to the slope
    assert touch.foot_force.sum() == pytest.approx(robot.mass * 9.81 * np.cos(np.radians(20)), rel=0.02)


def test_a_delayed_reading_is_that_many_physics_steps_old(robot):
    settings = walk_settings({"controller": "reactive", "sensor_delay": 0.02})
    late = round(settings.sensor_delay / settings.physics_timestep)
    assert late > 1
    with PhysicsSession(robot, settings) as session:
        from hexgait.controllers.registry import make_controller

        stance = make_controller("reactive", robot, settings.gait).stance()
        session.place(stance)
        rows, _ = session.advance(np.repeat(stance.q.reshape(1, 24), 3, axis=0), 0)
        seen = session.observe(7)
    expected = observation(session.scene, rows[-1 - late], 7, settings.gait.rate)
    np.testing.assert_array_equal(seen.q, expected.q)
    np.testing.assert_array_equal(seen.foot_force, expected.foot_force)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "hexgait", *args], capture_output=True, text=True, timeout=300)


def test_walk_reports_the_reflexes_and_refuses_sensing_for_the_fixed_gait():
    result = _cli("walk", "--controller", "reactive", "--reactive-disable", "stability", "--duration", "1", "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert isinstance(summary["reflex_early_touchdown"], int) and "reflex_liftoff_delayed" in summary
    fixed = _cli("walk", "--sensor-delay", "0.02", "--duration", "1")
    assert fixed.returncode == 2 and fixed.stderr.startswith("error: sensing ideal, sensor delay 0.02 s")
    blind = _cli("walk", "--sensing", "joints", "--duration", "1")
    assert blind.returncode == 2 and blind.stderr.startswith("error: sensing joints, sensor delay 0 s")
    bad = _cli("walk", "--controller", "reactive", "--reactive-disable", "elevate", "--duration", "1")
    assert bad.returncode == 2 and "reactive piece 'elevate' does not exist" in bad.stderr
    odd = _cli("walk", "--controller", "reactive", "--sensor-delay", "0.0201", "--duration", "1")
    assert odd.returncode == 2 and "must be a whole number of steps" in odd.stderr


def test_a_sweep_of_reactive_walks_runs_them_one_by_one_and_stores_their_reflexes(tmp_path):
    fast = {"controller": "reactive", "servo": "mx106", "duration": 0.5, "settle_time": 0.2}
    points = make_points([{**fast, "gait": gait} for gait in ("wave", "tripod")])
    with ResultsStore(tmp_path / "r.sqlite") as store:
        summary = run_sweep(points, store, Execution(workers=2, progress=False))
        rows = store.rows()
    assert summary.failed == 0 and len(rows) == 2
    assert all(isinstance(row["reflex_elevator"], int) for row in rows)
