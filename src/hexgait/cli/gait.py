"""`hexgait gait`: generate the fixed gait and its joint targets, without physics."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from hexgait.cli.arguments import add_json_option, add_robot_option, number, numbers
from hexgait.cli.output import emit_json
from hexgait.description import LEG_NAMES, load_robot
from hexgait.errors import HexgaitError
from hexgait.gait import (
    GAIT_NAMES,
    GaitGenerator,
    GaitParameters,
    GaitTrajectory,
)
from hexgait.kinematics.leg import JOINT_SYMBOLS
from hexgait.scenario import gait_parameters

_DEFAULTS = GaitParameters()


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser("gait", help="generate a gait: contacts, foot targets, joint targets")
    add_gait_options(parser)
    add_robot_option(parser)
    add_json_option(parser)
    parser.add_argument("--plot", metavar="PNG", help="draw the gait diagram and the foot paths to this file")
    parser.set_defaults(handler=run)


def add_gait_options(parser: argparse.ArgumentParser) -> None:
    """The options of every command that runs a gait; read them back with :func:`gait_parameters`."""
    d = _DEFAULTS
    group = parser.add_argument_group("gait (SI units)")
    group.add_argument("--gait", choices=GAIT_NAMES, help="named gait (default wave)")
    group.add_argument("--duty-factor", metavar="B", help="β = s / T in (0, 1) (default: the gait's own)")
    group.add_argument(
        "--phase-offsets",
        metavar="LEG=PHASE,...",
        help="custom gait: each leg's lift-off phase in [0, 1), e.g. LF=0,LM=0.5,...; needs --duty-factor",
    )
    group.add_argument("--cycle-time", metavar="T", help=f"cycle time T, s (default {d.cycle_time})")
    group.add_argument("--speed", metavar="VX[,VY]", help=f"body velocity, m/s (default {d.velocity[0]})")
    group.add_argument("--yaw-rate", metavar="W", help=f"body yaw rate ω_z, rad/s (default {d.yaw_rate})")
    group.add_argument("--body-height", metavar="H", help=f"body underside above ground, m (default {d.body_height})")
    group.add_argument("--foot-radius", metavar="R", help=f"home foot circle radius, m (default {d.foot_radius})")
    group.add_argument("--step-height", metavar="S", help=f"transfer apex height, m (default {d.step_height})")
    group.add_argument("--rate", metavar="F", help=f"control rate f, Hz (default {d.rate})")
    group.add_argument("--solution", type=int, choices=(1, 2), help=f"IK branch (default {d.solution})")
    group.add_argument("--cycles", metavar="N", help="whole gait cycles (default 1)")


def gait_options(args: argparse.Namespace) -> dict[str, Any]:
    """The scenario parameters given by the options of :func:`add_gait_options` (those not given are absent)."""
    params: dict[str, Any] = {name: getattr(args, name) for name in ("gait", "solution") if getattr(args, name)}
    if args.duty_factor is not None:
        params["duty_factor"] = number(args.duty_factor, "duty factor")
    if args.phase_offsets is not None:
        params["phase_offsets"] = args.phase_offsets
    if args.speed is not None:
        speed = numbers(args.speed, (1, 2), "speed")
        params["speed"] = speed[0]
        params["lateral_speed"] = speed[1] if len(speed) == 2 else 0.0
    for option in ("cycle_time", "yaw_rate", "body_height", "foot_radius", "step_height", "rate"):
        text = getattr(args, option)
        if text is not None:
            params[option] = number(text, option.replace("_", " "))
    if args.cycles is not None:
        params["cycles"] = cycles(args)
    return params


def cycles(args: argparse.Namespace) -> int:
    """The --cycles option as a whole number >= 1 (1 when not given)."""
    if args.cycles is None:
        return 1
    value = number(args.cycles, "cycles")
    if value != int(value) or value < 1:
        raise HexgaitError(f"cycles {args.cycles!r}: must be a whole number >= 1")
    return int(value)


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
    robot = load_robot(args.robot)
    parameters = gait_parameters(gait_options(args))
    generator = GaitGenerator(robot, parameters)
    trajectory = generator.run(cycles(args))
    if args.plot:
        from hexgait.plots.gait import plot_gait  # matplotlib only when a plot is asked for

        # the entry from the standing stance and at least one steady cycle, whose foot paths the figure shows
        plot_gait(trajectory if cycles(args) >= 2 else generator.run(2), Path(args.plot))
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
