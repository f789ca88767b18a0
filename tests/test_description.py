import math

import pytest

import hexgait
from hexgait.description import LEG_NAMES, default_robot_path
from hexgait.errors import RobotDescriptionError
from hexgait.gait import GaitGenerator, GaitParameters


def _write(tmp_path, text):
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


def test_default_robot_has_six_named_legs_and_consistent_mass(robot):
    assert tuple(leg.name for leg in robot.legs) == LEG_NAMES
    servos = 24 * robot.servo.mass
    links = sum(sum(leg.link_mass) for leg in robot.legs)
    assert robot.mass == pytest.approx(robot.body.mass + servos + links)
    assert robot.servo.speed_limit == pytest.approx(45 * 2 * math.pi / 60)
    assert robot.servo.torque_limit == 5.0


def test_unknown_key_is_refused_naming_the_known_keys(tmp_path):
    text = default_robot_path().read_text().replace("mass = 1.5", "mass = 1.5\ncolour = 'red'")
    with pytest.raises(RobotDescriptionError, match=r"body: unknown key 'colour'; known keys: mass, length"):
        hexgait.load_robot(_write(tmp_path, text))


def test_bad_value_names_the_key_the_value_and_the_bound(tmp_path):
    text = default_robot_path().read_text().replace("femur = 0.12 ", "femur = -0.12 ")
    with pytest.raises(
        RobotDescriptionError, match=r"leg\.femur = -0\.12: Input should be greater than or equal to 0\.001"
    ):
        hexgait.load_robot(_write(tmp_path, text))


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("femur = 0.12 ", "femur = 1e-300 ", r"leg\.femur = 1e-300"),  # a length below 1 mm
        ("mass = 1.5", "mass = 1e-300", r"body\.mass = 1e-300"),  # a mass below 0.1 g
        ("coxa = 0.04", "coxa = 1e-300", r"leg\.link_mass\.coxa = 1e-300"),
        ("length = 0.18", "length = 11.0", r"body\.length = 11\.0"),  # above 10 m
    ],
)
def test_lengths_and_masses_below_or_above_anything_built_are_refused(tmp_path, old, new, key):
    text = default_robot_path().read_text().replace(old, new, 1)
    with pytest.raises(RobotDescriptionError, match=key):
        hexgait.load_robot(_write(tmp_path, text))


def test_inverted_joint_limits_are_refused(tmp_path):
    text = default_robot_path().read_text().replace("tibia = [-160.0, 160.0]", "tibia = [160.0, -160.0]")
    with pytest.raises(RobotDescriptionError, match=r"tibia = \[160.0, -160.0\]: need -180 <= low < high"):
        hexgait.load_robot(_write(tmp_path, text))


def test_missing_and_repeated_legs_are_named(tmp_path):
    text = default_robot_path().read_text().replace('name = "RR"', 'name = "LF"')
    with pytest.raises(RobotDescriptionError, match=r"missing RR; repeated LF"):
        hexgait.load_robot(_write(tmp_path, text))


def test_missing_key_and_broken_toml_and_absent_file(tmp_path):
    text = default_robot_path().read_text().replace("stall_torque = 8.4", "")
    with pytest.raises(RobotDescriptionError, match=r"servo\.stall_torque: required key is missing"):
        hexgait.load_robot(_write(tmp_path, text))
    with pytest.raises(RobotDescriptionError, match="not valid TOML"):
        hexgait.load_robot(_write(tmp_path, "name = "))
    with pytest.raises(RobotDescriptionError, match="does not exist"):
        hexgait.load_robot(tmp_path / "absent.toml")


def test_a_leg_may_override_the_template(tmp_path):
    text = default_robot_path().read_text().replace('name = "RR"\n', 'name = "RR"\ntibia = 0.2\n')
    robot = hexgait.load_robot(_write(tmp_path, text))
    assert robot.legs[LEG_NAMES.index("RR")].tibia == 0.2
    assert robot.legs[LEG_NAMES.index("RM")].tibia == 0.14


@pytest.mark.parametrize("body_height", [0.025, 0.0625, 0.1, 0.15, 0.2])
@pytest.mark.parametrize("foot_radius", [0.30, 0.325, 0.35])
@pytest.mark.parametrize("step_height", [0.025, 0.1])
def test_default_robot_reaches_the_papers_whole_study_range(robot, body_height, foot_radius, step_height):
    """Sec. 4.2-4.4: wave gait at 10 mm/s over body heights 25-200 mm, radii 300-350 mm, steps to 100 mm."""
    parameters = GaitParameters(body_height=body_height, foot_radius=foot_radius, step_height=step_height)
    trajectory = GaitGenerator(robot, parameters).run(cycles=2)
    assert trajectory.stability_margin.min() > 0.0


def test_servo_map_is_validated(tmp_path):
    text = default_robot_path().read_text()
    with pytest.raises(RobotDescriptionError, match=r"servo_ids: \[5\] used by more than one joint"):
        hexgait.load_robot(_write(tmp_path, text.replace("servo_ids = [1, 2, 3, 4]", "servo_ids = [1, 2, 3, 5]")))
    with pytest.raises(RobotDescriptionError, match=r"directions: femur = 2: must be 1 or -1"):
        hexgait.load_robot(_write(tmp_path, text.replace("directions = [1, 1, 1, 1]", "directions = [1, 2, 1, 1]")))
    with pytest.raises(RobotDescriptionError, match=r"zero_ticks: coxa = 5000: must lie within its tick limits"):
        hexgait.load_robot(
            _write(
                tmp_path, text.replace("zero_ticks = [2048, 2048, 2048, 2048]", "zero_ticks = [5000, 2048, 2048, 2048]")
            )
        )


def test_each_leg_may_have_its_own_servo_calibration(tmp_path):
    text = (
        default_robot_path()
        .read_text()
        .replace('name = "LM"\n', 'name = "LM"\nzero_ticks = [2000, 2100, 1990, 2050]\ndirections = [1, -1, -1, 1]\n')
    )
    robot = hexgait.load_robot(_write(tmp_path, text))
    middle = robot.legs[LEG_NAMES.index("LM")]
    assert middle.zero_ticks == (2000, 2100, 1990, 2050) and middle.directions == (1, -1, -1, 1)
    assert robot.legs[LEG_NAMES.index("LF")].zero_ticks == (2048, 2048, 2048, 2048)
    bad = text.replace("zero_ticks = [2000, 2100, 1990, 2050]", "zero_ticks = [2000, 2100, 1990, 4096]")
    with pytest.raises(RobotDescriptionError, match=r"legs LM: zero_ticks: tarsus = 4096: must lie within"):
        hexgait.load_robot(_write(tmp_path, bad))
