"""A walk shown in the viewer while it is simulated (``hexgait walk --serve``).

The simulation reports only the fraction done (``progress``), and runs an open-loop gait a whole cycle per MuJoCo
``rollout`` call. So, for the duration of the walk, :class:`LiveWalk` wraps
:meth:`~hexgait.physics.simulation.PhysicsSession.advance`: each call runs as pieces of :data:`PIECE_TICKS`
control ticks, and each piece's sensors and qpos become frames on the viewer as soon as they exist. The pieces
change nothing: the session hands MuJoCo's state and solver warm start from one call to the next, as the
closed-loop walk does a tick at a time, so the walk is bit for bit the one without the viewer
(tests/test_viewer.py checks it). A hook in the simulation (``simulate(..., on_chunk=…)``) would replace this.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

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

Piece = Callable[[PhysicsSession, int, np.ndarray, np.ndarray, np.ndarray], None]


@contextmanager
def pieces_of_advance(show: Piece, ticks: int = PIECE_TICKS) -> Iterator[None]:
    """While in the context, every :meth:`PhysicsSession.advance` runs ``ticks`` control ticks at a time and
    calls ``show(session, first_tick, targets, sensordata, qpos)`` after each piece."""
    original = PhysicsSession.advance

    def advance(session: PhysicsSession, targets: np.ndarray, first_tick: int) -> tuple[np.ndarray, np.ndarray]:
        sensors, qpos = [], []
        for start in range(0, len(targets), ticks):
            piece = targets[start : start + ticks]
            piece_sensors, piece_qpos = original(session, piece, first_tick + start)
            show(session, first_tick + start, piece, piece_sensors, piece_qpos)
            sensors.append(piece_sensors)
            qpos.append(piece_qpos)
        return np.concatenate(sensors), np.concatenate(qpos)

    PhysicsSession.advance = advance  # type: ignore[method-assign,assignment]
    try:
        yield
    finally:
        PhysicsSession.advance = original  # type: ignore[method-assign]


class LiveWalk:
    """Feeds a walk's frames to a :class:`ViewerServer` as the physics computes them; use it as a context manager
    around the simulation. Times count from the start of the gait: the settling is shown at negative times."""

    def __init__(self, server: ViewerServer, robot: RobotDescription, settings: WalkSettings) -> None:
        self._server = server
        self._mass = robot.mass
        self._geometry = LegGeometry.from_robot(robot)
        self._settings = settings
        self._pieces: list[Frames] = []
        walked = (settings.warmup_ticks + settings.walk_ticks) / settings.gait.rate  # s of gait
        self._margin = MARGIN + float(np.hypot(*settings.gait.velocity)) * walked  # the ground for the whole walk
        self._context = pieces_of_advance(self._show)

    def __enter__(self) -> LiveWalk:
        self._context.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self._context.__exit__(None, None, None)

    def _show(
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
