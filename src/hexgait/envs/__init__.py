"""Training environments: the hexapod as a Gymnasium environment (``pip install 'hexgait[rl]'``).

Importing this package registers ``hexgait/Hexapod-v0`` (:mod:`hexgait.envs.hexapod` documents it). Gymnasium ≥ 1.0
loads no plugins, so a program that has not imported hexgait names the module in the id and Gymnasium imports it::

    env = gymnasium.make("hexgait.envs:hexgait/Hexapod-v0", terrain="rough:0.05:{seed}")
"""

from gymnasium.envs.registration import register

ENV_ID = "hexgait/Hexapod-v0"
MAX_EPISODE_STEPS = 400  # control ticks: 20 s at the default 20 Hz

register(
    id=ENV_ID,
    entry_point="hexgait.envs.hexapod:HexapodEnv",
    max_episode_steps=MAX_EPISODE_STEPS,
    nondeterministic=False,
)

__all__ = ["ENV_ID", "MAX_EPISODE_STEPS"]
