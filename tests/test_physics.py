"""Physical sanity of the simulated walk: the checks a legged-robotics engineer would make first."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexgait.gait import GaitParameters, named_pattern
from hexgait.physics.simulation import DivergenceError, _check_divergence
from hexgait.settings import WalkSettings
from hexgait.terrain import parse_terrain
from hexgait.walk import simulate_walk


def _walk(robot, gait=None, **settings):
    return simulate_walk(robot, WalkSettings(gait=gait or GaitParameters(), **settings))


@pytest.fixture(scope="module")
def paper_walk(robot):
    """The paper's default: wave gait, 10 mm/s, one 6 s cycle, flat ground, μ = 1."""
    return _walk(robot)


def test_one_wave_cycle_at_10_mm_per_s_covers_60_mm_without_falling(paper_walk):
    m = paper_walk.metrics
    assert m.distance_m == pytest.approx(0.060, rel=0.15)
    assert not m.fell and not m.slipped
    assert m.lateral_deviation_m < 0.01
    assert m.min_stability_margin_m > 0.0
    assert m.commanded_distance_m == pytest.approx(0.060)
    assert m.progress == pytest.approx(m.distance_m / 0.060)
    assert m.roll_range_deg < 2.0 and m.pitch_range_deg < 2.0  # a wave gait keeps the body level


def test_standing_on_the_spot_has_no_progress_to_measure(robot):
    turning = _walk(robot, GaitParameters(velocity=(0.0, 0.0), yaw_rate=0.05)).metrics
    assert turning.commanded_distance_m == 0.0 and turning.progress is None
    assert abs(turning.heading_error_deg) < 0.5 * abs(turning.heading_change_deg)


@given(st.floats(-1.2, 1.2), st.floats(-1.2, 1.2), st.floats(-3.1, 3.1), st.floats(0.0, 0.6))
@settings(deadline=None)
def test_roll_and_pitch_are_measured_from_the_terrain_whatever_the_heading(roll, pitch, yaw, slope):
    from scipy.spatial.transform import Rotation

    from hexgait.metrics import _attitude

    ground = Rotation.from_euler("y", -slope)  # up the slope along +x, as the terrain's normal
    body = ground * Rotation.from_euler("ZYX", [yaw, pitch, roll])
    normal = ground.apply([0.0, 0.0, 1.0])
    measured_roll, measured_pitch = _attitude(body.as_quat(scalar_first=True)[None], normal)
    assert measured_roll[0] == pytest.approx(roll, abs=1e-9)
    assert measured_pitch[0] == pytest.approx(pitch, abs=1e-9)


def test_standing_still_costs_no_mechanical_work_beyond_noise(robot, paper_walk):
    standing = _walk(robot, GaitParameters(velocity=(0.0, 0.0), step_height=0.0)).metrics
    assert standing.energy_j < 0.02 * paper_walk.metrics.energy_j
    assert abs(standing.distance_m) < 1e-3
    # Holding the body up still costs electrical power: copper losses of the holding torques.
    assert standing.electrical_energy_j > 0.0


def test_power_rises_with_step_height(robot):
    powers = [_walk(robot, GaitParameters(step_height=s)).metrics.sum_rms_power_w for s in (0.025, 0.1)]
    assert powers[1] > powers[0]


def test_the_feet_carry_the_weight(paper_walk, robot):
    total = paper_walk.recording.foot_force.sum(axis=1)
    assert np.median(total) == pytest.approx(robot.mass * 9.81, rel=0.05)


def test_a_60_degree_slope_at_mu_1_cannot_be_climbed(robot):
    m = _walk(robot, terrain=parse_terrain("slope:60"), friction=1.0).metrics
    assert m.slipped or m.fell
    assert m.distance_m < 0.0  # it goes down, not up


def test_friction_decides_a_moderate_slope(robot):
    """tan 25° = 0.47: μ = 1 holds, μ = 0.3 cannot."""
    terrain = parse_terrain("slope:25")
    grippy = _walk(robot, terrain=terrain, friction=1.0).metrics
    slick = _walk(robot, terrain=terrain, friction=0.3).metrics
    assert not grippy.slipped and grippy.distance_m > 0.04
    assert slick.slipped or slick.fell
    assert slick.distance_m < 0.0


def test_same_inputs_give_identical_results(robot):
    settings = WalkSettings(gait=GaitParameters(pattern=named_pattern("tripod")), terrain=parse_terrain("rough:0.03:5"))
    a, b = simulate_walk(robot, settings), simulate_walk(robot, settings)
    assert a.metrics == b.metrics  # wall-clock time is not a metric: no filtering needed
    np.testing.assert_array_equal(a.recording.qpos, b.recording.qpos)


def test_both_servo_models_walk(robot):
    m = _walk(robot, servo="mx106").metrics
    assert not m.fell
    assert m.distance_m > 0.03
    assert m.peak_torque_nm <= robot.servo.torque_limit + 1e-9


def test_divergence_is_an_error_not_numbers(robot, paper_walk):
    scene = paper_walk.scene
    import mujoco

    data = mujoco.MjData(scene.model)
    states = np.zeros((10, mujoco.mj_stateSize(scene.model, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    states[7, 3] = np.nan
    with pytest.raises(DivergenceError, match="simulation diverged near t = "):
        _check_divergence(scene.model, data, states, first_tick=0, steps=10, rate=20.0)


def test_unreachable_parameters_are_refused_before_simulating(robot):
    from hexgait.errors import UnreachableError

    with pytest.raises(UnreachableError, match="out of reach"):
        _walk(robot, GaitParameters(body_height=0.4))


NEW_TERRAINS = ["rocks:0.05:0.3", "blocks:0.05:0.2", "curb:0.1", "stairs:0.06:0.25"]


@pytest.fixture(scope="module")
def stands(robot):
    """The robot standing still (no steps) for a cycle on each new terrain kind."""
    still = GaitParameters(velocity=(0.0, 0.0), step_height=0.0)
    return {text: _walk(robot, still, terrain=parse_terrain(text)) for text in NEW_TERRAINS}


@pytest.mark.parametrize("text", NEW_TERRAINS)
def test_the_robot_settles_standing_on_each_new_terrain(stands, robot, text):
    walk = stands[text]
    m, recording = walk.metrics, walk.recording
    assert not m.fell
    assert np.median(recording.foot_force.sum(axis=1)) == pytest.approx(robot.mass * 9.81, rel=0.05)
    assert abs(recording.body_pos[-1, 2] - recording.body_pos[0, 2]) < 0.005  # neither sinks nor jumps


def test_feet_on_blocks_stand_on_their_tops(stands, robot):
    walk = stands["blocks:0.05:0.2"]
    recording, terrain = walk.recording, walk.scene.terrain
    tips, force = recording.foot_pos[-1], recording.foot_force[-1]
    loaded = force > 0.03 * robot.mass * 9.81
    ground = terrain.height_at(tips[:, 0], tips[:, 1])
    assert loaded.sum() >= 3 and np.all(ground[loaded] > 0.0)
    np.testing.assert_allclose(tips[loaded, 2], ground[loaded], atol=0.002)  # on the top, not down on the floor
    # The feet's contact sensors see the blocks as ground: their normal force is the touch sensors'.
    np.testing.assert_allclose(recording.foot_contact_force[-1, loaded, 0], force[loaded], rtol=0.05)
    # The body (its frame is its underside) stays clear above the blocks under it, held up by the feet.
    half = max(robot.body.length, robot.body.width) / 2
    under = terrain.highest_box_near(recording.body_pos[:, 0], recording.body_pos[:, 1], half)
    assert np.all(recording.body_pos[:, 2] - under > 0.02)


def test_the_body_on_a_box_touches_the_ground(robot):
    import mujoco

    from hexgait.physics.model import build_scene

    scene = build_scene(robot, parse_terrain("curb:0.1:0.4"))
    data = mujoco.MjData(scene.model)
    data.qpos[:3] = [0.8, 0.0, 0.099]  # the body's underside 1 mm into the curb's top
    mujoco.mj_forward(scene.model, data)
    assert scene.sensor(data.sensordata, "body_ground_contacts")[0] > 0
    data.qpos[2] = 0.2
    mujoco.mj_forward(scene.model, data)
    assert scene.sensor(data.sensordata, "body_ground_contacts")[0] == 0
