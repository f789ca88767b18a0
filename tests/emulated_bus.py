"""What the tests that drive the emulated servo bus share: the robot's servo IDs, a homing speed the emulated legs
allow, and the retries a loaded test machine needs. Their modules also use conftest's ``prompt_emulator``."""

FAST_HOMING = 4.0  # rad/s: the emulated legs need not be spared
RETRIES = 5  # a loaded machine answers late now and then


def servo_ids(robot):
    """The robot's servo IDs, leg by leg, joint by joint."""
    return [i for leg in robot.legs for i in leg.servo_ids]
