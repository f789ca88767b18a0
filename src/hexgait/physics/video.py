"""Rendering a walk to MP4 off-screen, with a camera that follows the robot.

MuJoCo renders through EGL or OSMesa when there is no display (``MUJOCO_GL``; hexgait picks ``egl`` by default
on a Linux machine without a display). On Debian, ``libegl1`` with ``libgl1-mesa-dri`` or ``libosmesa6`` provide a
software GL.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from hexgait.errors import HexgaitError
from hexgait.physics.model import TORSO, Scene
from hexgait.recording import Recording

_GL_HELP = (
    "install a GL for off-screen rendering: on Debian/Ubuntu 'apt-get install libegl1 libgl1-mesa-dri' "
    "(MUJOCO_GL=egl) or 'apt-get install libosmesa6' (MUJOCO_GL=osmesa)"
)


def check_offscreen_gl() -> None:
    """Fail now, with what to install, if MuJoCo cannot open an off-screen GL context."""
    from hexgait.physics import GL_MISSING

    if GL_MISSING is not None:
        raise HexgaitError(f"cannot render: {GL_MISSING}; {_GL_HELP}")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            context = mujoco.GLContext(64, 64)
            context.make_current()
            context.free()
    except Exception as exc:  # MuJoCo raises plain exceptions for a missing GL
        backend = os.environ.get("MUJOCO_GL", "glfw")
        raise HexgaitError(f"cannot render with MUJOCO_GL={backend} ({exc}); {_GL_HELP}") from None


def render_video(
    scene: Scene,
    recording: Recording,
    path: Path,
    fps: int = 30,
    size: tuple[int, int] = (640, 480),
    progress: Callable[[float], None] | None = None,
) -> int:
    """Write a recording's qpos as an MP4 at ``fps`` frames per second in ``scene``; returns the frame count."""
    import imageio.v2 as imageio  # only when a video is asked for

    if recording.qpos is None:
        raise HexgaitError(f"a {recording.source} recording has no body pose (qpos) to render")
    model = scene.model
    data = mujoco.MjData(model)
    width, height = size
    try:
        with warnings.catch_warnings():  # GLFW warns before MuJoCo raises; the error below says it all
            warnings.simplefilter("ignore")
            renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # MuJoCo raises plain exceptions for a missing GL
        backend = os.environ.get("MUJOCO_GL", "glfw")
        raise HexgaitError(f"cannot render with MUJOCO_GL={backend} ({exc}); {_GL_HELP}") from None
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = model.body(TORSO).id
    camera.distance, camera.elevation, camera.azimuth = 1.4, -22.0, 135.0
    qpos = recording.qpos
    frames = recording.frame_rows(fps)  # the video lasts what the walk did
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        writer: Any = imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=8)
        with writer:
            for count, index in enumerate(frames, start=1):
                data.qpos[:] = qpos[index]
                mujoco.mj_forward(model, data)
                renderer.update_scene(data, camera=camera)
                writer.append_data(np.asarray(renderer.render()))
                if progress is not None and (count % 30 == 0 or count == len(frames)):
                    progress(count / len(frames))
    finally:
        renderer.close()
    return len(frames)
