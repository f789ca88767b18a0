"""The Gymnasium environment: Gymnasium's own checker, determinism for a seed, the vector env, rewards that are the
metrics, and a zero residual that walks `hexgait walk`'s walk."""

import functools
import shutil
import subprocess
import sys
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from hexgait.envs import ENV_ID  # noqa: E402
from hexgait.errors import HexgaitError  # noqa: E402
from hexgait.metrics import compute_metrics  # noqa: E402
from hexgait.scenario import walk_settings  # noqa: E402
from hexgait.walk import simulate_walk  # noqa: E402

QUICK = {"settle_time": 0.25}  # a shorter settling keeps the tests fast; the physics is the same


def _make(**kwargs):
    return gymnasium.make(ENV_ID, walk=kwargs.pop("walk", QUICK), **kwargs)


def _rollout(env, seed, steps, actions_seed=0):
    """Observations, rewards and terminations of ``steps`` random actions after ``reset(seed=seed)``."""
    obs, info = env.reset(seed=seed)
    env.action_space.seed(actions_seed)
    observations, rewards, ends = [obs], [], []
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        observations.append(obs)
        rewards.append(reward)
        ends.append((terminated, truncated))
    return np.stack(observations), np.array(rewards), ends, info


@pytest.mark.parametrize("action_mode", ["residual", "joints"])
def test_gymnasium_s_checker_passes(action_mode):
    env = _make(terrain="rough:0.05:{seed}", action_mode=action_mode)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)  # the render modes: below, without a display for human
    # By design, as Gymnasium's own MuJoCo environments: sensors have no bounds, and joint targets are in rad.
    expected = ("observation space minimum value is -infinity", "observation space maximum value is infinity")
    if action_mode == "joints":
        expected += ("symmetric and normalized space",)
    assert [str(w.message) for w in caught if not any(e in str(w.message) for e in expected)] == []
    env.close()


def test_the_spaces_and_the_observation_follow_the_tables():
    env = _make(terrain="flat")
    obs, info = env.reset(seed=0)
    raw = env.unwrapped
    assert env.observation_space.shape == (117,) == obs.shape
    assert sum(raw.observation_structure.values()) == 117
    assert env.action_space.shape == (24,) and env.action_space.low.min() == -1.0
    assert env.metadata["render_fps"] == 20.0  # the control rate: one frame a step
    assert np.linalg.norm(obs[78:82]) == pytest.approx(1.0)  # the body's quaternion
    assert obs[72:78].sum() == pytest.approx(raw.robot.mass * 9.81, rel=0.1)  # the feet carry the weight
    assert set(obs[109:115]) <= {0.0, 1.0}  # planned contacts
    assert obs[115:117].tolist() == [0.0, 1.0]  # the gait clock at tick 0
    assert info["terrain"] == "flat" and info["tick"] == 0
    env.close()


def test_the_same_seed_gives_the_same_episode_bit_for_bit():
    runs = []
    for _ in range(2):
        env = _make(terrain="rough:0.05:{seed}")
        runs.append(_rollout(env, seed=7, steps=15))
        env.close()
    (obs_a, rew_a, end_a, info_a), (obs_b, rew_b, end_b, info_b) = runs
    assert np.array_equal(obs_a, obs_b) and np.array_equal(rew_a, rew_b) and end_a == end_b
    assert info_a["terrain"] == info_b["terrain"]


def test_the_seed_draws_the_terrain_and_the_start_pose():
    env = _make(terrain="rough:0.05:{seed}")
    _, info_first = env.reset(seed=1)
    _, info_second = env.reset(seed=2)
    assert info_first["terrain"] != info_second["terrain"]
    _, info_chosen = env.reset(seed=1, options={"terrain_seed": 5})
    assert info_chosen["terrain"] == "rough:0.05:5"
    fixed = _make(terrain="rough:0.05:3")
    a, info_a = fixed.reset(seed=1)
    b, info_b = fixed.reset(seed=2)
    assert info_a["terrain"] == info_b["terrain"] == "rough:0.05:3"
    assert not np.array_equal(a[:24], b[:24])  # the start pose's perturbation differs
    still = _make(terrain="rough:0.05:3", reset_noise_scale=0.0)
    assert np.array_equal(still.reset(seed=1)[0], still.reset(seed=2)[0])  # nothing else is random
    for e in (env, fixed, still):
        e.close()


def test_a_zero_residual_walks_hexgait_walk_s_walk_bit_for_bit_and_the_rewards_are_its_metrics(robot):
    env = gymnasium.make(ENV_ID, terrain="rough:0.05:3", reset_noise_scale=0.0, record=True)
    raw = env.unwrapped
    env.reset(seed=0)
    ticks = raw.settings.gait.ticks_per_cycle
    infos, total = [], 0.0
    for _ in range(ticks):
        _, reward, terminated, truncated, info = env.step(np.zeros(24, np.float32))
        assert not (terminated or truncated)
        infos.append(info)
        total += reward
    walk = simulate_walk(robot, walk_settings({"terrain": "rough:0.05:3", "servo": "mx106"}))
    episode = raw.episode_recording()
    assert np.array_equal(episode.qpos, walk.recording.qpos)
    metrics = compute_metrics(episode, robot, raw.settings.gait)
    progress = sum(i["progress_m"] for i in infos)
    energy = sum(i["energy_j"] for i in infos)
    assert progress == pytest.approx(metrics.distance_m, abs=1e-6)  # from the end of settling vs its first step
    assert energy == pytest.approx(metrics.energy_j, rel=1e-12)
    assert total == pytest.approx(100.0 * progress - 0.1 * energy, rel=1e-9)
    env.close()


def test_a_fall_terminates_the_episode_as_the_metrics_judge_it(robot):
    env = _make(terrain="flat", action_mode="joints", record=True)
    obs, _ = env.reset(seed=0)
    q = obs[85:109].reshape(6, 4).copy()
    q[:, 1], q[:, 2], q[:, 3] = -1.5, 0.0, 0.0  # every leg straight up: the body drops onto the ground
    for _ in range(20):
        _, _, terminated, _, info = env.step(q.ravel().astype(np.float32))
        if terminated:
            break
    assert terminated and info["fell"] and info["reward_fall"] == -10.0
    raw = env.unwrapped
    assert compute_metrics(raw.episode_recording(), robot, raw.settings.gait).fell
    env.close()


def test_it_runs_under_async_vector_env_as_it_runs_alone():
    make = functools.partial(gymnasium.make, f"hexgait.envs:{ENV_ID}", terrain="rough:0.05:{seed}", walk=QUICK)
    vector = gymnasium.vector.AsyncVectorEnv([make, make])
    try:
        obs, _ = vector.reset(seed=[3, 4])
        actions = np.zeros((2, 24), np.float32)
        for _ in range(5):
            obs, rewards, *_ = vector.step(actions)
    finally:
        vector.close()
    for k, seed in enumerate((3, 4)):
        alone = make()
        alone.reset(seed=seed)
        for _ in range(5):
            expected, reward, *_ = alone.step(actions[k])
        assert np.array_equal(obs[k], expected) and rewards[k] == reward
        alone.close()


def test_the_module_in_the_id_registers_it_without_importing_hexgait_first():
    code = "import gymnasium; e = gymnasium.make('hexgait.envs:hexgait/Hexapod-v0'); print(e.spec.max_episode_steps)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "400"


@pytest.fixture(scope="module")
def offscreen_gl():
    from hexgait.physics.video import check_offscreen_gl

    try:
        check_offscreen_gl()
    except HexgaitError as exc:
        pytest.skip(str(exc))


@pytest.mark.usefixtures("offscreen_gl")
def test_rgb_and_depth_frames_follow_the_robot_without_changing_the_physics():
    rendered = _make(terrain="flat", render_mode="rgb_array", width=160, height=120)
    depth = _make(terrain="flat", render_mode="depth_array", width=160, height=120)
    plain = _make(terrain="flat")
    for env in (rendered, depth, plain):
        env.reset(seed=0)
    frames, depths = [], []
    for _ in range(3):
        action = np.full(24, 0.5, np.float32)
        obs_rendered = rendered.step(action)[0]
        obs_depth = depth.step(action)[0]
        obs_plain = plain.step(action)[0]
        frames.append(rendered.render())
        depths.append(depth.render())
        assert np.array_equal(obs_rendered, obs_plain) and np.array_equal(obs_depth, obs_plain)
    assert frames[0].shape == (120, 160, 3) and frames[0].dtype == np.uint8 and frames[0].std() > 5
    assert depths[0].shape == (120, 160) and depths[0].dtype == np.float32
    assert np.isfinite(depths[0]).all() and 0.1 < float(np.median(depths[0])) < 10.0  # metres from the camera
    for env in (rendered, depth, plain):
        env.close()


def test_human_rendering_without_a_display_says_so_in_one_line(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(HexgaitError, match="needs a display") as caught:
        _make(render_mode="human")
    assert "\n" not in str(caught.value)


@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="needs Xvfb (apt-get install xvfb) for a display")
def test_human_rendering_shows_the_walk_in_mujoco_s_viewer_on_a_display():
    code = (
        "import gymnasium, numpy as np, hexgait.envs\n"
        f"env = gymnasium.make({ENV_ID!r}, render_mode='human', walk={QUICK!r})\n"
        "env.reset(seed=0)\n"
        "for _ in range(3): env.step(np.zeros(24, np.float32))\n"
        "env.close(); print('shown')"
    )
    result = subprocess.run(["xvfb-run", "-a", sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "shown"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"action_mode": "torques"}, "available: residual, joints"),
        ({"controller": "psychic"}, "choose from fixed"),
        ({"terrain": "lava"}, "is not valid; use flat"),
        ({"walk": {"terrain": "flat"}}, "give them as the environment's own arguments"),
        ({"walk": {"cycles": 2}}, "max_episode_steps"),
        ({"walk": {"sensing": "joints"}}, "the observation holds the IMU's orientation"),
        ({"residual_bound": 0.0}, "must be > 0"),
        ({"render_mode": "ascii"}, "available: human, rgb_array, depth_array"),
    ],
)
@pytest.mark.filterwarnings("ignore:.*not in the possible render_modes")  # Gymnasium's, before ours
def test_bad_arguments_are_refused_naming_what_is_allowed(kwargs, message):
    with pytest.raises(HexgaitError, match=message):
        gymnasium.make(ENV_ID, **kwargs)


def test_a_reset_option_that_cannot_apply_is_refused():
    env = _make()
    with pytest.raises(HexgaitError, match="the options are terrain_seed"):
        env.reset(options={"terrain": "flat"})
    with pytest.raises(HexgaitError, match=r"has no \{seed\} to set"):
        env.reset(options={"terrain_seed": 3})
