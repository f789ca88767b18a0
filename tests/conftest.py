import sys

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


@pytest.fixture
def prompt_emulator():
    """The SDK waits for a reply in a busy loop, and an in-process emulator's (and its physics') threads need the GIL
    to answer: hand it over every 0.5 ms instead of 5 ms, as `hexgait hw emulate` does, so that the emulator answers
    as promptly as servos do."""
    interval = sys.getswitchinterval()
    sys.setswitchinterval(0.0005)
    yield
    sys.setswitchinterval(interval)
