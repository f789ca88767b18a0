"""`hexgait view` and `hexgait replay`: a recording in the browser viewer, or as a video and a figure, without
re-simulating it."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from hexgait.cli.serve import add_server_options, announce, require_viser, serve_until_interrupted, start_server
from hexgait.errors import HexgaitError
from hexgait.replay import RecordedWalk, read_recording


def register(commands: argparse._SubParsersAction) -> None:
    view = commands.add_parser("view", help="replay a recording (simulated or hardware) in a browser viewer")
    view.add_argument("file", metavar="FILE.npz", help="a recording written by --record")
    add_server_options(view)
    view.add_argument("--html", metavar="FILE.html", help="write a self-contained page of it instead of serving it")
    view.set_defaults(handler=run_view)

    replay = commands.add_parser("replay", help="render a recording's video or figure without re-simulating it")
    replay.add_argument("file", metavar="FILE.npz", help="a recording written by --record")
    replay.add_argument("--video", metavar="FILE.mp4", help="render it off-screen, camera following the robot")
    replay.add_argument("--plot", metavar="PNG", help="plot power, torques, foot forces and the body path")
    replay.set_defaults(handler=run_replay)


def run_view(args: argparse.Namespace) -> None:
    require_viser()
    walk = read_recording(Path(args.file))
    from hexgait.viewer.frames import walk_frames

    frames = walk_frames(walk)
    if args.html:
        from hexgait.viewer.page import write_page

        size = write_page(
            walk.robot, walk.settings.terrain, frames, Path(args.html), recording_title(walk), _progress("page")
        )
        print(f"page written to {args.html} ({size / 1e6:.1f} MB, {len(frames)} frames): opens without a server")
        return
    server = start_server(args, walk.robot, walk.settings, recording_title(walk))

    def prepare() -> None:
        server.show(frames, summary=recording_summary(walk))
        announce(server, args)

    serve_until_interrupted(server, prepare)


def run_replay(args: argparse.Namespace) -> None:
    if not (args.video or args.plot):
        raise HexgaitError("replay what? give --video FILE.mp4 and/or --plot FILE.png")
    walk = read_recording(Path(args.file))
    if args.plot:
        from hexgait.replay import replay_plot

        replay_plot(walk, Path(args.plot))
        print(f"plot written to {args.plot}")
    if args.video:
        from hexgait.replay import replay_video

        frames = replay_video(walk, Path(args.video), progress=_progress("rendering"))
        print(f"video written to {args.video} ({frames} frames)")


def recording_title(walk: RecordedWalk) -> str:
    settings = walk.settings
    return f"{walk.path.name}: {walk.recording.source}, {settings.gait.pattern.name} gait on {settings.terrain.spec}"


def recording_summary(walk: RecordedWalk) -> str:
    """The page's heading: what the recording is, and its metrics where it has them."""
    lines = [f"**{recording_title(walk)}**"]
    metrics = walk.meta.get("metrics") or {}
    if "sum_rms_power_w" in metrics:
        lines.append(
            f"Σ RMS power {metrics['sum_rms_power_w']:.3f} W · distance {metrics['distance_m'] * 1000:.1f} mm · "
            f"fell {metrics['fell']} · slipped {metrics['slipped']}"
        )
    if not walk.simulated:
        lines.append("hardware log: body held at its standing height; contacts are the planned support phases")
    lines.append(
        "feet orange on the ground, red arrows their normal ground force, magenta the centre of mass, "
        "green the support polygon"
    )
    return "\n\n".join(lines)


def _progress(what: str) -> Any:
    from hexgait.cli.walk import _progress as progress

    return progress(what, off_terminal=True)
