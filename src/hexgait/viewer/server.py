"""The viewer's local web server (viser): the walk in 3-D, a timeline with play/pause, speed and scrubbing, and
the torque and power traces with a cursor at the time shown.

It binds to 127.0.0.1 unless given another host, refuses a port in use (viser itself would quietly take the next
one), and acts on nothing a client sends but the timeline's controls: viser carries GUI values, never code.
"""

from __future__ import annotations

import contextlib
import io
import socket
import threading
import time
from typing import Any

import numpy as np

from hexgait.description import RobotDescription
from hexgait.errors import HexgaitError
from hexgait.terrain import Terrain
from hexgait.viewer.frames import FPS, Frames
from hexgait.viewer.ground import MARGIN
from hexgait.viewer.scene import RobotScene
from hexgait.viewer.traces import TRACES, UPLOT_SCALES, uplot_data, uplot_series

HOST = "127.0.0.1"
SPEEDS = ("0.25x", "0.5x", "1x", "2x", "4x")


def check_port(host: str, port: int) -> None:
    """Refuse, as a user's mistake, a port that is in use or an address that cannot be bound."""
    if not 0 <= port <= 65535:
        raise HexgaitError(f"--port {port}: must be between 0 (any free port) and 65535")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise HexgaitError(f"--host {host!r}: not an address of this machine ({exc.strerror})") from None
    family, _, _, _, address = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server binds: a closed port is free
        try:
            probe.bind(address)
        except OSError as exc:
            raise HexgaitError(
                f"port {port} on {host} is not available ({exc.strerror}); choose another with --port"
            ) from None


class ViewerServer:
    """A walk served at :attr:`url`: :meth:`show` gives it its frames (again, longer, for a live walk)."""

    def __init__(
        self, robot: RobotDescription, terrain: Terrain, title: str, host: str = HOST, port: int = 8080
    ) -> None:
        import viser

        check_port(host, port)
        with contextlib.redirect_stdout(io.StringIO()):  # viser's banner: the command line prints the URL
            self._server = viser.ViserServer(host=host, port=port, label=title, verbose=False)
        _no_sharing(self._server)
        if port and self._server.get_port() != port:  # taken between the check and the bind
            self._server.stop()
            raise HexgaitError(f"port {port} on {host} is not available; choose another with --port")
        self.host, self.port = host, self._server.get_port()
        self._robot, self._terrain = robot, terrain
        self._lock = threading.RLock()
        self._frames: Frames | None = None
        self._scene: RobotScene | None = None
        self._playing = False
        self._following = False  # a live walk: play on to each new frame as it arrives
        self._server.scene.set_up_direction("+z")
        gui = self._server.gui
        gui.configure_theme(show_share_button=False, control_width="large")
        self._summary = gui.add_markdown(f"**{title}**")
        self._time = gui.add_slider("time (s)", min=0.0, max=1.0, step=1.0 / FPS, initial_value=0.0)
        self._play = gui.add_button("play")
        self._speed = gui.add_dropdown("speed", SPEEDS, initial_value="1x")
        self._charts: dict[str, Any] = {}
        self._time.on_update(lambda _: self._seek(self._time.value))
        self._play.on_click(lambda _: self._toggle())
        self._closing = threading.Event()
        self._player = threading.Thread(target=self._run, name="hexgait-viewer-player", daemon=True)
        self._player.start()

    @property
    def url(self) -> str:
        shown = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{shown}:{self.port}"

    @property
    def time(self) -> float:
        """The time shown, s."""
        return float(self._time.value)

    def show(self, frames: Frames, summary: str | None = None, live: bool = False, margin: float = MARGIN) -> None:
        """Show ``frames``; the scene is built with the first frames (the ground ``margin`` m around them), later
        ones (a live walk's, ``live``: played as they come) extend it."""
        with self._lock:
            first = self._frames is None
            self._frames = frames
            if self._scene is None:
                self._scene = RobotScene(self._server.scene, self._robot, self._terrain, frames, margin)
                self._place_camera(frames)
            if summary is not None:
                self._summary.content = summary
            self._time.min, self._time.max = float(frames.t[0]), float(max(frames.t[-1], frames.t[0] + 1.0 / FPS))
            if first or not self._charts:
                for name, label in TRACES.items():
                    self._charts[name] = self._server.gui.add_uplot(
                        uplot_data(frames, name, 0), uplot_series(), title=label, aspect=1.6, scales=UPLOT_SCALES
                    )
            if live and (first or self._following):
                self._following = True
                self._playing = True
                self._play.label = "pause"
            self._seek(self._time.value if not first else float(frames.t[0]))

    def play(self) -> None:
        """Start playing from the time shown (from the start once at the end)."""
        with self._lock:
            if self._frames is not None and self.time >= float(self._frames.t[-1]):
                self._time.value = float(self._frames.t[0])  # type: ignore[misc]  # viser types it read-only
            self._playing = True
            self._play.label = "pause"

    def pause(self) -> None:
        with self._lock:
            self._playing = self._following = False
            self._play.label = "play"

    def close(self) -> None:
        self._closing.set()
        self._player.join(timeout=1.0)
        self._server.stop()

    def _toggle(self) -> None:
        if self._playing:
            self.pause()
        else:
            self.play()

    def _seek(self, t: float) -> None:
        with self._lock:
            if self._frames is None or self._scene is None:
                return
            k = self._frames.index(t)
            self._scene.show(self._frames, k)
            for name, chart in self._charts.items():
                chart.data = uplot_data(self._frames, name, k)

    def _run(self) -> None:
        """Advance the time shown while playing, at the chosen speed, :data:`FPS` times a second."""
        last = time.monotonic()
        while not self._closing.wait(1.0 / FPS):
            now = time.monotonic()
            step, last = (now - last) * float(self._speed.value.rstrip("x")), now
            with self._lock:
                if not self._playing or self._frames is None:
                    continue
                end = float(self._frames.t[-1])
                if self.time >= end and not self._following:
                    self.pause()
                    continue
                self._time.value = min(end, self.time + step)  # type: ignore[misc]

    def _place_camera(self, frames: Frames) -> None:
        """Look at the robot's start from its front-left, above, as the walk's video does."""
        target = frames.body_pos[0]
        camera = self._server.initial_camera
        camera.look_at = tuple(target)
        camera.position = tuple(target + np.array([0.9, 0.9, 0.55]))
        camera.up = (0.0, 0.0, 1.0)


def _no_sharing(server: Any) -> None:
    """Refuse viser's share-URL requests: a click in the page would otherwise open a public tunnel to this
    server. (viser has no public switch for it; its button is hidden by ``show_share_button=False``.)"""
    from viser import _messages

    server._websock_server.unregister_handler(_messages.ShareUrlRequest)
