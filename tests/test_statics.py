"""Leg statics: the Jacobians of a leg's points, and foot forces estimated from the joint torques."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from hexgait.kinematics import MassModel, joint_positions
from hexgait.kinematics.statics import estimated_foot_forces, gravity_in_legs, gravity_torques, point_jacobians

angles = arrays(float, (6, 4), elements=st.floats(-1.2, 1.2))
forces = arrays(float, (6, 3), elements=st.floats(-50.0, 50.0))
quaternions = arrays(float, 4, elements=st.floats(-1.0, 1.0)).filter(lambda q: np.linalg.norm(q) > 0.1)


@given(angles)
@settings(max_examples=50)
def test_the_jacobians_are_the_derivatives_of_the_forward_kinematics(geometry, q):
    step = 1e-6
    numeric = np.stack(
        [
            (joint_positions(q + step * np.eye(4)[j], geometry) - joint_positions(q - step * np.eye(4)[j], geometry))
            / (2 * step)
            for j in range(4)
        ],
        axis=-1,
    )
    np.testing.assert_allclose(point_jacobians(q, geometry), numeric, atol=1e-8)


@given(angles, forces, quaternions)
@settings(max_examples=50)
def test_the_force_that_made_the_torques_is_found_again(robot, geometry, q, force, orientation):
    masses = MassModel.from_robot(robot)
    gravity = gravity_in_legs(orientation, geometry)
    foot = point_jacobians(q, geometry)[:, 4]
    tau = -(np.einsum("lij,li->lj", foot, force) + gravity_torques(q, gravity, geometry, masses))  # equilibrium
    if np.min(np.linalg.svd(foot, compute_uv=False)) > 1e-3:  # away from a singular leg
        np.testing.assert_allclose(estimated_foot_forces(q, tau, gravity, geometry, masses), force, atol=1e-6)


def test_a_leg_held_out_level_bears_its_own_weight_on_its_femur(robot, geometry):
    masses = MassModel.from_robot(robot)
    q = np.zeros((6, 4))  # every leg straight and level
    tau = gravity_torques(q, gravity_in_legs(None, geometry), geometry, masses)
    _, femur, tibia, tarsus = geometry.lengths[0]
    link = robot.legs[0].link_mass
    # Beyond the femur axis: the tibia and tarsus servos on their axes, each link's structure at its midpoint.
    arm = robot.servo.mass * (2 * femur + tibia)
    arm += link[1] * femur / 2 + link[2] * (femur + tibia / 2) + link[3] * (femur + tibia + tarsus / 2)
    # Gravity pitches the leg down: a positive torque on q2 of the leg's weight times its arm.
    np.testing.assert_allclose(tau[:, 1], 9.81 * arm)
    np.testing.assert_allclose(tau[:, 0], 0.0, atol=1e-12)
