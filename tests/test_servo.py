"""The servo models on a single joint: the limits of the description hold, and each law does what it claims."""

import math

import mujoco
import numpy as np
import pytest

from hexgait.physics.model import add_actuator
from hexgait.servos.base import electrical_power
from hexgait.servos.coppeliasim import velocity_loop_gain
from hexgait.servos.registry import servo_law

LINK_MASS, LINK_LENGTH = 0.3, 0.15


def _joint(robot, model, gravity=True, timestep=0.0005):
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    if not gravity:
        spec.option.gravity = [0, 0, 0]
    body = spec.worldbody.add_body(name="link")
    body.add_joint(name="j", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0], armature=robot.servo.armature)
    geom = body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.01, 0, 0], fromto=[0, 0, 0, LINK_LENGTH, 0, 0])
    geom.mass = LINK_MASS
    load = LINK_MASS * LINK_LENGTH**2 / 3
    add_actuator(spec, "j", servo_law(model, robot).motor(load))
    compiled = spec.compile()
    return compiled, mujoco.MjData(compiled)


def _run(model, data, target, seconds):
    data.ctrl[:] = target
    speeds, torques = [], []
    for _ in range(round(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)
        speeds.append(data.qvel[0])
        torques.append(data.actuator_force[0])
    return np.array(speeds), np.array(torques)


@pytest.mark.parametrize("servo_model", ["coppeliasim", "mx106"])
def test_speed_and_torque_limits_hold_on_a_large_step(robot, servo_model):
    model, data = _joint(robot, servo_model, gravity=False)
    speeds, torques = _run(model, data, 1.5, 1.0)
    assert np.abs(torques).max() <= robot.servo.torque_limit + 1e-9
    assert np.abs(speeds).max() <= robot.servo.speed_limit * 1.01
    assert np.abs(speeds).max() >= robot.servo.speed_limit * 0.8  # and it does run near the limit


@pytest.mark.parametrize("servo_model", ["coppeliasim", "mx106"])
def test_a_moderate_step_settles_on_target(robot, servo_model):
    model, data = _joint(robot, servo_model, gravity=False)
    _run(model, data, 0.2, 2.0)
    assert data.qpos[0] == pytest.approx(0.2, abs=1e-3)


def test_coppeliasim_integral_action_removes_the_gravity_error(robot):
    model, data = _joint(robot, "coppeliasim")
    _run(model, data, 0.3, 3.0)
    assert data.qpos[0] == pytest.approx(0.3, abs=1e-4)
    gravity_torque = LINK_MASS * 9.81 * LINK_LENGTH / 2 * math.cos(0.3)
    assert -data.actuator_force[0] == pytest.approx(gravity_torque, rel=0.02)


def test_mx106_is_proportional_only_and_sags_under_load(robot):
    model, data = _joint(robot, "mx106")
    _run(model, data, 0.3, 3.0)
    sag = data.qpos[0] - 0.3
    assert sag > 1e-3  # no integral action: gravity pulls the link below the target


def test_coppeliasim_velocity_loop_reaches_its_target_in_about_one_coppeliasim_step(robot):
    load = LINK_MASS * LINK_LENGTH**2 / 3
    time_constant = (robot.servo.armature + load) / velocity_loop_gain(robot.servo.armature, load)
    assert time_constant == pytest.approx(0.005)


def test_electrical_power_at_the_datasheet_points(robot):
    servo = robot.servo
    stall = electrical_power(np.array(servo.stall_torque), np.array(0.0), servo)
    assert stall == pytest.approx(servo.voltage * servo.stall_current)  # V I at stall
    free = electrical_power(np.array(0.0), np.array(servo.no_load_speed), servo)
    assert free == 0.0
    # Motoring draws more than the mechanical power; the ratio at low torque is 1 / gearbox efficiency.
    ratio = electrical_power(np.array(1e-5), np.array(1.0), servo) / 1e-5
    assert ratio == pytest.approx(servo.back_emf_constant / servo.torque_constant, rel=1e-3)
