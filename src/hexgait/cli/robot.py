"""`hexgait robot`: show a robot description."""

from __future__ import annotations

import argparse
from typing import Any

from hexgait.cli.arguments import add_json_option, add_robot_option
from hexgait.cli.output import emit_json
from hexgait.description import JOINT_NAMES, RobotDescription, load_robot


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser("robot", help="show the robot description (SI units)")
    add_robot_option(parser)
    add_json_option(parser)
    parser.set_defaults(handler=run)


def describe(robot: RobotDescription) -> dict[str, Any]:
    """The description as plain data: metres, kilograms, radians."""
    servo = robot.servo
    return {
        "name": robot.name,
        "source": None if robot.source is None else str(robot.source),
        "provenance": None if robot.provenance is None else str(robot.provenance),
        "mass": robot.mass,
        "body": vars(robot.body),
        "servo": vars(servo),
        "servo_laws": robot.servo_laws,
        "legs": [
            {
                "name": leg.name,
                "mount": vars(leg.mount),
                "coxa": leg.coxa,
                "femur": leg.femur,
                "tibia": leg.tibia,
                "tarsus": leg.tarsus,
                "link_mass": dict(zip(JOINT_NAMES, leg.link_mass, strict=True)),
                "joint_limits": [list(pair) for pair in leg.joint_limits],
            }
            for leg in robot.legs
        ],
    }


def run(args: argparse.Namespace) -> None:
    robot = load_robot(args.robot)
    if args.json:
        emit_json(describe(robot))
        return
    print(f"{robot.name}: {robot.mass:.3f} kg in all ({robot.source})")
    print(f"  body  {robot.body.length} × {robot.body.width} × {robot.body.height} m, {robot.body.mass} kg")
    s = robot.servo
    print(f"  servo {s.model}: {s.torque_limit} N·m, {s.speed_limit:.3f} rad/s, gear {s.gear_ratio:g}:1")
    for law, gains in robot.servo_laws.items():
        print(f"  servo law {law}: " + ", ".join(f"{k} {v:g}" for k, v in gains.items()))
    if robot.provenance is not None:
        print(f"  where every number comes from: {robot.provenance}")
    print("  leg   mount x, y, z (m)        yaw (°)  coxa   femur  tibia  tarsus (m)")
    for leg in robot.legs:
        m = leg.mount
        print(
            f"  {leg.name}    {m.x:+.3f}, {m.y:+.3f}, {m.z:+.3f}   {m.yaw * 57.29577951308232:+7.1f}  "
            f"{leg.coxa:.3f}  {leg.femur:.3f}  {leg.tibia:.3f}  {leg.tarsus:.3f}"
        )
