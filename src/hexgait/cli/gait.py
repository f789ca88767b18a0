"""`hexgait gait`: generate the fixed gait and its joint targets, without physics."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from hexgait.cli.arguments import add_json_option, add_robot_option
from hexgait.cli.options import add_parameter_options, parameter_options
from hexgait.cli.output import emit_json
from hexgait.cli.paths import FIGURE, output_file
from hexgait.description import LEG_NAMES, load_robot
from hexgait.gait import GaitGenerator, GaitTrajectory
from hexgait.kinematics.leg import JOINT_SYMBOLS
from hexgait.scenario import gait_parameters


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser("gait", help="generate a gait: contacts, foot targets, joint targets")
    add_gait_options(parser)
    add_robot_option(parser)
    add_json_option(parser)
    parser.add_argument("--plot", metavar="PNG", help="draw the gait diagram and the foot paths to this file")
    parser.set_defaults(handler=run)


def add_gait_options(parser: argparse.ArgumentParser) -> None:
    """The options of every command that runs a gait; read them back with :func:`gait_options`."""
    add_parameter_options(parser, "gait")


def gait_options(args: argparse.Namespace) -> dict[str, Any]:
    """The scenario parameters given by the options of :func:`add_gait_options` (those not given are absent)."""
    return parameter_options(args, "gait")


def cycles(args: argparse.Namespace) -> int:
    """The --cycles option (1 when not given)."""
    return int(gait_options(args).get("cycles", 1))


def trajectory_summary(trajectory: GaitTrajectory) -> dict[str, Any]:
    """The JSON document of `hexgait gait --json`."""
    p = trajectory.parameters
    return {
        "rate_hz": p.rate,
        "gait": p.pattern.name,
        "duty_factor": p.pattern.duty_factor,
        "cycle_time_s": p.cycle_time,
        "support_s": p.support_ticks / p.rate,
        "transfer_s": p.transfer_ticks / p.rate,
        "legs": list(LEG_NAMES),
        "samples": [
            {"t": t, "contact": c, "feet_body": f, "q": q}
            for t, c, f, q in zip(trajectory.t, trajectory.contact, trajectory.feet_body, trajectory.q, strict=True)
        ],
        "stability_margin_min": float(trajectory.stability_margin.min()),
    }


def run(args: argparse.Namespace) -> None:
    plot = output_file(args.plot, "--plot", FIGURE) if args.plot else None
    robot = load_robot(args.robot)
    parameters = gait_parameters(gait_options(args))
    generator = GaitGenerator(robot, parameters)
    trajectory = generator.run(cycles(args))
    if plot is not None:
        from hexgait.plots.gait import plot_gait  # matplotlib only when a plot is asked for

        # the entry from the standing stance and at least one steady cycle, whose foot paths the figure shows
        plot_gait(trajectory if cycles(args) >= 2 else generator.run(2), plot)
    if args.json:
        emit_json(trajectory_summary(trajectory))
        return
    print_summary(trajectory)
    if args.plot:
        print(f"plot written to {args.plot}")


def print_summary(trajectory: GaitTrajectory) -> None:
    p = trajectory.parameters
    stroke = np.linalg.norm(np.asarray(p.velocity)) * p.support_ticks / p.rate
    q_low, q_high = np.degrees(trajectory.q.min(axis=(0, 1))), np.degrees(trajectory.q.max(axis=(0, 1)))
    air = (~trajectory.contact).sum(axis=1)
    print(
        f"gait {p.pattern.name}: β = {p.pattern.duty_factor:.4f}, T = {p.cycle_time:g} s "
        f"(support s = {p.support_ticks / p.rate:g} s, transfer t = {p.transfer_ticks / p.rate:g} s, Eq. 14)"
    )
    print(f"  {len(trajectory.t)} ticks at {p.rate:g} Hz; legs in the air: {air.min()} to {air.max()}")
    print(f"  speed {fmt_speed(p.velocity)} m/s, yaw rate {p.yaw_rate:g} rad/s, stroke {stroke * 1000:.1f} mm")
    print(
        f"  body height {p.body_height * 1000:.1f} mm, foot radius {p.foot_radius * 1000:.1f} mm, "
        f"step height {p.step_height * 1000:.1f} mm"
    )
    print(f"  static stability margin: min {trajectory.stability_margin.min() * 1000:.1f} mm")
    for k, name in enumerate(JOINT_SYMBOLS):
        print(f"  {name:<10} {q_low[k]:+7.1f}° … {q_high[k]:+7.1f}°")


def fmt_speed(velocity: tuple[float, float]) -> str:
    return f"({velocity[0]:g}, {velocity[1]:g})"
