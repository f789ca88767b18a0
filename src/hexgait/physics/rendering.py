"""Frames of the robot, one at a time, as a training environment's ``render`` shows them: a colour or depth image
off-screen (EGL or OSMesa, see :mod:`hexgait.physics.video`), or MuJoCo's viewer on a display.

Both draw a pose (``qpos``) in a private ``MjData``, never the simulation's own: rendering cannot change the physics.
The camera follows the robot's body.
"""

from __future__ import annotations

import threading
import time
import warnings

import mujoco
import mujoco.viewer
import numpy as np

from hexgait.errors import HexgaitError
from hexgait.physics.model import TORSO, Scene
from hexgait.physics.video import check_offscreen_gl

_CLOSE_TIMEOUT = 5.0  # s to wait for the viewer's window to close
_CAMERA = {"distance": 1.4, "elevation": -22.0, "azimuth": 135.0}  # m, °, °: the whole robot and the ground ahead


def _follow(camera: mujoco.MjvCamera, model: mujoco.MjModel) -> None:
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = model.body(TORSO).id
    camera.distance, camera.elevation, camera.azimuth = _CAMERA["distance"], _CAMERA["elevation"], _CAMERA["azimuth"]


class FrameRenderer:
    """Off-screen frames of the scene, ``width`` × ``height`` pixels (at most the scene's off-screen buffer, 1280 ×
    720): colour (height, width, 3) uint8, or with ``depth`` the distance from the camera (height, width) float32 m."""

    def __init__(self, scene: Scene, width: int, height: int, depth: bool = False) -> None:
        check_offscreen_gl()
        self.scene = scene
        self._data = mujoco.MjData(scene.model)
        try:
            self._renderer = mujoco.Renderer(scene.model, height=height, width=width)
        except ValueError as exc:  # a frame larger than the off-screen buffer
            raise HexgaitError(f"frame of {width} × {height} pixels: {exc}") from None
        if depth:
            self._renderer.enable_depth_rendering()
        self._camera = mujoco.MjvCamera()
        _follow(self._camera, scene.model)

    def render(self, qpos: np.ndarray) -> np.ndarray:
        """The frame of the pose ``qpos`` (nq,)."""
        self._data.qpos[:] = qpos
        mujoco.mj_forward(self.scene.model, self._data)
        self._renderer.update_scene(self._data, camera=self._camera)
        return np.asarray(self._renderer.render()).copy()

    def close(self) -> None:
        self._renderer.close()


class LiveViewer:
    """MuJoCo's interactive viewer showing poses at most ``fps`` a second (it waits out the rest of each frame's
    time, so that a walk plays in real time); it needs a display."""

    def __init__(self, scene: Scene, fps: float) -> None:
        self.scene, self.period = scene, 1.0 / fps
        self._data = mujoco.MjData(scene.model)
        before = set(threading.enumerate())
        try:
            with warnings.catch_warnings():  # GLFW warns before it fails; the error below says it all
                warnings.simplefilter("ignore")
                self._viewer = mujoco.viewer.launch_passive(scene.model, self._data)
        except Exception as exc:  # no display, or no GLFW
            raise HexgaitError(f"cannot open MuJoCo's viewer ({exc}); it needs a display") from None
        # The viewer's own thread: closing waits for it, or GLFW's exit handler can race its teardown (a crash).
        self._threads = [thread for thread in threading.enumerate() if thread not in before]
        with self._viewer.lock():
            _follow(self._viewer.cam, scene.model)
        self._shown = time.perf_counter()

    def show(self, qpos: np.ndarray) -> None:
        """Show the pose ``qpos`` (nq,), once the previous pose has been on screen for a frame's time."""
        self._data.qpos[:] = qpos
        mujoco.mj_forward(self.scene.model, self._data)
        time.sleep(max(0.0, self._shown + self.period - time.perf_counter()))
        self._viewer.sync()
        self._shown = time.perf_counter()

    def close(self) -> None:
        self._viewer.close()
        for thread in self._threads:
            thread.join(timeout=_CLOSE_TIMEOUT)
