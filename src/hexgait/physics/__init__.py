"""The physics: the robot on its terrain in MuJoCo, driven by a controller. The only package that imports MuJoCo.

:mod:`~hexgait.physics.model` builds the scene from the robot description with ``MjSpec`` (servo laws as native
``dcmotor`` actuators, the terrain as a plane or a heightfield); :mod:`~hexgait.physics.simulation` runs a walk and
returns its recording; :mod:`~hexgait.physics.realtime` runs the robot against the host clock, for the bus
emulator; :mod:`~hexgait.physics.video` renders a recording.
"""

import ctypes.util
import os
import sys

# MuJoCo chooses its GL backend when it is first imported, and it is imported only in this package; without a
# display GLFW cannot open a context, so off-screen rendering (videos) goes through EGL unless the user chose.
if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

_GL_LIBRARIES = {"egl": "EGL", "osmesa": "OSMesa"}
GL_MISSING: str | None = None
"""Why off-screen rendering cannot work here (None when it may). MuJoCo fails to import at all when ``MUJOCO_GL``
names a GL whose library is not installed; the physics needs no GL, so rendering is disabled for the import and a
video asked for says what to install."""

_backend = os.environ.get("MUJOCO_GL", "").strip().lower()
if _backend in _GL_LIBRARIES and ctypes.util.find_library(_GL_LIBRARIES[_backend]) is None:
    GL_MISSING = f"MUJOCO_GL={_backend} but lib{_GL_LIBRARIES[_backend]} is not installed"
    os.environ["MUJOCO_GL"] = "disable"
