"""The walk as viser scene nodes: the ground, the robot's body, links and feet, the ground-force arrows, the centre
of mass with its drop line to the ground, and the support polygon; :meth:`RobotScene.show` poses them at a frame.

The robot is drawn from its description, as the MuJoCo model is built: the body box above the body frame, each
link a cylinder of the link radius between its joint axes, each foot a ball whose bottom is the foot tip.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hexgait.description import RobotDescription
from hexgait.terrain import Terrain
from hexgait.viewer.frames import Frames, rotation
from hexgait.viewer.ground import MARGIN, ground_mesh

NEWTONS_TO_METRES = 0.004  # length of a force arrow per newton
ARROW_OFFSET = 0.035  # m: a force arrow stands this far outside its foot, which the vertical tarsus would hide it in
_BODY, _LINK, _FOOT, _LOADED = (64, 69, 82), (191, 196, 204), (30, 30, 34), (235, 110, 30)
_GROUND, _GRID, _FORCE, _COM, _SUPPORT = (214, 218, 222), (160, 166, 172), (220, 40, 40), (200, 30, 160), (30, 150, 70)
_SEGMENTS = 16  # around a cylinder or a ball


class RobotScene:
    """The nodes of one walk in a viser scene (``server.scene``), posed with :meth:`show`."""

    def __init__(
        self, scene: Any, robot: RobotDescription, terrain: Terrain, frames: Frames, margin: float = MARGIN
    ) -> None:
        """Add the nodes to ``scene``, the ground ``margin`` m around where the robot is in ``frames``."""
        self._body_offset = np.array([0.0, 0.0, robot.body.height / 2.0])
        self._link_radius = np.array([leg.link_radius for leg in robot.legs])
        self._foot_radius = np.array([leg.foot_radius for leg in robot.legs])
        ground = ground_mesh(terrain, frames.joints, margin)
        scene.add_mesh_simple("/ground", ground.vertices, ground.faces, color=_GROUND, side="double")
        scene.add_line_segments("/ground/grid", ground.lines, colors=_GRID, thickness=0.0015)
        body = robot.body
        self._body = scene.add_box("/robot/body", color=_BODY, dimensions=(body.length, body.width, body.height))
        cylinder, ball = _cylinder(), _ball()
        identity = np.tile([1.0, 0.0, 0.0, 0.0], (24, 1))
        self._links = scene.add_batched_meshes_simple(
            "/robot/links", *cylinder, batched_wxyzs=identity, batched_positions=np.zeros((24, 3)), batched_colors=_LINK
        )
        self._feet = scene.add_batched_meshes_simple(
            "/robot/feet",
            *ball,
            batched_wxyzs=identity[:6],
            batched_positions=np.zeros((6, 3)),
            batched_scales=self._foot_radius,
            batched_colors=np.tile(_FOOT, (6, 1)),
        )
        self._forces = [
            scene.add_arrows(
                f"/forces/{leg.name}",
                np.zeros((1, 2, 3)),
                colors=_FORCE,
                shaft_radius=0.003,
                head_radius=0.007,
                head_length=0.015,
                visible=False,
            )
            for leg in robot.legs
        ]
        self._com = scene.add_icosphere("/centre_of_mass/ball", radius=0.01, color=_COM)
        self._com_drop = scene.add_line_segments(
            "/centre_of_mass/drop", np.zeros((1, 2, 3)), colors=_COM, thickness=0.002
        )
        self._com_ground = scene.add_icosphere("/centre_of_mass/ground", radius=0.006, color=_COM)
        self._support = scene.add_line_segments("/support", np.zeros((6, 2, 3)), colors=_SUPPORT, thickness=0.004)

    def show(self, frames: Frames, k: int) -> None:
        """Pose every node at frame ``k``."""
        turn = rotation(frames.body_quat[k])
        self._body.position = frames.body_pos[k] + turn @ self._body_offset
        self._body.wxyz = frames.body_quat[k]
        joints = frames.joints[k]  # (6, 5, 3)
        tip = joints[:, -1]
        tarsus = tip - joints[:, -2]
        centre = tip - self._foot_radius[:, None] * tarsus / np.linalg.norm(tarsus, axis=-1, keepdims=True)
        starts = joints[:, :4].reshape(24, 3)
        ends = np.concatenate([joints[:, 1:4], centre[:, None]], axis=1).reshape(24, 3)
        along = ends - starts
        length = np.linalg.norm(along, axis=-1)
        radius = np.repeat(self._link_radius, 4)
        self._links.batched_positions = starts
        self._links.batched_wxyzs = _z_to(along / np.maximum(length, 1e-9)[:, None])
        self._links.batched_scales = np.stack([radius, radius, length], axis=-1)
        self._feet.batched_positions = centre
        self._feet.batched_colors = np.where(frames.contact[k][:, None], _LOADED, _FOOT).astype(np.uint8)
        normal = frames.normal[k]
        outward = tip - frames.body_pos[k]
        outward -= np.sum(outward * normal, axis=-1, keepdims=True) * normal  # along the ground
        base = tip + ARROW_OFFSET * outward / np.linalg.norm(outward, axis=-1, keepdims=True)
        for leg, arrow in enumerate(self._forces):
            loaded = bool(frames.contact[k, leg] and frames.force[k, leg] > 0.0)
            if loaded:
                end = base[leg] + normal[leg] * frames.force[k, leg] * NEWTONS_TO_METRES
                arrow.points = np.array([[base[leg], end]])
            arrow.visible = loaded
        com, below = frames.com[k], frames.com_ground[k]
        self._com.position = com
        self._com_drop.points = np.array([[com, below]])
        self._com_ground.position = below
        self._support.points = _polygon(tip, frames.support[k], below)


def _polygon(feet: np.ndarray, order: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """The closed polygon through ``feet[order]`` (-1 padded) as six segments, the spare ones collapsed."""
    legs = order[order >= 0]
    if len(legs) == 0:
        return np.tile(fallback, (6, 2, 1))
    corners = feet[legs]
    segments = np.stack([corners, np.roll(corners, -1, axis=0)], axis=1)
    spare = np.tile(corners[0], (6 - len(legs), 2, 1))
    return np.concatenate([segments, spare])


def _z_to(direction: np.ndarray) -> np.ndarray:
    """Quaternions (w, x, y, z) turning the z axis onto unit ``direction`` (n, 3): half-way between the two."""
    w = 1.0 + direction[:, 2]
    quat = np.stack([w, -direction[:, 1], direction[:, 0], np.zeros_like(w)], axis=-1)
    opposite = w < 1e-9  # pointing straight down: half a turn about x
    quat[opposite] = [0.0, 1.0, 0.0, 0.0]
    return quat / np.linalg.norm(quat, axis=-1, keepdims=True)


def _cylinder() -> tuple[np.ndarray, np.ndarray]:
    """A closed cylinder of radius 1 from z = 0 to z = 1: vertices (v, 3), faces (f, 3)."""
    angle = np.linspace(0.0, 2.0 * np.pi, _SEGMENTS, endpoint=False)
    ring = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    vertices = np.concatenate(
        [np.c_[ring, np.zeros(_SEGMENTS)], np.c_[ring, np.ones(_SEGMENTS)], [[0, 0, 0], [0, 0, 1]]]
    )
    i, j = np.arange(_SEGMENTS), (np.arange(_SEGMENTS) + 1) % _SEGMENTS
    bottom, top = 2 * _SEGMENTS, 2 * _SEGMENTS + 1
    faces = np.concatenate(
        [
            np.stack([i, j, j + _SEGMENTS], -1),
            np.stack([i, j + _SEGMENTS, i + _SEGMENTS], -1),
            np.stack([np.full(_SEGMENTS, bottom), j, i], -1),
            np.stack([np.full(_SEGMENTS, top), i + _SEGMENTS, j + _SEGMENTS], -1),
        ]
    )
    return vertices.astype(np.float32), faces.astype(np.uint32)


def _ball() -> tuple[np.ndarray, np.ndarray]:
    """A ball of radius 1 (latitude–longitude): vertices (v, 3), faces (f, 3)."""
    rings = _SEGMENTS // 2
    polar = np.linspace(0.0, np.pi, rings + 1)
    azimuth = np.linspace(0.0, 2.0 * np.pi, _SEGMENTS, endpoint=False)
    p, a = np.meshgrid(polar, azimuth, indexing="ij")
    vertices = np.stack([np.sin(p) * np.cos(a), np.sin(p) * np.sin(a), np.cos(p)], axis=-1).reshape(-1, 3)
    r, s = np.meshgrid(np.arange(rings), np.arange(_SEGMENTS), indexing="ij")
    here, right = r * _SEGMENTS + s, r * _SEGMENTS + (s + 1) % _SEGMENTS
    faces = np.concatenate(
        [
            np.stack([here, here + _SEGMENTS, right], -1).reshape(-1, 3),
            np.stack([right, here + _SEGMENTS, right + _SEGMENTS], -1).reshape(-1, 3),
        ]
    )
    return vertices.astype(np.float32), faces.astype(np.uint32)
