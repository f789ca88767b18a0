import pytest

import hexgait
import hexgait.physics  # before any test imports mujoco itself: hexgait picks MuJoCo's GL backend
from hexgait.kinematics import LegGeometry


@pytest.fixture(scope="session")
def robot() -> hexgait.RobotDescription:
    return hexgait.load_robot()


@pytest.fixture(scope="session")
def geometry(robot) -> LegGeometry:
    return LegGeometry.from_robot(robot)
