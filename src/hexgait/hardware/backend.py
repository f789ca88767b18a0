"""The robot's 24 servos in SI units: joint angles in radians out, joint angles, speeds and torques in. The backend
owns the joint–servo map (ticks, directions, zero offsets, limits) and, through the firmware, what differs between
the protocols; the walker only ever speaks radians, seconds and newton-metres to it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hexgait.description import RobotDescription, Servo
from hexgait.errors import HexgaitError
from hexgait.hardware.bus import ServoBus, ServoConfigurationError
from hexgait.hardware.mapping import ServoMap


class MissingServos(HexgaitError):  # noqa: N818 - it is a refusal to start
    """Some expected servos do not answer."""


@dataclass(frozen=True)
class JointState:
    """The joints as their servos report them, in :data:`~hexgait.description.JOINTS` order: ``q`` (rad), ``omega``
    (rad/s), ``tau`` (N·m, estimated from the servos' load or current reading), ``temperature`` (°C), each (24,);
    and ``alarms``, servo ID → the names of its alarms, for servos that report any."""

    q: np.ndarray
    omega: np.ndarray
    tau: np.ndarray
    temperature: np.ndarray
    alarms: dict[int, list[str]]


class DynamixelBackend:
    """The robot's servos on a Dynamixel bus (:class:`~hexgait.hardware.bus.ServoBus`)."""

    def __init__(self, robot: RobotDescription, bus: ServoBus) -> None:
        self.bus = bus
        self.servo: Servo = robot.servo
        self.servos = ServoMap.from_robot(robot)
        self.ids = [int(i) for i in self.servos.ids]

    @property
    def name(self) -> str:
        return f"Dynamixel protocol {self.bus.protocol}"

    def joint_of(self, servo_id: int) -> str:
        return self.servos.joint_of(servo_id)

    def goal_ticks(self, q: np.ndarray) -> np.ndarray:
        """The goal ticks of joint angles (..., 24) rad; any outside the servos' tick limits is refused."""
        return self.servos.to_ticks(q)

    def target_ticks(self, q: np.ndarray) -> np.ndarray:
        """The goal ticks of a controller's targets (24,) rad, each refused unless within its joint's and its
        servo's limits (:meth:`~hexgait.hardware.mapping.ServoMap.targets`)."""
        return self.servos.targets(q)

    def find(self) -> np.ndarray:
        """Ping every servo and read where it is: the joint angles (24,) rad. Missing servos are refused, listing
        those found and those expected."""
        found = self.bus.scan(self.ids)
        missing = [i for i in self.ids if i not in found]
        if missing:
            raise MissingServos(
                f"servos {missing} do not answer ({', '.join(self.joint_of(i) for i in missing)}); "
                f"found {sorted(found)}, expected {self.ids}; nothing was moved"
                + ("" if found else " (is the servo power on, and the baud rate the servos' own?)")
            )
        present = self.servos.to_angles(np.array([found[i].position for i in self.ids]))
        joint = self.servos.outside_joint_limits(present)
        if joint is not None:
            low, high = self.servos.joint_limits[joint]
            servo_id = self.ids[joint]
            raise HexgaitError(
                f"servo {servo_id} ({self.joint_of(servo_id)}) is at {math.degrees(present[joint]):.1f}°, "
                f"outside its joint limits [{math.degrees(low):g}, {math.degrees(high):g}]° (the "
                "description's joint_limits_deg): move the leg within them by hand, or check its zero_ticks and "
                "directions; nothing was moved"
            )
        self.servos.to_ticks(present)  # and within its servo's tick limits
        return present

    def check_goal_ranges(self) -> None:
        """The firmware must accept every goal the description allows: a Sync Write outside its limits is dropped
        without a reply."""
        ranges = self.bus.goal_ranges(self.ids)
        for servo_id, (low, high) in zip(self.ids, self.servos.tick_limits, strict=True):
            firmware, joint = ranges[servo_id], self.joint_of(servo_id)
            if firmware.low is None or firmware.high is None:
                raise ServoConfigurationError(
                    f"servo {servo_id} ({joint}) is in {firmware.mode} ({firmware.source}), which ignores Goal "
                    f"Position: set it to {self.bus.firmware.position_mode} (Dynamixel Wizard); nothing was moved"
                )
            if low < firmware.low or high > firmware.high:
                raise ServoConfigurationError(
                    f"servo {servo_id} ({joint}): the robot description's tick_limits [{low}, {high}] are wider than "
                    f"the firmware's {firmware.source} [{firmware.low}, {firmware.high}] ({firmware.mode}), and the "
                    "servo would drop goals outside them without a word: narrow tick_limits in the robot "
                    "description or widen the firmware's limits (Dynamixel Wizard); nothing was moved"
                )

    def shorten_return_delay(self) -> str | None:
        """Return Delay Time 0 (the factory 500 µs per servo cost 12 ms in every state read of 24 servos); a line
        for the user when something was changed, or refused."""
        name = "return_delay_time"
        slow = {i: row[name] for i, row in self.bus.read_items(self.ids, (name,)).items() if row[name]}
        if not slow:
            return None
        self.bus.sync_write(name, dict.fromkeys(slow, 0))
        kept = [i for i, row in self.bus.read_items(list(slow), (name,)).items() if row[name]]
        line = (
            f"Return Delay Time set to 0 on {len(slow) - len(kept)} servo(s) (it was up to {max(slow.values()) * 2} µs)"
        )
        if kept:
            line += f"; servos {kept} refused it (their EEPROM is locked: torque on in 2.0, Lock in 1.0)"
        return line

    def read(self, wait: float | None = None) -> JointState:
        """The joints' state in SI units, and the alarms the servos report; ``wait`` as for
        :meth:`~hexgait.hardware.bus.ServoBus.read_state`."""
        state = self.bus.read_state(self.ids, wait)
        directions = self.servos.directions
        torque = np.array([self.bus.firmware.torque(load, self.servo) for load in state.load])
        return JointState(
            q=self.servos.to_angles(state.position),
            omega=state.speed * directions,
            tau=torque * directions,
            temperature=state.temperature.astype(float),
            alarms=state.alarms,
        )

    def send(self, ticks: np.ndarray) -> None:
        """One Sync Write of the 24 goal positions (ticks from :meth:`goal_ticks`)."""
        self.bus.sync_write("goal_position", dict(zip(self.ids, ticks, strict=True)))

    def set_torque(self, enabled: bool) -> None:
        self.bus.set_torque(self.ids, enabled)

    def torque(self, wait: float | None = None) -> dict[int, bool]:
        """Torque Enable of the servos that answer."""
        return self.bus.torque(self.ids, wait)
