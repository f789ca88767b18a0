"""The physics: the robot on its terrain in MuJoCo, driven by a controller. The only package that imports MuJoCo.

:mod:`~hexgait.physics.model` builds the scene from the robot description with ``MjSpec`` (servo laws as native
``dcmotor`` actuators, the terrain as a plane or a heightfield); :mod:`~hexgait.physics.simulation` runs a walk and
returns its recording; :mod:`~hexgait.physics.video` renders one.
"""

import os
import sys

# MuJoCo chooses its GL backend when it is first imported, and it is imported only in this package; without a
# display GLFW cannot open a context, so off-screen rendering (videos) goes through EGL unless the user chose.
if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")
