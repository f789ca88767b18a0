"""A custom controller: the paper's fixed gait, with the body levelled from the IMU.

On a slope the fixed gait keeps the body parallel to the ground. This controller reads the body's pitch from the
IMU each tick and moves every foot target up or down in proportion to its distance along the body's x axis, so
the body turns back toward level. It is a closed-loop controller (it has no plan), so the simulation steps it
every control tick.

    python examples/custom_controller.py
"""

import numpy as np

import hexgait
from hexgait.controllers.base import Command, Controller, Observation
from hexgait.controllers.fixed import FixedGait
from hexgait.gait import GaitParameters
from hexgait.scenario import walk_settings
from hexgait.walk import simulate_walk


class LevelledGait(Controller):
    """The fixed gait, with each foot lowered by x · tan(pitch) · gain (x: the foot along the body's x axis)."""

    def __init__(self, robot: hexgait.RobotDescription, gait: GaitParameters, gain: float = 0.5) -> None:
        self.gait, self.gain = gait, gain
        self.fixed = FixedGait(robot, gait)
        self.generator = self.fixed.generator

    def stance(self) -> Command:
        return self.fixed.stance()

    def reset(self) -> None:
        self.fixed.reset()

    def step(self, observation: Observation) -> Command:
        command = self.fixed.step(observation)
        w, x, y, z = observation.orientation
        pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))  # nose down is positive
        feet = command.feet_body.copy()
        feet[:, 2] -= self.gain * np.tan(pitch) * feet[:, 0]
        q = self.generator.joint_targets(feet, observation.t)
        return Command(q, command.contact, feet)


robot = hexgait.load_robot()
settings = walk_settings({"slope_deg": 15, "servo": "mx106"})
for controller in (FixedGait(robot, settings.gait), LevelledGait(robot, settings.gait)):
    walk = simulate_walk(robot, settings, controller=controller)
    w, x, y, z = walk.recording.body_quat[-1]
    pitch = np.degrees(np.arcsin(2.0 * (w * y - z * x)))
    distance = walk.metrics.distance_m * 1000
    print(f"{type(controller).__name__}: body pitch {pitch:+.1f}° at the end, distance {distance:.1f} mm")
