"""The browser viewer's server on the command line: its options, and `hexgait walk --serve`'s live view."""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
import webbrowser
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from hexgait.description import RobotDescription
from hexgait.errors import HexgaitError
from hexgait.settings import WalkSettings

_VISER_HELP = "the viewer needs viser: pip install 'hexgait[viewer]'"


def add_server_options(parser: argparse.ArgumentParser) -> None:
    """The viewer server's options: --host, --port, --no-browser."""
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine)")
    parser.add_argument("--port", default="8080", metavar="P", help="port to listen on, 0 for any free one (8080)")
    parser.add_argument("--no-browser", action="store_true", help="do not open the page in a web browser")


def add_live_options(parser: argparse.ArgumentParser) -> None:
    """`walk --serve` and the server's options."""
    parser.add_argument("--serve", action="store_true", help="show the walk live in the browser viewer; Ctrl+C ends it")
    add_server_options(parser)


class LiveView:
    """`walk --serve`: a server shown the walk as it is simulated (the ``with`` block), then kept serving."""

    def __init__(self, args: argparse.Namespace, robot: RobotDescription, settings: WalkSettings) -> None:
        from hexgait.viewer.live import LiveWalk

        self._server = start_server(args, robot, settings, f"live walk: {settings.gait.pattern.name} gait")
        self._live = LiveWalk(self._server, robot, settings)
        announce(self._server, args)

    @property
    def live(self) -> Any:
        """The :class:`~hexgait.viewer.live.LiveWalk` the simulation feeds (its ``on_chunk`` and ``chunk_ticks``)."""
        return self._live

    def serve_until_interrupted(self) -> None:
        url = self._server.url
        serve_until_interrupted(
            self._server, lambda: print(f"walk done; still serving at {url} (Ctrl+C to stop)", flush=True)
        )

    def close(self) -> None:
        self._server.close()


@contextmanager
def live_view(args: argparse.Namespace, robot: RobotDescription, settings: WalkSettings) -> Iterator[LiveView | None]:
    """With ``--serve``, a :class:`LiveView` fed by the simulation run in the block; else nothing."""
    if not args.serve:
        yield None
        return
    require_viser()
    view = LiveView(args, robot, settings)
    try:
        yield view
    except KeyboardInterrupt:
        view.close()
        print("walk interrupted; viewer stopped", file=sys.stderr)
        raise SystemExit(130) from None
    except BaseException:
        view.close()
        raise


def start_server(args: argparse.Namespace, robot: RobotDescription, settings: WalkSettings, title: str) -> Any:
    """The viewer server the options ask for (not yet announced: see :func:`announce`)."""
    from hexgait.cli.arguments import whole_number
    from hexgait.viewer.server import ViewerServer

    return ViewerServer(robot, settings.terrain, title, host=args.host, port=whole_number(args.port, "--port"))


def announce(server: Any, args: argparse.Namespace) -> None:
    """Say where the viewer is, and open it in a browser unless --no-browser."""
    print(f"viewer at {server.url} (Ctrl+C to stop)", flush=True)
    if not args.no_browser:
        webbrowser.open(server.url)


def serve_until_interrupted(server: Any, prepare: Callable[[], None] | None = None) -> None:
    """Run ``prepare`` (showing the walk, then announcing it), serve until Ctrl+C, then close the server."""
    try:
        if prepare is not None:
            prepare()
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        print("viewer stopped", file=sys.stderr)
    finally:
        server.close()


def require_viser() -> None:
    if importlib.util.find_spec("viser") is None:
        raise HexgaitError(_VISER_HELP)
