"""`hexgait walk` and `hexgait model`: the physics walk, and the model it runs on."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from hexgait.cli.arguments import add_json_option, add_robot_option
from hexgait.cli.gait import add_gait_options, gait_options
from hexgait.cli.options import add_parameter_options, parameter_options
from hexgait.cli.output import emit_json
from hexgait.cli.paths import FIGURE, RECORDING, VIDEO, output_file
from hexgait.cli.serve import add_live_options, live_view
from hexgait.controllers.fixed import FixedGait
from hexgait.description import load_robot
from hexgait.errors import HexgaitError
from hexgait.gait import GaitParameters
from hexgait.parameters import in_group
from hexgait.scenario import effective_parameters, walk_settings

if TYPE_CHECKING:
    from hexgait.walk import WalkResult


def register(commands: argparse._SubParsersAction) -> None:
    walk = commands.add_parser("walk", help="simulate the gait in MuJoCo and measure it")
    add_gait_options(walk)
    add_physics_options(walk)
    add_measurement_options(walk)
    walk.add_argument("--record", metavar="FILE.npz", help="save the time series (see docs/physics.md)")
    walk.add_argument("--video", metavar="FILE.mp4", help="render the walk off-screen, camera following the robot")
    walk.add_argument("--plot", metavar="PNG", help="plot power, torques and the body path")
    walk.add_argument("--view", action="store_true", help="replay the walk in MuJoCo's viewer (needs a display)")
    add_live_options(walk)
    add_robot_option(walk)
    add_json_option(walk)
    walk.set_defaults(handler=run_walk)

    model = commands.add_parser("model", help="build the MuJoCo model of the robot on a terrain")
    add_physics_options(model)
    model.add_argument("--export", metavar="FILE.xml", required=True, help="write the scene as MJCF")
    add_robot_option(model)
    model.set_defaults(handler=run_model)


def add_physics_options(parser: argparse.ArgumentParser) -> None:
    """Options of every command that builds the physics; read back by :func:`physics_options`."""
    add_parameter_options(parser, "physics")


def physics_options(args: argparse.Namespace) -> dict[str, Any]:
    """The scenario parameters given by the options of :func:`add_physics_options`."""
    return parameter_options(args, "physics")


def add_measurement_options(parser: argparse.ArgumentParser, duration: bool = True, warmup_default: int = 0) -> None:
    """The measured window: warm-up cycles before it and, optionally, its duration; read by
    :func:`measurement_options`. ``warmup_default`` is the command's own default (the paper's protocol is 0)."""
    only = ("warmup_cycles", "duration") if duration else ("warmup_cycles",)
    defaults = {"warmup_cycles": warmup_default} if warmup_default else None
    add_parameter_options(parser, "window", only=only, defaults=defaults)


def measurement_options(args: argparse.Namespace) -> dict[str, Any]:
    """The scenario parameters given by the options of :func:`add_measurement_options`."""
    return parameter_options(args, "window")


def walk_options(args: argparse.Namespace) -> dict[str, Any]:
    """The scenario parameters given by every option of `hexgait walk`."""
    return {**gait_options(args), **physics_options(args), **measurement_options(args)}


def run_walk(args: argparse.Namespace) -> None:
    record = output_file(args.record, "--record", RECORDING) if args.record else None
    plot = output_file(args.plot, "--plot", FIGURE) if args.plot else None
    video = output_file(args.video, "--video", VIDEO) if args.video else None
    robot = load_robot(args.robot)
    settings = walk_settings(walk_options(args))
    if (
        args.view
        and sys.platform.startswith("linux")
        and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    ):
        raise HexgaitError("--view opens MuJoCo's viewer and needs a display; use --video FILE.mp4 without one")
    if args.video:
        from hexgait.physics.video import check_offscreen_gl

        check_offscreen_gl()  # before the physics, not after it
    from hexgait.walk import simulate_walk

    with live_view(args, robot, settings) as live:  # --serve: the browser viewer, fed as the walk is simulated
        feed = {} if live is None else {"on_chunk": live.live.on_chunk, "chunk_ticks": live.live.chunk_ticks}
        result = simulate_walk(robot, settings, progress=_progress("simulating"), **feed)
    if record is not None:
        from hexgait.recording import save_recording

        meta = {"settings": effective_parameters(walk_options(args)), "metrics": result.summary()}
        save_recording(result.recording, record, robot, meta)
    if plot is not None:
        from hexgait.plots.walk import plot_walk

        plot_walk(result, plot)
    if video is not None:
        from hexgait.physics.video import render_video

        rendering = _progress("rendering", off_terminal=True)
        frames = render_video(result.scene, result.recording, video, progress=rendering)
    if args.json:
        emit_json(result.summary())
    else:
        print_metrics(result)
        for option, what in ((args.record, "recording"), (args.plot, "plot")):
            if option:
                print(f"{what} written to {option}")
        if args.video:
            print(f"video written to {args.video} ({frames} frames)")
    if args.view:
        from hexgait.physics.viewer import view

        view(result.scene, result.recording)
    if live is not None:
        live.serve_until_interrupted()


def run_model(args: argparse.Namespace) -> None:
    formats = {".xml": "MJCF", ".mjcf": "MJCF", ".urdf": "URDF"}
    path = output_file(args.export, "--export", tuple(formats))  # the format follows the extension
    export_format = formats[path.suffix.lower()]
    robot = load_robot(args.robot)
    if export_format == "URDF":  # the robot alone: terrain, servo law and timestep belong to the MuJoCo scene
        from hexgait.urdf import write_urdf

        given = [(p.option, getattr(args, p.name)) for p in in_group("physics") if getattr(args, p.name) is not None]
        if given:
            option, text = given[0]
            raise HexgaitError(
                f"{option} {text!r} describes the MuJoCo scene; a URDF export holds only the robot (export a .xml "
                "for the scene)"
            )

        write_urdf(robot, path)
        print(f"{path}: URDF, base_link and {len(robot.legs)} legs with foot frames, mass {robot.mass:.3f} kg")
        return
    from hexgait.physics.model import build_scene
    from hexgait.physics.simulation import standing_keyframe

    settings = walk_settings(physics_options(args))
    scene = build_scene(robot, settings.terrain, settings.servo, settings.friction, settings.physics_timestep)
    stance = FixedGait(robot, GaitParameters()).stance()
    scene.export(path, keyframe=standing_keyframe(scene, stance, settings.heading))
    m = scene.model
    print(
        f"{path}: {m.nbody} bodies, {m.njnt} joints, {m.nu} actuators ({settings.servo}), keyframe 'stand', "
        f"{m.ngeom} geoms, {m.nsensor} sensors, mass {robot.mass:.3f} kg, terrain {settings.terrain.spec}"
    )


def print_metrics(result: WalkResult) -> None:
    m = result.metrics
    s = result.settings
    cot = "n/a (no progress)" if m.cost_of_transport is None else f"{m.cost_of_transport:.2f}"
    ecot = "n/a" if m.electrical_cost_of_transport is None else f"{m.electrical_cost_of_transport:.1f}"
    print(
        f"walk: {s.gait.pattern.name} gait on {s.terrain.spec}, servo {s.servo}, controller {s.controller}, "
        f"μ = {s.friction:g}, "
        f"{m.measured_time_s:g} s measured"
    )
    print(f"  sum of RMS motor powers  {m.sum_rms_power_w:9.3f} W   (the paper's metric)")
    print(f"  mechanical energy        {m.energy_j:9.3f} J   positive work {m.positive_work_j:.3f} J")
    print(f"  electrical energy        {m.electrical_energy_j:9.3f} J   cost of transport {cot} (electrical {ecot})")
    print(
        f"  distance                 {m.distance_m * 1000:9.1f} mm  lateral {m.lateral_deviation_m * 1000:.1f} mm, "
        f"heading change {m.heading_change_deg:.2f}°, mean speed {m.mean_speed_mps * 1000:.2f} mm/s"
    )
    progress = "n/a (no travel commanded)" if m.progress is None else f"{m.progress:.1%}"
    print(
        f"  progress                 {progress:>9} of {m.commanded_distance_m * 1000:.1f} mm commanded, "
        f"heading error {m.heading_error_deg:.2f}°, roll range {m.roll_range_deg:.2f}°, "
        f"pitch range {m.pitch_range_deg:.2f}°"
    )
    print(
        f"  peak torque              {m.peak_torque_nm:9.3f} N·m saturated {m.torque_saturation_fraction:.1%} "
        "of samples"
    )
    if m.min_stability_margin_m is None:
        ticks = round(m.measured_time_s * s.gait.rate)
        print(
            f"  min stability margin           n/a    (no foot carried load at {m.unsupported_ticks} of {ticks} ticks)"
        )
    else:
        print(f"  min stability margin     {m.min_stability_margin_m * 1000:9.1f} mm")
    print(
        f"  fell {m.fell}, slipped {m.slipped} (largest slide {m.max_slip_m * 1000:.1f} mm), "
        f"self-collisions {m.collisions}"
    )
    run = result.statistics
    print(
        f"  {run.physics_steps} physics steps, {run.sim_time_s:g} s simulated in {run.wall_time_s:.2f} s "
        f"(real-time factor {run.real_time_factor:.0f})"
    )


def _progress(what: str, off_terminal: bool = False) -> Callable[[float], None] | None:
    """A progress display on standard error: a line redrawn in place on a terminal, else (with ``off_terminal``) a
    line every 10 %; both end their line when the work is done."""
    terminal = sys.stderr.isatty()
    if not (terminal or off_terminal):
        return None
    shown = [-1]  # the last tenth printed, off a terminal

    def show(fraction: float) -> None:
        if terminal:
            sys.stderr.write(f"\r{what} {fraction:6.1%}" + ("\n" if fraction >= 1.0 else ""))
        elif int(fraction * 10) > shown[0]:
            shown[0] = int(fraction * 10)
            sys.stderr.write(f"{what}: {fraction:.0%}\n")
        sys.stderr.flush()

    return show
