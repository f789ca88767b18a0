"""A self-contained HTML page of a walk, for sharing: it opens from a file, without a server or a network.

viser records the scene as the frames are shown (``get_scene_serializer``, a sleep between frames) and writes its
own client, the scene data inlined, into one HTML file (``as_html``): the 3-D view with a timeline that plays,
pauses, changes speed and scrubs. viser leaves its control panel out of a recording, so the torque and power
traces are a small chart of our own, appended to the page, whose cursor follows the player's time (read from
the timeline's slider).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from hexgait.description import RobotDescription
from hexgait.terrain import Terrain
from hexgait.viewer.frames import Frames
from hexgait.viewer.scene import RobotScene
from hexgait.viewer.server import HOST
from hexgait.viewer.traces import page_data

_CHART = """
<div id="hexgait-traces" style="position:fixed;left:0.75em;bottom:3.5em;z-index:2;background:rgba(255,255,255,0.9);
  border-radius:4px;padding:4px 6px;font:11px sans-serif;box-shadow:0 0 6px rgba(0,0,0,0.15)">
  <div id="hexgait-title" style="font-weight:bold;margin-bottom:2px"></div>
  <canvas id="hexgait-torque" width="420" height="130"></canvas><br>
  <canvas id="hexgait-power" width="420" height="130"></canvas>
</div>
<script>
(() => {
  const data = __DATA__;
  document.getElementById("hexgait-title").textContent = data.title;
  const t0 = data.t[0], t1 = data.t[data.t.length - 1];
  function draw(name, now) {
    const canvas = document.getElementById("hexgait-" + name), g = canvas.getContext("2d");
    const trace = data.traces[name], w = canvas.width, h = canvas.height, left = 34, bottom = 14;
    let top = 0;
    for (const column of trace.values) for (const v of column) if (v !== null && v > top) top = v;
    top = top > 0 ? top * 1.05 : 1;
    const x = (t) => left + (w - left - 4) * (t - t0) / Math.max(t1 - t0, 1e-9);
    const y = (v) => (h - bottom) * (1 - v / top) + 2;
    g.clearRect(0, 0, w, h);
    g.fillStyle = "#333"; g.fillText(trace.label, left + 4, 10);
    g.fillText(top.toPrecision(2), 0, 12); g.fillText("0", 24, h - bottom);
    g.fillText(t0.toFixed(1) + " s", left, h - 2); g.fillText(t1.toFixed(1) + " s", w - 36, h - 2);
    trace.values.forEach((column, j) => {
      g.strokeStyle = data.colours[j]; g.lineWidth = 1.2; g.beginPath();
      let pen = false;
      column.forEach((v, i) => {
        if (v === null) { pen = false; return; }
        if (pen) g.lineTo(x(data.t[i]), y(v)); else g.moveTo(x(data.t[i]), y(v));
        pen = true;
      });
      g.stroke();
      g.fillStyle = data.colours[j]; g.fillText(data.joints[j], w - 180 + 44 * j, 10);
    });
    g.strokeStyle = "#000"; g.lineWidth = 1.5; g.beginPath();
    g.moveTo(x(now), 2); g.lineTo(x(now), h - bottom); g.stroke();
  }
  function playerTime() {
    const slider = document.querySelector("[role=slider][aria-valuenow]");
    return slider === null ? 0 : parseFloat(slider.getAttribute("aria-valuenow"));
  }
  let shown = null;
  function frame() {
    const now = Math.min(t1, t0 + playerTime());
    if (now !== shown) { draw("torque", now); draw("power", now); shown = now; }
    requestAnimationFrame(frame);
  }
  requestAnimationFrame(frame);
})();
</script>
"""


def write_page(
    robot: RobotDescription,
    terrain: Terrain,
    frames: Frames,
    path: Path,
    title: str,
    progress: Callable[[float], None] | None = None,
) -> int:
    """Write the walk's page to ``path``; returns its size in bytes."""
    import viser

    # viser builds scenes only through a server; this one listens on an ephemeral loopback port and is never used.
    server = viser.ViserServer(host=HOST, port=0, verbose=False)
    try:
        server.scene.set_up_direction("+z")
        scene = RobotScene(server.scene, robot, terrain, frames)
        target = frames.body_pos[0]
        server.initial_camera.look_at = tuple(target)
        server.initial_camera.position = (target[0] + 0.9, target[1] + 0.9, target[2] + 0.55)
        scene.show(frames, 0)
        serializer = server.get_scene_serializer()
        for k in range(1, len(frames)):
            serializer.insert_sleep(float(frames.t[k] - frames.t[k - 1]))
            scene.show(frames, k)
            if progress is not None and (k % 30 == 0 or k == len(frames) - 1):
                progress(k / (len(frames) - 1))
        html = serializer.as_html()
    finally:
        server.stop()
    chart = _CHART.replace("__DATA__", json.dumps({**page_data(frames), "title": title}).replace("</", "<\\/"))
    end = html.rindex("</body>")
    page = html[:end] + chart + html[end:]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page, encoding="utf-8")
    return len(page.encode("utf-8"))
