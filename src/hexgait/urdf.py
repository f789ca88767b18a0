"""The robot as URDF, the format of ROS, Pinocchio and yourdfpy, generated from the robot description.

The tree is the MuJoCo model's (:mod:`hexgait.physics.model`) without the floating base: a root link ``base_link`` (the
body, in the body frame: origin at the centre of the body's underside, x forward, y left, z up), then for each leg
a chain of revolute joints ``{leg}_coxa`` → ``{leg}_femur`` → ``{leg}_tibia`` → ``{leg}_tarsus``, each moving the
link ``{leg}_{joint}_link``, and a fixed frame ``{leg}_foot`` at the foot tip of the kinematics
(:func:`hexgait.kinematics.forward_kinematics`). Joint frames follow the project's joint convention: the coxa
joint sits at the leg's mount, yawed by the mount's yaw, and turns about its z axis; the femur, tibia and tarsus
joints sit a link length further along x and turn about y, positive pitching their link down.

Masses are where :class:`hexgait.kinematics.MassModel` puts them, and each is given the inertia of a solid
primitive: the body box; the six coxa servo housings, boxes centred on the coxa axes, on ``base_link``; on each
link its structure as a capsule along the link (joint axis to next joint axis, or to the foot tip for the tarsus)
and the housing of the next joint's servo, a box centred on that joint's axis. (The MuJoCo model's tarsus capsule
ends at the foot ball's centre, so its tarsus mass sits half a foot radius nearer the tarsus axis.) Collision and
visual geometry are the MuJoCo model's primitives, with cylinders for its capsule tubes: the body box, the housings,
the link tubes and the foot balls. Units are SI: m, kg, kg·m², rad, N·m, rad/s.

A ``<mujoco>`` element tells MuJoCo's URDF importer to keep static links (``base_link``, the feet) and visual
geometry; other URDF readers ignore it.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hexgait.description import JOINT_NAMES, Leg, RobotDescription, Servo, joint_name

BASE_LINK = "base_link"
_MATERIALS = {  # the MuJoCo model's colours
    "body": (0.25, 0.27, 0.32, 1.0),
    "link": (0.75, 0.77, 0.80, 1.0),
    "servo": (0.12, 0.12, 0.14, 1.0),
    "foot": (0.1, 0.1, 0.1, 1.0),
}
_ALONG_X = (0.0, math.pi / 2, 0.0)  # rpy turning a URDF cylinder's z axis onto the link's x axis
_LEVEL = (0.0, 0.0, 0.0)


def link_name(leg: str, joint: str) -> str:
    """Name of the link a joint moves, e.g. ``LF_femur_link``."""
    return f"{joint_name(leg, joint)}_link"


def foot_name(leg: str) -> str:
    """Name of a leg's foot frame (a massless link fixed to the tarsus at the foot tip), e.g. ``LF_foot``."""
    return f"{leg}_foot"


def robot_urdf(robot: RobotDescription) -> str:
    """The robot as a URDF document (see the module's docstring for its links, joints and frames)."""
    root = ET.Element("robot", name=robot.name)
    ET.SubElement(ET.SubElement(root, "mujoco"), "compiler", discardvisual="false", fusestatic="false")
    for material, rgba in _MATERIALS.items():
        ET.SubElement(ET.SubElement(root, "material", name=material), "color", rgba=_vector(rgba))
    _add_link(root, BASE_LINK, _base_shapes(robot), [])
    for leg in robot.legs:
        _add_leg(root, robot.servo, leg)
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_urdf(robot: RobotDescription, path: Path) -> None:
    """Write :func:`robot_urdf` to ``path`` (UTF-8)."""
    path.write_text(robot_urdf(robot), encoding="utf-8")


@dataclass(frozen=True, eq=False)
class _Solid:
    """A rigid primitive with mass, placed in its link's frame.

    Attributes:
        mass: kg.
        centre: centre of mass in the link frame, shape (3,), m.
        rotation: the primitive's axes in the link frame (columns), shape (3, 3).
        moments: principal moments of inertia about ``centre`` along the primitive's axes, shape (3,), kg·m².
    """

    mass: float
    centre: np.ndarray
    rotation: np.ndarray
    moments: np.ndarray


@dataclass(frozen=True, eq=False)
class _Shape:
    """A primitive of a link's geometry, written as both its visual and its collision element.

    Attributes:
        material: a key of ``_MATERIALS``.
        kind: ``box``, ``cylinder`` (along its z axis) or ``sphere``.
        xyz, rpy: its centre (m) and orientation (rad, fixed-axis roll, pitch, yaw) in the link frame.
        dimensions: URDF's attributes of the kind, m: ``size`` (full edge lengths), ``radius``, ``length``.
        mass: kg, for a solid box (a body or a servo housing); 0 for geometry whose mass the link's structure holds.
    """

    material: str
    kind: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    dimensions: dict[str, float | tuple[float, float, float]] = field(default_factory=dict)
    mass: float = 0.0

    def solid(self) -> _Solid:
        """The solid of a box with mass."""
        size = self.dimensions["size"]
        assert isinstance(size, tuple)  # a box's size is its three edges
        moments = _box_moments(self.mass, size)
        return _Solid(self.mass, np.array(self.xyz), _rotation(self.rpy), moments)


def _base_shapes(robot: RobotDescription) -> list[_Shape]:
    """The body box and the six coxa servo housings, in the body frame."""
    body = robot.body
    size = (body.length, body.width, body.height)
    box = _Shape("body", "box", (0.0, 0.0, body.height / 2.0), _LEVEL, {"size": size}, mass=body.mass)
    mounts = [((leg.mount.x, leg.mount.y, leg.mount.z), (0.0, 0.0, leg.mount.yaw)) for leg in robot.legs]
    return [box, *(_housing(robot.servo, xyz, rpy, vertical_axis=True) for xyz, rpy in mounts)]


def _link_shapes(servo: Servo, leg: Leg, k: int) -> list[_Shape]:
    """The tube of link ``k`` (on the tarsus it ends at the foot ball's centre), then the foot ball on the tarsus
    or the next joint's servo housing on the other links, in joint ``k``'s frame."""
    length = leg.lengths[k]
    is_tarsus = k == len(JOINT_NAMES) - 1
    tube_end = length - leg.foot_radius if is_tarsus else length
    tube = _Shape(
        "link", "cylinder", (tube_end / 2.0, 0.0, 0.0), _ALONG_X, {"radius": leg.link_radius, "length": tube_end}
    )
    if is_tarsus:
        return [tube, _Shape("foot", "sphere", (tube_end, 0.0, 0.0), _LEVEL, {"radius": leg.foot_radius})]
    return [tube, _housing(servo, (length, 0.0, 0.0), _LEVEL, vertical_axis=False)]


def _structure(leg: Leg, k: int) -> _Solid:
    """The structure of link ``k`` (brackets, tube, foot): a capsule of the link's radius along x from the joint
    axis to the next one (to the foot tip for the tarsus), so its centre is the link's midpoint, as in
    :class:`~hexgait.kinematics.MassModel`."""
    length, mass = leg.lengths[k], leg.link_mass[k]
    moments = _capsule_moments(mass, leg.link_radius, length)
    return _Solid(mass, np.array([length / 2.0, 0.0, 0.0]), np.eye(3), moments)


def _housing(
    servo: Servo, xyz: tuple[float, float, float], rpy: tuple[float, float, float], vertical_axis: bool
) -> _Shape:
    """A servo housing, as in the MuJoCo model: a box centred on its joint's axis, height along the link, depth
    along the axis (z for the coxa, y for the others)."""
    width, height, depth = servo.size
    size = (height, width, depth) if vertical_axis else (height, depth, width)
    return _Shape("servo", "box", xyz, rpy, {"size": size}, mass=servo.mass)


def _add_leg(root: ET.Element, servo: Servo, leg: Leg) -> None:
    """The leg's four links and revolute joints, and its foot frame."""
    parent, xyz, rpy = BASE_LINK, (leg.mount.x, leg.mount.y, leg.mount.z), (0.0, 0.0, leg.mount.yaw)
    for k, joint in enumerate(JOINT_NAMES):
        child = link_name(leg.name, joint)
        _add_link(root, child, _link_shapes(servo, leg, k), [_structure(leg, k)])
        _add_revolute(root, servo, leg, k, (parent, child), xyz, rpy)
        parent, xyz, rpy = child, (leg.lengths[k], 0.0, 0.0), _LEVEL
    ET.SubElement(root, "link", name=foot_name(leg.name))
    _add_joint(root, f"{foot_name(leg.name)}_joint", "fixed", (parent, foot_name(leg.name)), xyz, rpy)


def _add_revolute(
    root: ET.Element,
    servo: Servo,
    leg: Leg,
    k: int,
    links: tuple[str, str],
    xyz: tuple[float, float, float],
    rpy: tuple[float, float, float],
) -> None:
    """Joint ``k`` of ``leg``: its axis, limits (rad), effort and velocity (the servo's limits, N·m and rad/s) and
    Coulomb friction (N·m)."""
    element = _add_joint(root, joint_name(leg.name, JOINT_NAMES[k]), "revolute", links, xyz, rpy)
    ET.SubElement(element, "axis", xyz="0 0 1" if k == 0 else "0 1 0")
    low, high = leg.joint_limits[k]
    limits = {"lower": low, "upper": high, "effort": servo.torque_limit, "velocity": servo.speed_limit}
    ET.SubElement(element, "limit", {key: _number(value) for key, value in limits.items()})
    ET.SubElement(element, "dynamics", friction=_number(servo.friction))


def _add_joint(
    root: ET.Element,
    name: str,
    kind: str,
    links: tuple[str, str],
    xyz: tuple[float, float, float],
    rpy: tuple[float, float, float],
) -> ET.Element:
    """A joint between ``links`` (parent, child), its frame at ``xyz`` (m), ``rpy`` (rad) in the parent's."""
    element = ET.SubElement(root, "joint", name=name, type=kind)
    ET.SubElement(element, "origin", xyz=_vector(xyz), rpy=_vector(rpy))
    ET.SubElement(element, "parent", link=links[0])
    ET.SubElement(element, "child", link=links[1])
    return element


def _add_link(root: ET.Element, name: str, shapes: list[_Shape], structure: list[_Solid]) -> None:
    """A link: the inertia of its solid boxes and ``structure`` together, then its shapes."""
    link = ET.SubElement(root, "link", name=name)
    mass, centre, tensor = _combine([shape.solid() for shape in shapes if shape.mass > 0] + structure)
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=_vector(centre), rpy=_vector(_LEVEL))
    ET.SubElement(inertial, "mass", value=_number(mass))
    pairs = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2), "izz": (2, 2)}
    ET.SubElement(inertial, "inertia", {key: _number(tensor[index]) for key, index in pairs.items()})
    for shape in shapes:
        attributes = {key: _vector(v) if isinstance(v, tuple) else _number(v) for key, v in shape.dimensions.items()}
        for kind in ("visual", "collision"):
            element = ET.SubElement(link, kind)
            ET.SubElement(element, "origin", xyz=_vector(shape.xyz), rpy=_vector(shape.rpy))
            ET.SubElement(ET.SubElement(element, "geometry"), shape.kind, attributes)
            if kind == "visual":
                ET.SubElement(element, "material", name=shape.material)


def _combine(solids: list[_Solid]) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass (kg), centre of mass (m) and inertia tensor about it (kg·m²) of rigidly joined solids, in their link's
    frame: each solid's tensor turned into the link's axes and moved to the common centre (parallel axes)."""
    mass = float(sum(s.mass for s in solids))
    centre = np.sum([s.mass * s.centre for s in solids], axis=0) / mass
    tensor = np.zeros((3, 3))
    for s in solids:
        offset = s.centre - centre
        tensor += s.rotation @ np.diag(s.moments) @ s.rotation.T
        tensor += s.mass * (offset @ offset * np.eye(3) - np.outer(offset, offset))
    return mass, centre, tensor


def _box_moments(mass: float, size: Iterable[float]) -> np.ndarray:
    """Principal moments of a solid box of full edge lengths ``size`` (m) about its centre, shape (3,), kg·m²."""
    a, b, c = (s * s for s in size)
    return mass / 12.0 * np.array([b + c, a + c, a + b])


def _capsule_moments(mass: float, radius: float, length: float) -> np.ndarray:
    """Principal moments (axial, transverse, transverse) of a solid capsule along x about its centre, kg·m²: a
    cylinder of ``length`` between two hemispheres of ``radius`` (m), the mass shared by volume, as in MuJoCo."""
    cylinder = math.pi * radius**2 * length
    sphere = 4.0 / 3.0 * math.pi * radius**3
    m_cylinder, m_sphere = mass * cylinder / (cylinder + sphere), mass * sphere / (cylinder + sphere)
    axial = m_cylinder * radius**2 / 2.0 + 2.0 * m_sphere * radius**2 / 5.0
    # Each hemisphere's centroid lies 3r/8 beyond its end of the cylinder; moved there, the two give
    # m_sphere (2r²/5 + h (2h + 3r) / 8) about the capsule's centre.
    caps = m_sphere * (2.0 * radius**2 / 5.0 + length * (2.0 * length + 3.0 * radius) / 8.0)
    transverse = m_cylinder * (3.0 * radius**2 + length**2) / 12.0 + caps
    return np.array([axial, transverse, transverse])


def _rotation(rpy: tuple[float, float, float]) -> np.ndarray:
    """URDF's rotation of fixed-axis roll, pitch, yaw (rad): Rz(yaw) Ry(pitch) Rx(roll)."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _number(value: float) -> str:
    return repr(float(value))  # the shortest text that reads back as the same double


def _vector(values: Iterable[float]) -> str:
    return " ".join(_number(v) for v in values)
