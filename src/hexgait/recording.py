"""A walk's time series, simulated or measured on the robot, and its ``.npz`` file (documented in docs/physics.md).

One type serves both: a simulation fills every array at the physics rate; a hardware log fills what a servo bus
can measure at the control rate, under the same names, and leaves the rest ``None``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from hexgait import __version__
from hexgait.description import JOINTS, LEG_NAMES, RobotDescription, parse_robot
from hexgait.fingerprint import source_fingerprint

SOURCES = ("simulation", "hardware")
UNITS = {
    "t": "s",
    "q": "rad",
    "omega": "rad/s",
    "tau": "N·m",
    "q_target": "rad",
    "power": "W",
    "body_pos": "m",
    "body_quat": "w, x, y, z",
    "com": "m",
    "foot_force": "N",
    "foot_pos": "m",
    "foot_contact_force": "N (normal, two tangential)",
    "goal_ticks": "servo ticks",
    "t_read": "s",
    "tau_tick_end": "N·m",
    "omega_tick_end": "rad/s",
}


@dataclass(frozen=True, eq=False)
class Recording:
    """The time series of a measured window, one row per sample. Shapes: n samples.

    Attributes:
        source: ``simulation`` or ``hardware``.
        dt: time between samples, s (the physics step; the control period on hardware).
        rate: control rate, Hz.
        ground_normal: unit normal of the ground's mean surface, world frame, (3,).
        ground_extent: half the ground's size along its own x (up a slope) and y axes, (2,), m; beyond it the robot
            has left the ground model.
        t: time since the gait started (warm-up included), (n,), s.
        q_target: joint targets sent, (n, 24), rad; contact_planned: each leg in its support phase, (n, 6).
        q, omega, tau: joint angle (rad), speed (rad/s), torque (N·m), (n, 24); NaN where not measured.
        power: mechanical power τ ω of each motor, (n, 24), W.
        body_pos: body frame origin in the world, (n, 3), m; body_quat: its orientation (w, x, y, z), (n, 4).
        com: centre of mass, (n, 3), m.
        foot_force: normal force on each foot (touch sensor), (n, 6), N; foot_pos: foot tips, (n, 6, 3), m.
        foot_contact_force: each foot's ground contact force in its contact frame (normal, two tangential),
            (n, 6, 3), N.
        self_contacts, body_ground_contacts: number of robot–robot and body–ground contacts, (n,).
        qpos: MuJoCo's full qpos, (n, nq), for replay and video.
        goal_ticks: the goal positions sent to the servos, (n, 24), ticks (hardware).
        t_read: the middle of each tick's state read, between its request and its last reply, s since the gait
            started, (n,); NaN without a read (hardware; ``t`` is when the tick's goals left).
        tau_tick_end, omega_tick_end: joint torque (N·m) and speed (rad/s) at the end of each control tick, still
            under that tick's targets, (ticks, 24) (simulation). A row is sampled at the start of its physics step,
            so the row after a tick already holds the next targets' torque; the metrics integrate each step with
            the trapezoidal rule, and need these at the ticks' ends.
    """

    source: str
    dt: float
    rate: float
    t: np.ndarray
    q_target: np.ndarray
    contact_planned: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    tau: np.ndarray
    power: np.ndarray
    ground_normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    ground_extent: np.ndarray = field(default_factory=lambda: np.array([np.inf, np.inf]))
    body_pos: np.ndarray | None = None
    body_quat: np.ndarray | None = None
    com: np.ndarray | None = None
    foot_force: np.ndarray | None = None
    foot_pos: np.ndarray | None = None
    foot_contact_force: np.ndarray | None = None
    self_contacts: np.ndarray | None = None
    body_ground_contacts: np.ndarray | None = None
    qpos: np.ndarray | None = None
    goal_ticks: np.ndarray | None = None
    t_read: np.ndarray | None = None
    tau_tick_end: np.ndarray | None = None
    omega_tick_end: np.ndarray | None = None

    def frame_rows(self, fps: float) -> np.ndarray:
        """The samples to show at ``fps`` frames per second: the one nearest each time k / fps of the recording, so
        that the frames last what the recording does; every sample of a recording sampled no faster than that."""
        if self.dt * fps >= 1.0:
            return np.arange(len(self.t))
        frames = max(1, math.floor(len(self.t) * self.dt * fps))
        return np.minimum(len(self.t) - 1, np.rint(np.arange(frames) / fps / self.dt).astype(int))

    @property
    def steps_per_tick(self) -> int:
        """Samples per control tick."""
        return round(1.0 / (self.rate * self.dt))


_SCALARS = ("source", "dt", "rate")


def save_recording(
    recording: Recording, path: Path, robot: RobotDescription, meta: dict[str, Any] | None = None
) -> None:
    """Write ``recording`` to ``path`` (.npz): every array under its own name, ``joints`` and ``legs`` (the column
    names), and ``meta``, a JSON string of ``meta`` with the source, dt, rate, units, the robot description it was
    made with (``robot_toml``, so that the file replays on its own) and the code's version and fingerprint."""
    arrays = {
        f.name: getattr(recording, f.name)
        for f in fields(Recording)
        if f.name not in _SCALARS and getattr(recording, f.name) is not None
    }
    document = {
        **(meta or {}),
        "source": recording.source,
        "dt": recording.dt,
        "rate": recording.rate,
        "units": UNITS,
        "robot_toml": robot.text,
        "robot_source": None if robot.source is None else str(robot.source),
        "hexgait_version": __version__,
        "source_fingerprint": source_fingerprint(),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(
        path, joints=np.array(JOINTS), legs=np.array(LEG_NAMES), meta=np.array(json.dumps(document)), **arrays
    )


def recorded_robot(meta: dict[str, Any]) -> RobotDescription:
    """The robot a recording was made with, from its metadata."""
    return parse_robot(meta["robot_toml"], Path(meta.get("robot_source") or "recording"))


def load_recording(path: Path) -> tuple[Recording, dict[str, Any]]:
    """Read a recording written by :func:`save_recording`: the time series and the metadata."""
    with np.load(path) as archive:
        meta = json.loads(str(archive["meta"]))
        arrays = {f.name: archive[f.name] for f in fields(Recording) if f.name in archive.files}
    recording = Recording(source=meta["source"], dt=float(meta["dt"]), rate=float(meta["rate"]), **arrays)
    return recording, meta
