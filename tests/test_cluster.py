"""A real cluster: two Ray nodes on this machine (``ray start --head``, then a second with ``ray start --address``),
a sweep sent with ``--backend ray --address``, and the second node's raylet killed mid-sweep. The sweep must end
with every point once, and its rows must be those of the local pool."""

import json
import os
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hexgait.studies import ResultsStore, grid_points
from hexgait.studies.runner import Execution, make_points, run_sweep

RAY = shutil.which("ray", path=str(Path(sys.executable).parent)) or shutil.which("ray")
pytestmark = pytest.mark.skipif(
    RAY is None, reason="Ray's command line is not installed (pip install 'hexgait[cluster]')"
)
POINTS = {"step_height": [0.02, 0.025, 0.03, 0.035, 0.04, 0.045, 0.05, 0.055]}
FIXED = {"servo": "mx106", "duration": 3.0, "settle_time": 0.2}
TIMING = {"wall_time_s", "real_time_factor", "point_wall_time_s"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _ray(*args: str, env: dict[str, str]) -> subprocess.CompletedProcess:
    result = subprocess.run([RAY, *args], capture_output=True, text=True, timeout=180, env=env)
    assert result.returncode == 0, result.stdout + result.stderr
    return result


def _raylet_with(argument: str) -> int:
    """The pid of the raylet started with ``argument`` on its command line."""
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            command = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if command and command[0].endswith(b"raylet") and argument.encode() in command:
            return int(entry.name)
    raise AssertionError(f"no raylet runs with {argument}")


@pytest.fixture
def cluster(tmp_path):
    # Ray 2.61 turns token authentication on by default; this test's cluster listens on 127.0.0.1 only, and every
    # process of it (both nodes and the sweep) runs with authentication off.
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0", "RAY_AUTH_MODE": "disabled"}
    port, node_port = _free_port(), _free_port()
    address = f"127.0.0.1:{port}"
    _ray(
        "start",
        "--head",
        f"--port={port}",
        "--num-cpus=1",
        "--include-dashboard=false",
        "--disable-usage-stats",
        env=env,
    )
    try:
        _ray(
            "start",
            f"--address={address}",
            "--num-cpus=1",
            f"--node-manager-port={node_port}",
            "--disable-usage-stats",
            env=env,
        )
        yield address, f"--node_manager_port={node_port}", env
    finally:
        subprocess.run([RAY, "stop", "--force"], capture_output=True, timeout=120, env=env)


def _stored(db: Path) -> int:
    try:
        with sqlite3.connect(db) as connection:
            return connection.execute("SELECT COUNT(*) FROM results").fetchone()[0]
    except sqlite3.OperationalError:
        return 0


def test_a_sweep_on_a_two_node_cluster_survives_losing_a_node(cluster, tmp_path):
    address, second_node, env = cluster
    db = tmp_path / "cluster.sqlite"
    args = [
        sys.executable,
        "-m",
        "hexgait",
        "sweep",
        "--backend",
        "ray",
        "--address",
        address,
        "--db",
        str(db),
        "--servo",
        "mx106",
        "--duration",
        "3",
        "--settle-time",
        "0.2",
        "--json",
        "--param",
        "step_height=" + ",".join(map(str, POINTS["step_height"])),
    ]
    sweep = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 240
    while _stored(db) < 2 and sweep.poll() is None and time.monotonic() < deadline:
        time.sleep(0.1)
    assert sweep.poll() is None, "the sweep ended before a node could be lost: give it more points"
    os.kill(_raylet_with(second_node), signal.SIGKILL)  # the second node is gone, its tasks with it
    out, err = sweep.communicate(timeout=600)
    assert sweep.returncode == 0, err
    assert out.strip(), err
    summary = json.loads(out)
    assert summary["total"] == len(POINTS["step_height"]) and summary["failed"] == 0

    with ResultsStore(db) as store:
        cluster_rows = store.rows()
    local = tmp_path / "local.sqlite"
    with ResultsStore(local) as store:
        run_sweep(make_points(grid_points(POINTS, FIXED)), store, Execution(workers=2, progress=False))
        local_rows = store.rows()
    assert len(cluster_rows) == len(POINTS["step_height"])  # every point once
    assert len({row["key"] for row in cluster_rows}) == len(cluster_rows)
    strip = lambda rows: [{k: v for k, v in row.items() if k not in TIMING} for row in rows]  # noqa: E731
    assert strip(cluster_rows) == strip(local_rows)
