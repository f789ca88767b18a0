"""`hexgait ik` and `hexgait fk`: one leg's kinematics from the command line."""

from __future__ import annotations

import argparse

import numpy as np

from hexgait.cli.arguments import add_json_option, add_robot_option, numbers
from hexgait.cli.output import emit_json, fmt
from hexgait.description import LEG_NAMES, load_robot
from hexgait.errors import JointLimitError
from hexgait.kinematics import (
    LegGeometry,
    body_to_leg,
    forward_kinematics,
    inverse_kinematics,
    leg_to_body,
)
from hexgait.kinematics.leg import JOINT_SYMBOLS


def register(commands: argparse._SubParsersAction) -> None:
    ik = commands.add_parser("ik", help="joint angles (rad) that put a foot on a point (m)")
    ik.add_argument("points", nargs="+", metavar="X,Y,Z", help="foot targets in metres")
    ik.add_argument("--solution", type=int, choices=(1, 2), default=1, help="1 knee up (paper), 2 knee down")
    _leg_and_frame(ik)
    ik.set_defaults(handler=run_ik)

    fk = commands.add_parser("fk", help="foot position (m) for joint angles (rad)")
    fk.add_argument("angles", metavar="Q1,Q2,Q3,Q4", help="joint angles in radians")
    _leg_and_frame(fk)
    fk.set_defaults(handler=run_fk)


def _leg_and_frame(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--leg", default="LF", choices=LEG_NAMES, help="which leg (default LF)")
    parser.add_argument(
        "--frame", default="leg", choices=("leg", "body"), help="frame of the point (default: the leg's)"
    )
    add_robot_option(parser)
    add_json_option(parser)


def run_ik(args: argparse.Namespace) -> None:
    geometry = LegGeometry.from_robot(load_robot(args.robot))
    leg = geometry.indices(args.leg)
    points = np.array([numbers(text, 3, "point") for text in args.points])
    in_leg = body_to_leg(points, geometry, leg) if args.frame == "body" else points
    q = inverse_kinematics(in_leg, geometry, leg, solution=args.solution)
    results = [{"point": p, "q": angles} for p, angles in zip(points, q, strict=True)]
    if args.json:
        emit_json(results)
        return
    for r in results:
        print(f"{args.leg} {args.frame} {fmt(r['point'])} m  ->  q = {fmt(r['q'])} rad")


def run_fk(args: argparse.Namespace) -> None:
    geometry = LegGeometry.from_robot(load_robot(args.robot))
    leg = geometry.indices(args.leg)
    q = np.array(numbers(args.angles, 4, "joint angles"))
    limits = geometry.limits[leg]
    for k, (angle, (low, high)) in enumerate(zip(q, limits, strict=True)):
        if not low <= angle <= high:
            raise JointLimitError(
                f"leg {args.leg}: {JOINT_SYMBOLS[k]} = {angle:.4f} rad is outside its limits "
                f"[{low:.4f}, {high:.4f}] rad"
            )
    point = forward_kinematics(q, geometry, leg)
    if args.frame == "body":
        point = leg_to_body(point, geometry, leg)
    if args.json:
        emit_json({"point": point})
        return
    print(f"{args.leg} q = {fmt(q)} rad  ->  {args.frame} {fmt(point)} m")
