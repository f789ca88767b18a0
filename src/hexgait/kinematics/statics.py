"""Leg statics: the Jacobians of a leg's points, and the force on a foot estimated from the joint torques.

A robot without foot sensors (the real one: its MX-106 servos report a load or a current) can still tell how hard
each foot pushes. In equilibrium the actuator torques τ balance the ground's force F on the foot and the leg's own
weight:

    τ + Jᵀ F + Σ_m J_mᵀ m g = 0

with J the foot's Jacobian (3 × 4) and J_m that of each point mass m of the leg (:class:`MassModel`: a servo on each
joint axis, each link's structure at its midpoint), g gravity in the leg frame. Four equations, three unknowns:
F is their least-squares solution. Speeds and accelerations are neglected (a leg in support barely moves).
"""

from __future__ import annotations

import numpy as np

from hexgait.kinematics.frames import body_vectors_to_leg
from hexgait.kinematics.geometry import LegGeometry
from hexgait.kinematics.leg import joint_positions
from hexgait.kinematics.mass import MassModel
from hexgait.kinematics.rotation import quaternion_matrix

GRAVITY = 9.81  # m/s², as in the MuJoCo model


def point_jacobians(q: np.ndarray, geometry: LegGeometry) -> np.ndarray:
    """∂p/∂q of the five points of :func:`~hexgait.kinematics.joint_positions` (the coxa, femur, tibia and tarsus
    axes, the foot), in each leg's frame: ``q`` (..., 6, 4) rad → (..., 6, 5, 3, 4) m/rad.

    q1 turns a point about the leg frame's z axis; a pitch joint on axis j turns every point k beyond it in the
    leg's vertical plane, by (∂r, ∂z) = (z_k − z_j, −(r_k − r_j)) (positive q pitches downward).
    """
    q = np.asarray(q, dtype=float)
    points = joint_positions(q, geometry)  # (..., 6, 5, 3)
    c, s = np.cos(q[..., 0]), np.sin(q[..., 0])
    r = points[..., 0] * c[..., None] + points[..., 1] * s[..., None]  # (..., 6, 5) along the leg
    z = points[..., 2]
    jacobian = np.zeros((*points.shape, 4))
    jacobian[..., 0, 0] = -points[..., 1]
    jacobian[..., 1, 0] = points[..., 0]
    for joint in (1, 2, 3):  # the pitch joints q2, q3, q4 sit on the points 1, 2, 3
        beyond = np.arange(5) > joint
        dr = np.where(beyond, z - z[..., joint : joint + 1], 0.0)
        dz = np.where(beyond, -(r - r[..., joint : joint + 1]), 0.0)
        jacobian[..., 0, joint] = dr * c[..., None]
        jacobian[..., 1, joint] = dr * s[..., None]
        jacobian[..., 2, joint] = dz
    return jacobian


def gravity_torques(q: np.ndarray, gravity_leg: np.ndarray, geometry: LegGeometry, masses: MassModel) -> np.ndarray:
    """The torques the leg's own weight puts on its joints, Σ_m J_mᵀ m g: ``q`` (..., 6, 4) rad, ``gravity_leg``
    (..., 6, 3) m/s² in each leg's frame → (..., 6, 4) N·m."""
    jacobians = point_jacobians(q, geometry)
    # A servo on each joint axis; link k (points k to k + 1) at its midpoint, whose Jacobian is the mean of its ends'.
    point_mass = np.zeros((6, 5))
    point_mass[:, :4] += masses.servo_mass + masses.link_mass / 2.0
    point_mass[:, 1:] += masses.link_mass / 2.0
    force = point_mass[..., None] * np.asarray(gravity_leg)[..., None, :]  # (..., 6, 5, 3)
    return np.einsum("...pij,...pi->...j", jacobians, force)


def gravity_in_legs(orientation: np.ndarray | None, geometry: LegGeometry) -> np.ndarray:
    """Gravity in each leg's frame, (6, 3) m/s², from the body's orientation in the world (w, x, y, z); level
    when there is no IMU (``None``)."""
    down = np.array([0.0, 0.0, -GRAVITY])
    body = down if orientation is None else quaternion_matrix(orientation).T @ down
    return body_vectors_to_leg(np.broadcast_to(body, (6, 3)), geometry)


def estimated_foot_forces(
    q: np.ndarray, tau: np.ndarray, gravity_leg: np.ndarray, geometry: LegGeometry, masses: MassModel
) -> np.ndarray:
    """The force the ground puts on each foot, from the joint angles and torques (the module's equation): ``q``,
    ``tau`` (..., 6, 4) rad, N·m; ``gravity_leg`` (..., 6, 3) m/s² in each leg's frame → (..., 6, 3) N, leg frame."""
    foot = point_jacobians(q, geometry)[..., 4, :, :]  # (..., 6, 3, 4)
    load = -(np.asarray(tau, dtype=float) + gravity_torques(q, gravity_leg, geometry, masses))
    # Least squares Jᵀ F = load: F = (J Jᵀ)⁻¹ J load.
    normal = np.einsum("...ij,...kj->...ik", foot, foot)
    return np.linalg.solve(normal, np.einsum("...ij,...j->...i", foot, load)[..., None])[..., 0]
