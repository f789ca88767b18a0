"""Replaying a recording in MuJoCo's interactive viewer (needs a display)."""

from __future__ import annotations

import time

import mujoco
import mujoco.viewer

from hexgait.errors import HexgaitError
from hexgait.physics.model import Scene
from hexgait.recording import Recording

FPS = 60


def view(scene: Scene, recording: Recording) -> None:
    """Play the recording's qpos in real time in MuJoCo's viewer until it ends or the window closes."""
    if recording.qpos is None:
        raise HexgaitError(f"a {recording.source} recording has no body pose (qpos) to show")
    model, data = scene.model, mujoco.MjData(scene.model)
    try:
        with mujoco.viewer.launch_passive(model, data) as viewer:
            for qpos in recording.qpos[:: max(1, round(1 / (FPS * recording.dt)))]:
                if not viewer.is_running():
                    break
                data.qpos[:] = qpos
                mujoco.mj_forward(model, data)
                viewer.sync()
                time.sleep(1 / FPS)
    except Exception as exc:  # no display, or no GLFW
        raise HexgaitError(f"cannot open MuJoCo's viewer ({exc}); it needs a display") from None
