"""The URDF export, validated by a round trip through yourdfpy, Pinocchio and MuJoCo and by the command line."""

import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest

from hexgait.description import JOINT_NAMES, JOINTS, LEG_NAMES
from hexgait.kinematics import MassModel, center_of_mass, forward_kinematics, leg_to_body
from hexgait.physics.model import TORSO, build_scene
from hexgait.scenario import walk_settings
from hexgait.urdf import BASE_LINK, foot_name, link_name, robot_urdf, write_urdf

SAMPLES = 2000  # random configurations of all six legs


@pytest.fixture(scope="module")
def urdf(robot):
    return robot_urdf(robot)


@pytest.fixture(scope="module")
def random_q(geometry):
    """Joint angles within the limits, shape (SAMPLES, 6, 4), rad, the limits themselves among them."""
    low, high = geometry.limits[..., 0], geometry.limits[..., 1]
    q = np.random.default_rng(20240611).uniform(low, high, size=(SAMPLES, *low.shape))
    return np.concatenate([q, low[None], high[None], np.zeros((1, *low.shape))])


@pytest.fixture(scope="module")
def pinocchio_model(urdf):
    pinocchio = pytest.importorskip("pinocchio")
    # A free-flyer root, as for any walker: fixed to the universe, base_link's inertia would not count as the robot's.
    model = pinocchio.buildModelFromXML(urdf, pinocchio.JointModelFreeFlyer())
    return pinocchio, model


def pinocchio_configuration(pinocchio, model, q):
    """Pinocchio's configuration for joint angles ``q`` (6, 4), the base at the origin."""
    configuration = pinocchio.neutral(model)
    for name, angle in zip(JOINTS, q.ravel(), strict=True):
        configuration[model.idx_qs[model.getJointId(name)]] = angle
    return configuration


def test_yourdfpy_parses_and_validates_the_file(robot, tmp_path):
    yourdfpy = pytest.importorskip("yourdfpy")
    path = tmp_path / "robot.urdf"
    write_urdf(robot, path)
    parsed = yourdfpy.URDF.load(str(path))
    assert parsed.validate()
    assert parsed.base_link == BASE_LINK
    assert parsed.actuated_joint_names == list(JOINTS)
    for leg in robot.legs:
        assert foot_name(leg.name) in parsed.link_map
        for k, joint in enumerate(JOINT_NAMES):
            element = parsed.joint_map[f"{leg.name}_{joint}"]
            assert element.type == "revolute" and element.child == link_name(leg.name, joint)
            assert (element.limit.lower, element.limit.upper) == leg.joint_limits[k]
            assert element.limit.effort == robot.servo.torque_limit
            assert element.limit.velocity == robot.servo.speed_limit
    assert "mimic" not in path.read_text()


def test_ros_urdfdom_parses_the_file(robot, tmp_path):
    # check_urdf is ROS's own parser (urdfdom), shipped beside Pinocchio's wheel.
    search = os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")])
    check_urdf = shutil.which("check_urdf", path=search)
    if check_urdf is None:
        pytest.skip("urdfdom's check_urdf is not installed")
    path = tmp_path / "robot.urdf"
    write_urdf(robot, path)
    result = subprocess.run([check_urdf, str(path)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert f"root Link: {BASE_LINK} has {len(LEG_NAMES)} child(ren)" in result.stdout


def test_pinocchio_foot_frames_match_the_kinematics(pinocchio_model, geometry, random_q):
    pinocchio, model = pinocchio_model
    data = model.createData()
    frames = [model.getFrameId(foot_name(leg)) for leg in LEG_NAMES]
    worst = 0.0
    for q in random_q:
        pinocchio.framesForwardKinematics(model, data, pinocchio_configuration(pinocchio, model, q))
        feet = np.array([data.oMf[frame].translation for frame in frames])
        expected = leg_to_body(forward_kinematics(q, geometry), geometry)
        worst = max(worst, float(np.abs(feet - expected).max()))
    assert worst < 1e-9


def test_pinocchio_limits_are_the_description_s(pinocchio_model, robot):
    _, model = pinocchio_model
    index = [model.idx_qs[model.getJointId(name)] for name in JOINTS]
    limits = robot.joint_limits().reshape(-1, 2)
    np.testing.assert_array_equal(model.lowerPositionLimit[index], limits[:, 0])
    np.testing.assert_array_equal(model.upperPositionLimit[index], limits[:, 1])
    velocity = [model.idx_vs[model.getJointId(name)] for name in JOINTS]
    np.testing.assert_array_equal(model.effortLimit[velocity], robot.servo.torque_limit)
    np.testing.assert_array_equal(model.velocityLimit[velocity], robot.servo.speed_limit)


def test_pinocchio_mass_and_centre_of_mass_match_the_mass_model(pinocchio_model, robot, geometry, random_q):
    pinocchio, model = pinocchio_model
    assert pinocchio.computeTotalMass(model) == pytest.approx(robot.mass, rel=1e-12)
    data = model.createData()
    masses = MassModel.from_robot(robot)
    for q in random_q[::100]:
        com = pinocchio.centerOfMass(model, data, pinocchio_configuration(pinocchio, model, q))
        np.testing.assert_allclose(com, center_of_mass(q, geometry, masses), rtol=0, atol=1e-9)


def test_mujoco_compiles_it_with_our_mass_and_feet(urdf, robot, geometry, random_q):
    model = mujoco.MjModel.from_xml_string(urdf)
    assert model.body_mass.sum() == pytest.approx(robot.mass, rel=1e-12)
    assert model.njnt == len(JOINTS)
    data = mujoco.MjData(model)
    qpos = [model.jnt_qposadr[model.joint(name).id] for name in JOINTS]
    feet = [model.body(foot_name(leg)).id for leg in LEG_NAMES]
    for q in random_q[::100]:
        data.qpos[qpos] = q.ravel()
        mujoco.mj_kinematics(model, data)
        expected = leg_to_body(forward_kinematics(q, geometry), geometry)
        np.testing.assert_allclose(data.xpos[feet], expected, rtol=0, atol=1e-9)


def test_links_carry_the_inertia_of_the_mujoco_model_s_bodies(urdf, robot):
    imported = mujoco.MjModel.from_xml_string(urdf)
    native = build_scene(robot, walk_settings({}).terrain).model
    pairs = [(BASE_LINK, TORSO)] + [
        (link_name(leg, joint), f"{leg}_{joint}") for leg in LEG_NAMES for joint in JOINT_NAMES
    ]
    for ours, theirs in pairs:
        a, b = imported.body(ours).id, native.body(theirs).id
        assert imported.body_mass[a] == pytest.approx(native.body_mass[b], rel=1e-12), ours
        if ours.endswith("_tarsus_link"):
            continue  # MuJoCo's tarsus capsule stops at the foot ball; MassModel centres the tarsus on its midpoint
        np.testing.assert_allclose(imported.body_ipos[a], native.body_ipos[b], rtol=0, atol=1e-12, err_msg=ours)
        np.testing.assert_allclose(_tensor(imported, a), _tensor(native, b), rtol=0, atol=1e-12, err_msg=ours)


def test_tarsus_mass_is_centred_on_the_link_s_midpoint(urdf, robot):
    model = mujoco.MjModel.from_xml_string(urdf)
    for leg in robot.legs:
        centre = model.body_ipos[model.body(link_name(leg.name, "tarsus")).id]
        np.testing.assert_allclose(centre, [leg.tarsus / 2, 0.0, 0.0], rtol=0, atol=1e-15)


def _tensor(model, body):
    """A body's inertia tensor about its centre of mass, in the body's axes, kg·m²."""
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, model.body_iquat[body])
    rotation = rotation.reshape(3, 3)
    return rotation @ np.diag(model.body_inertia[body]) @ rotation.T


def hexgait(*args):
    return subprocess.run([sys.executable, "-m", "hexgait", *args], capture_output=True, text=True, timeout=120)


def test_cli_exports_urdf_by_extension(tmp_path, robot):
    path = tmp_path / "robot.urdf"
    result = hexgait("model", "--export", str(path))
    assert result.returncode == 0, result.stderr
    assert "URDF" in result.stdout
    root = ET.parse(path).getroot()
    assert root.tag == "robot" and root.get("name") == robot.name
    assert mujoco.MjModel.from_xml_path(str(path)).njnt == len(JOINTS)


def test_cli_refuses_an_unknown_extension(tmp_path):
    result = hexgait("model", "--export", str(tmp_path / "robot.sdf"))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert all(fragment in lines[0] for fragment in ("'.sdf'", ".xml", ".mjcf", ".urdf"))
    assert not (tmp_path / "robot.sdf").exists()
