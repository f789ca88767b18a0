"""A walk shown in the viewer while it is simulated (``hexgait walk --serve``): the simulation hands each rollout's
data to :meth:`LiveWalk.on_chunk` (its ``on_chunk`` hook), rollouts of at most :data:`PIECE_TICKS` ticks, and each
piece becomes frames on the viewer as soon as it exists. Smaller rollouts change nothing of the walk (the solver's
warm start passes from one to the next): it is bit for bit the one without the viewer (tests/test_viewer.py)."""

from __future__ import annotations

import numpy as np

from hexgait.description import RobotDescription
from hexgait.kinematics import LegGeometry
from hexgait.physics.sensing import recording
from hexgait.physics.simulation import PhysicsSession
from hexgait.settings import WalkSettings
from hexgait.viewer.frames import FPS, Frames, concatenate, recording_frames
from hexgait.viewer.ground import MARGIN
from hexgait.viewer.server import ViewerServer

PIECE_TICKS = 10  # control ticks per piece shown: half a second at 20 Hz


class LiveWalk:
    """Feeds a walk's frames to a :class:`ViewerServer` as the physics computes them: pass :meth:`on_chunk` and
    :data:`PIECE_TICKS` to the simulation. Times count from the start of the gait: the settling is at negative
    times."""

    chunk_ticks = PIECE_TICKS

    def __init__(self, server: ViewerServer, robot: RobotDescription, settings: WalkSettings) -> None:
        self._server = server
        self._mass = robot.mass
        self._geometry = LegGeometry.from_robot(robot)
        self._settings = settings
        self._pieces: list[Frames] = []
        walked = (settings.warmup_ticks + settings.walk_ticks) / settings.gait.rate  # s of gait
        self._margin = MARGIN + float(np.hypot(*settings.gait.velocity)) * walked  # the ground for the whole walk

    def on_chunk(
        self, session: PhysicsSession, first_tick: int, targets: np.ndarray, sensors: np.ndarray, qpos: np.ndarray
    ) -> None:
        steps = session.steps_per_tick
        settle = self._settings.settle_ticks
        piece = recording(
            session.scene,
            self._settings.gait.rate,
            (first_tick - settle) * steps,
            sensors,
            qpos,
            np.repeat(targets, steps, axis=0),
            np.zeros((len(sensors), 6), dtype=bool),  # not shown: a simulated foot's contact is its force
        )
        self._pieces.append(recording_frames(piece, self._mass, self._geometry, self._settings.terrain, FPS))
        self._server.show(concatenate(self._pieces), live=True, margin=self._margin)
