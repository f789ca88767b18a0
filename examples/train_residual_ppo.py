"""Learn a residual to the fixed gait on rough ground with Stable-Baselines3's PPO, and plot its learning curve.

The policy sees the sensors, the fixed gait's targets and its clock, and adds offsets of at most 0.1 rad to the
targets. Every episode walks a new rough patch (``rough:0.05:{seed}``: altitudes up to 5 cm) with the real servo's
model. After a few minutes of training, the policy and the bare fixed gait (a zero residual) walk the same held-out
patches. Needs ``pip install 'hexgait[rl]'``; not part of the test suite.

    python examples/train_residual_ppo.py [--minutes 6] [--envs 2] [--out out]

Writes ``OUT/ppo_residual_learning_curve.png`` (episode return against environment steps) and prints its numbers.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize

from hexgait.envs import ENV_ID

ENV = {"terrain": "rough:0.05:{seed}", "action_mode": "residual"}
HELD_OUT = (1001, 1002, 1003)  # terrain seeds of the final comparison


class Budget(BaseCallback):
    """Stops training after ``seconds`` of wall time; keeps every finished episode's (steps so far, return)."""

    def __init__(self, seconds: float) -> None:
        super().__init__()
        self.seconds, self.episodes = seconds, []
        self._started = time.perf_counter()

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            if "episode" in info:
                self.episodes.append((self.num_timesteps, info["episode"]["r"]))
        return time.perf_counter() - self._started < self.seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=6.0, help="wall time of training (default 6)")
    parser.add_argument("--envs", type=int, default=2, help="environments in parallel processes (default 2)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("out"))
    args = parser.parse_args()
    torch.set_num_threads(1)  # a small network: the physics, not the learner, should have the cores

    venv = make_vec_env(ENV_ID, n_envs=args.envs, seed=args.seed, env_kwargs=ENV, vec_env_cls=SubprocVecEnv)
    venv = VecNormalize(venv, gamma=0.99)
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=512,
        batch_size=256,
        learning_rate=3e-4,
        policy_kwargs={"log_std_init": -1.0, "net_arch": [128, 128]},  # start near the fixed gait
        seed=args.seed,
        verbose=0,
    )
    budget = Budget(args.minutes * 60.0)
    started = time.perf_counter()
    model.learn(total_timesteps=10**8, callback=budget)
    trained = time.perf_counter() - started
    venv.training = False
    print(f"trained {model.num_timesteps} steps ({len(budget.episodes)} episodes) in {trained / 60:.1f} min")
    if not budget.episodes:
        raise SystemExit("error: no episode finished in the time given: raise --minutes")

    def residual(obs: np.ndarray) -> np.ndarray:
        return model.predict(venv.normalize_obs(obs), deterministic=True)[0]

    learned = [_evaluate(residual, s) for s in HELD_OUT]
    fixed = [_evaluate(lambda obs: np.zeros(24, np.float32), s) for s in HELD_OUT]
    _report(budget.episodes, learned, fixed, args.out / "ppo_residual_learning_curve.png")
    venv.close()


def _evaluate(policy: Callable[[np.ndarray], np.ndarray], terrain_seed: int) -> dict[str, float]:
    """One episode on the patch ``terrain_seed``: its return and the metrics behind it."""
    env = gymnasium.make(ENV_ID, **ENV)
    obs, _ = env.reset(seed=terrain_seed, options={"terrain_seed": terrain_seed})
    sums = {"return": 0.0, "distance_m": 0.0, "energy_j": 0.0, "fell": 0.0}
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        for key, value in (("return", reward), ("distance_m", info["progress_m"]), ("energy_j", info["energy_j"])):
            sums[key] += float(value)
        sums["fell"] += float(info["fell"])
        done = terminated or truncated
    env.close()
    return sums


Runs = list[dict[str, float]]


def _report(episodes: list[tuple[int, float]], learned: Runs, fixed: Runs, png: Path) -> None:
    steps, returns = (np.array(x) for x in zip(*episodes, strict=True))
    bins = np.array_split(np.arange(len(returns)), min(10, len(returns)))
    print("learning curve (training episodes, each on a new patch): steps → mean return")
    for b in bins:
        print(f"  {int(steps[b[-1]]):7d}  {returns[b].mean():7.2f}  (episodes {b[0] + 1}–{b[-1] + 1})")
    for name, runs in (("fixed gait", fixed), ("fixed + PPO residual", learned)):
        mean = {k: float(np.mean([r[k] for r in runs])) for k in runs[0]}
        print(
            f"{name:>21} on the held-out patches: return {mean['return']:6.2f}, "
            f"distance {mean['distance_m'] * 1000:5.1f} mm, energy {mean['energy_j']:5.1f} J, "
            f"falls {mean['fell'] * len(runs):.0f}/{len(runs)}"
        )
    png.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(steps, returns, ".", alpha=0.35, label="training episode")
    ax.plot([steps[b[-1]] for b in bins], [returns[b].mean() for b in bins], "-o", label="mean of each tenth")
    ax.axhline(np.mean([r["return"] for r in fixed]), color="grey", ls="--", label="fixed gait, held-out patches")
    ax.axhline(np.mean([r["return"] for r in learned]), color="C2", ls="--", label="learned residual, held-out")
    ax.set_xlabel("environment steps (control ticks)")
    ax.set_ylabel("episode return")
    ax.set_title("PPO residual on rough:0.05 (mx106 servos, 20 s episodes)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
