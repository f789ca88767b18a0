"""What the viewer draws at each displayed instant, computed from a recording with hexgait's own kinematics.

The legs' joint axes and feet come from the joint angles through :func:`~hexgait.kinematics.joint_positions` and
:func:`~hexgait.kinematics.leg_to_body` (Eq. 1), placed in the world by the body pose (``body_pos``, ``body_quat``);
a hardware log, which has no body pose, is shown with the body level at its standing height. A foot is in contact
when it carries the metrics' load share of the weight (a hardware log: when the gait has it in its support phase);
its arrow is the normal ground force along the ground's normal under it, drawn beside the foot.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from hexgait.kinematics import LegGeometry, MassModel, center_of_mass, joint_positions, leg_to_body
from hexgait.metrics import GRAVITY, LOAD_SHARE
from hexgait.recording import Recording
from hexgait.replay import RecordedWalk, measured_joints, standing_body
from hexgait.terrain import Terrain

FPS = 30  # frames shown per second of recording
_NORMAL_STEP = 0.005  # m: the finite difference of a heightfield's normal


@dataclass(frozen=True, eq=False)
class Frames:
    """The walk at ``m`` displayed instants, world frame, SI units.

    Attributes:
        t: time of each frame since the gait started, (m,) s.
        body_pos: body frame origin, (m, 3) m; body_quat: its orientation (w, x, y, z), (m, 4).
        joints: each leg's coxa, femur, tibia and tarsus axes and its foot tip, (m, 6, 5, 3) m.
        contact: each foot on the ground, (m, 6); force: its normal ground force, (m, 6) N (0 when unknown).
        normal: the ground's unit normal under each foot, (m, 6, 3).
        com: centre of mass, (m, 3) m; com_ground: the point of the ground below it, (m, 3) m.
        support: the contact feet, (m, 6) indices into the legs ordered around their convex hull, -1 padded.
        torque: the largest |τ| over the legs since the frame before, by joint (coxa … tarsus), (m, 4) N·m.
        power: the mean of Σ|τ ω| over the legs since the frame before, by joint, (m, 4) W.
    """

    t: np.ndarray
    body_pos: np.ndarray
    body_quat: np.ndarray
    joints: np.ndarray
    contact: np.ndarray
    force: np.ndarray
    normal: np.ndarray
    com: np.ndarray
    com_ground: np.ndarray
    support: np.ndarray
    torque: np.ndarray
    power: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    def index(self, time: float) -> int:
        """The frame shown at ``time`` s: the last one at or before it (the first before the start)."""
        return int(np.clip(np.searchsorted(self.t, time, side="right") - 1, 0, len(self.t) - 1))


def walk_frames(walk: RecordedWalk, fps: int = FPS) -> Frames:
    """The frames of a recording file, ``fps`` per second of recording."""
    if walk.simulated:
        return recording_frames(
            walk.recording, walk.robot.mass, LegGeometry.from_robot(walk.robot), walk.settings.terrain, fps
        )
    return hardware_frames(walk, fps)


def recording_frames(
    recording: Recording, mass: float, geometry: LegGeometry, terrain: Terrain, fps: int = FPS
) -> Frames:
    """The frames of a simulated recording (or of a piece of one, for the live view)."""
    assert recording.body_pos is not None and recording.body_quat is not None and recording.com is not None
    assert recording.foot_force is not None
    rows = _rows(recording, fps)
    force = recording.foot_force[rows]
    joints = _world_joints(
        measured_joints(recording)[rows], geometry, recording.body_pos[rows], recording.body_quat[rows]
    )
    return _frames(
        recording,
        rows,
        joints,
        recording.body_pos[rows],
        recording.body_quat[rows],
        recording.com[rows],
        force >= LOAD_SHARE * mass * GRAVITY,
        force,
        terrain,
    )


def hardware_frames(walk: RecordedWalk, fps: int = FPS) -> Frames:
    """The frames of a hardware log: the body level at its standing height, the planned contacts, no forces."""
    recording = walk.recording
    rows = _rows(recording, fps)
    geometry = LegGeometry.from_robot(walk.robot)
    q = measured_joints(recording)[rows]
    body_pos = np.broadcast_to(standing_body(walk), (len(rows), 3)).copy()
    body_quat = np.broadcast_to([1.0, 0.0, 0.0, 0.0], (len(rows), 4)).copy()
    com = body_pos + center_of_mass(q.reshape(-1, 6, 4), geometry, MassModel.from_robot(walk.robot))
    contact = recording.contact_planned[rows].astype(bool)
    joints = _world_joints(q, geometry, body_pos, body_quat)
    return _frames(
        recording, rows, joints, body_pos, body_quat, com, contact, np.zeros(contact.shape), walk.settings.terrain
    )


def rotation(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices of unit quaternions (w, x, y, z), (..., 4) → (..., 3, 3)."""
    w, x, y, z = np.moveaxis(np.asarray(quat, dtype=float), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def _rows(recording: Recording, fps: int) -> np.ndarray:
    """The samples shown: one every 1/fps s, and the last."""
    rows = recording.frame_rows(fps)
    return rows if rows[-1] == len(recording.t) - 1 else np.append(rows, len(recording.t) - 1)


def _world_joints(q: np.ndarray, geometry: LegGeometry, body_pos: np.ndarray, body_quat: np.ndarray) -> np.ndarray:
    """Joint axes and feet in the world, (m, 6, 5, 3), from joint angles (m, 24) and the body pose."""
    legs = np.arange(len(geometry.names))[:, None]
    body = leg_to_body(joint_positions(q.reshape(-1, 6, 4), geometry), geometry, legs)  # Eq. 1
    return np.einsum("mij,mlkj->mlki", rotation(body_quat), body) + body_pos[:, None, None, :]


def _frames(
    recording: Recording,
    rows: np.ndarray,
    joints: np.ndarray,
    body_pos: np.ndarray,
    body_quat: np.ndarray,
    com: np.ndarray,
    contact: np.ndarray,
    force: np.ndarray,
    terrain: Terrain,
) -> Frames:
    feet = joints[:, :, -1, :]
    torque, power = _traces(recording, rows)
    return Frames(
        t=recording.t[rows],
        body_pos=body_pos,
        body_quat=body_quat,
        joints=joints,
        contact=contact,
        force=np.where(contact, force, 0.0),
        normal=ground_normal(terrain, feet[..., 0], feet[..., 1]),
        com=com,
        com_ground=np.stack([com[:, 0], com[:, 1], terrain.height_at(com[:, 0], com[:, 1])], axis=-1),
        support=np.stack([_hull(feet[k, contact[k], :2], np.flatnonzero(contact[k])) for k in range(len(rows))]),
        torque=torque,
        power=power,
    )


def ground_normal(terrain: Terrain, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The ground's unit normal at world points (x, y), (..., 3): the plane's, or a heightfield's from its slope."""
    if terrain.heights is None:
        return np.broadcast_to(terrain.normal, (*np.shape(x), 3)).copy()
    h = _NORMAL_STEP
    dx = (terrain.height_at(x + h, y) - terrain.height_at(x - h, y)) / (2 * h)
    dy = (terrain.height_at(x, y + h) - terrain.height_at(x, y - h)) / (2 * h)
    normal = np.stack([-dx, -dy, np.ones_like(dx)], axis=-1)
    return normal / np.linalg.norm(normal, axis=-1, keepdims=True)


def _hull(points: np.ndarray, legs: np.ndarray) -> np.ndarray:
    """The legs of ``points`` (k, 2) in counter-clockwise order around their centroid, padded with -1 to six. The
    feet of a standing hexapod surround its body, so this order is their convex hull's."""
    order = np.full(6, -1)
    if len(legs):
        angle = np.arctan2(*(points - points.mean(axis=0)).T[::-1])
        order[: len(legs)] = legs[np.argsort(angle)]
    return order


def _traces(recording: Recording, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per frame, by joint type: the largest |τ| over the legs and the mean Σ|τ ω| since the frame before."""
    n = len(recording.t)
    torque = np.abs(recording.tau).reshape(n, 6, 4).max(axis=1)
    power = np.abs(recording.power).reshape(n, 6, 4).sum(axis=1)
    starts = np.concatenate([[0], rows[:-1] + 1])
    with np.errstate(invalid="ignore"):
        peak = np.maximum.reduceat(np.nan_to_num(torque, nan=-np.inf), starts, axis=0)
        counts = np.diff(np.append(starts, n))[:, None]
        mean = np.add.reduceat(power, starts, axis=0) / counts
    return np.where(np.isfinite(peak), peak, np.nan), mean


def concatenate(pieces: list[Frames]) -> Frames:
    """The frames of consecutive pieces of a walk, one after the other."""
    return Frames(*(np.concatenate([getattr(p, f.name) for p in pieces]) for f in fields(Frames)))
