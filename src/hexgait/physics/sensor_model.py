"""The robot's sensors as a controller gets them: late, noisy, and (without foot sensors) foot forces estimated from
the joint torques — what the real robot's MX-106 servos and IMU would tell it.

``sensor_delay`` d: every reading is d old (a whole number of physics steps; the simulation keeps the recent
rows of ``sensordata``). ``sensor_noise`` k: Gaussian noise of k times each sensor's nominal standard deviation
(:data:`NOMINAL_NOISE`), drawn from a generator seeded by ``sensor_seed``. ``sensing`` ``estimated``: each foot's
normal force is the vertical (from the IMU) of the force :func:`~hexgait.kinematics.statics.estimated_foot_forces`
finds in the (delayed, noisy) joint angles and torques; ``joints``: the same without the IMU (no orientation, no
angular rate; the estimate takes the body's z for the vertical), what the servo bus alone tells ``hexgait hw walk``;
``ideal``: the feet's touch sensors.
"""

from __future__ import annotations

from collections import deque
from dataclasses import replace

import numpy as np

from hexgait.controllers.base import Observation
from hexgait.description import RobotDescription
from hexgait.kinematics import LegGeometry, MassModel, leg_vectors_to_body
from hexgait.kinematics.rotation import quaternion_matrix
from hexgait.kinematics.statics import estimated_foot_forces, gravity_in_legs
from hexgait.physics.model import Scene
from hexgait.physics.sensing import observation
from hexgait.settings import WalkSettings, whole_ticks

NOMINAL_NOISE = {
    "q": 2 * np.pi / 4096,  # rad: one tick of the MX-106's encoder
    "omega": 0.02,  # rad/s
    "tau": 0.05,  # N·m: the MX-106's load reading, about 1 % of its stall torque
    "foot_force": 0.5,  # N
    "orientation": 0.005,  # rad, about each axis
    "angular_rate": 0.01,  # rad/s
}
"""Each sensor's standard deviation at ``sensor_noise`` 1."""


class SensorModel:
    """The readings of a scene's sensors, as the settings say a controller gets them."""

    def __init__(self, robot: RobotDescription, scene: Scene, settings: WalkSettings) -> None:
        self.scene, self.rate = scene, settings.gait.rate
        self.estimated, self.imu = settings.estimates_foot_forces, settings.senses_imu
        self.noise = settings.sensor_noise
        delay = whole_ticks(
            settings.sensor_delay / settings.physics_timestep,
            f"sensor delay {settings.sensor_delay:g} s over timestep {settings.physics_timestep:g} s",
        )
        self.rows: deque[np.ndarray] = deque(maxlen=delay + 1)
        self.random = np.random.default_rng(settings.sensor_seed)
        self.geometry, self.masses = LegGeometry.from_robot(robot), MassModel.from_robot(robot)

    def record(self, sensordata: np.ndarray) -> None:
        """Take the sensordata of some physics steps, (steps, nsensordata), oldest first."""
        self.rows.extend(sensordata[-(self.rows.maxlen or 1) :])

    def observe(self, tick: int) -> Observation:
        """What the controller is told at ``tick``: the reading of the delay's age (the oldest kept, at the very
        start), with noise, and the estimated foot forces and no IMU in those modes."""
        seen = observation(self.scene, self.rows[0], tick, self.rate)
        if self.noise > 0.0:
            seen = self._noisy(seen)
        if not self.imu:
            seen = replace(seen, orientation=None, angular_rate=None)
        if self.estimated:
            seen = replace(seen, foot_force=self._estimated_normal_forces(seen))
        return seen

    def _noisy(self, seen: Observation) -> Observation:
        def noise(name: str, shape: tuple[int, ...]) -> np.ndarray:
            return self.random.normal(0.0, self.noise * NOMINAL_NOISE[name], shape)

        assert seen.foot_force is not None and seen.orientation is not None and seen.angular_rate is not None
        return replace(
            seen,
            q=seen.q + noise("q", (6, 4)),
            omega=seen.omega + noise("omega", (6, 4)),
            tau=seen.tau + noise("tau", (6, 4)),
            foot_force=seen.foot_force + noise("foot_force", (6,)),
            orientation=_turned(seen.orientation, noise("orientation", (3,))),
            angular_rate=seen.angular_rate + noise("angular_rate", (3,)),
        )

    def _estimated_normal_forces(self, seen: Observation) -> np.ndarray:
        """The upward part of each foot's force estimated from the joint torques, N."""
        gravity = gravity_in_legs(seen.orientation, self.geometry)
        forces = estimated_foot_forces(seen.q, seen.tau, gravity, self.geometry, self.masses)
        body = leg_vectors_to_body(forces, self.geometry)
        up = np.array([0.0, 0.0, 1.0]) if seen.orientation is None else quaternion_matrix(seen.orientation)[2]
        return body @ up


def _turned(quat: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """``quat`` (w, x, y, z) turned by the small rotation vector ``angles`` (body frame, rad), normalised."""
    w, x, y, z = quat
    a, b, c = angles / 2.0
    turned = np.array(
        [w - x * a - y * b - z * c, x + w * a + y * c - z * b, y + w * b + z * a - x * c, z + w * c + x * b - y * a]
    )
    return turned / np.linalg.norm(turned)
