"""Sweeps, the results store, backends and resumption."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hexgait.errors import HexgaitError
from hexgait.studies import ResultsStore, grid_points, load_results, load_study_file, parse_param
from hexgait.studies.runner import Execution, make_points, run_sweep

FAST = {"servo": "mx106", "duration": 0.5, "settle_time": 0.2}  # short walks on the cheaper servo model
TIMING = {"wall_time_s", "real_time_factor", "point_wall_time_s"}


def _deterministic(rows):
    return [{k: v for k, v in row.items() if k not in TIMING} for row in rows]


def test_param_ranges_lists_and_types():
    assert parse_param("body_height=0.025:0.2:8") == ("body_height", [0.025, 0.05, 0.075, 0.1, 0.125, 0.15, 0.175, 0.2])
    assert parse_param("step_height=0.025,0.05") == ("step_height", [0.025, 0.05])
    assert parse_param("seed=0:4:5") == ("seed", [0, 1, 2, 3, 4])
    assert parse_param("gait=wave,tripod") == ("gait", ["wave", "tripod"])
    with pytest.raises(HexgaitError, match="parameter 'height' does not exist; available: gait"):
        parse_param("height=1,2")
    with pytest.raises(HexgaitError, match="parameter gait = 'gallop': choose from wave"):
        parse_param("gait=gallop")
    with pytest.raises(HexgaitError, match=r"parameter seed = '0\.5': not a whole number"):
        parse_param("seed=0.5,1")
    with pytest.raises(HexgaitError, match="need NAME=START:STOP:COUNT or NAME=A,B,C"):
        parse_param("body_height")


def test_grid_is_the_cartesian_product_with_the_fixed_values():
    points = grid_points({"gait": ["wave", "tripod"], "step_height": [0.025, 0.05, 0.1]}, {"servo": "mx106"})
    assert len(points) == 6
    assert {(p["gait"], p["step_height"]) for p in points} == {
        (g, s) for g in ("wave", "tripod") for s in (0.025, 0.05, 0.1)
    }
    assert all(p["servo"] == "mx106" for p in points)
    with pytest.raises(HexgaitError, match="both fixed and swept"):
        grid_points({"servo": ["mx106"]}, {"servo": "mx106"})


def test_a_point_too_long_to_run_is_refused_when_the_points_are_made():
    with pytest.raises(HexgaitError, match=r"^point \(cycles = 1000000000\): a walk of 1 s settle time, .* would need"):
        make_points(grid_points({"cycles": [1, 10**9]}))


def test_study_file(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text('[fixed]\nservo = "mx106"\n[grid]\nbody_height = "0.05:0.1:3"\nseed = [1, 2]\n')
    grid, fixed = load_study_file(path)
    assert grid == {"body_height": [0.05, 0.075, 0.1], "seed": [1, 2]}
    assert fixed == {"servo": "mx106"}
    path.write_text("[points]\nx = 1\n")
    with pytest.raises(HexgaitError, match="unknown table 'points'; known tables: grid, fixed"):
        load_study_file(path)


def test_a_failing_point_fails_its_row_not_the_sweep(tmp_path):
    points = make_points(grid_points({"body_height": [0.0625, 0.5]}, FAST))
    with ResultsStore(tmp_path / "r.sqlite") as store:
        summary = run_sweep(points, store, Execution(workers=1, progress=False))
        rows = {row["body_height"]: row for row in store.rows()}
    assert (summary.ran, summary.failed) == (2, 1)
    assert rows[0.0625]["status"] == "ok" and rows[0.0625]["error"] is None
    assert rows[0.5]["status"] == "failed" and "out of reach" in rows[0.5]["error"]
    assert rows[0.5]["sum_rms_power_w"] is None


def test_results_are_identical_on_the_local_backend_and_on_local_ray(tmp_path):
    pytest.importorskip("ray")
    points = make_points(grid_points({"gait": ["wave", "tripod"], "step_height": [0.025, 0.05]}, FAST))
    rows = {}
    for backend, workers in (("local", 1), ("local", 2), ("ray", 2)):
        with ResultsStore(tmp_path / f"{backend}{workers}.sqlite") as store:
            run_sweep(points, store, Execution(backend, workers, progress=False))
            rows[(backend, workers)] = _deterministic(store.rows())
    assert len(rows[("local", 1)]) == 4
    assert rows[("local", 1)] == rows[("local", 2)] == rows[("ray", 2)]


def test_a_sweep_killed_with_sigkill_resumes_and_ends_with_every_point_once(tmp_path):
    db = tmp_path / "r.sqlite"
    args = [
        sys.executable,
        "-m",
        "hexgait",
        "sweep",
        "--db",
        str(db),
        "--workers",
        "2",
        "--servo",
        "mx106",
        "--duration",
        "2",
        "--settle-time",
        "0.2",
        "--param",
        "step_height=0.02:0.05:10",
    ]
    process = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 120
    stored = 0
    while stored < 3 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.05)
        if db.exists():
            try:
                with sqlite3.connect(db) as connection:
                    stored = connection.execute("SELECT COUNT(*) FROM results").fetchone()[0]
            except sqlite3.OperationalError:
                stored = 0  # the table does not exist yet
    assert process.poll() is None, "the sweep finished before it could be killed; give it more points"
    os.killpg(process.pid, signal.SIGKILL)  # the sweep and its workers, mid-flight
    process.wait()
    with sqlite3.connect(db) as connection:
        before = connection.execute("SELECT COUNT(*) FROM results").fetchone()[0]
    assert 3 <= before < 10
    again = subprocess.run([*args, "--json"], capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    summary = json.loads(again.stdout)
    assert summary["skipped"] == before and summary["ran"] == 10 - before
    frame = load_results(db)
    assert len(frame) == 10 and frame["key"].is_unique and frame["step_height"].nunique() == 10
    assert (frame["status"] == "ok").all()


def test_store_keeps_column_types_and_exports(tmp_path):
    pytest.importorskip("pyarrow")
    points = make_points(grid_points({"speed": [0.0, 0.01]}, FAST))
    with ResultsStore(tmp_path / "r.sqlite") as store:
        run_sweep(
            points, store, Execution(workers=1, progress=False)
        )  # speed 0: cost of transport is NULL in the first row
        assert store.export(tmp_path / "r.csv", "csv") == 2
        assert store.export(tmp_path / "r.parquet", "parquet") == 2
    import pandas as pd

    frame = pd.read_parquet(tmp_path / "r.parquet")
    moving = frame[frame["speed"] == 0.01]
    assert moving["cost_of_transport"].dtype.kind == "f" and moving["cost_of_transport"].iloc[0] > 0
    assert frame["fell"].dtype.kind == "i"
    assert list(pd.read_csv(tmp_path / "r.csv")["key"]) == list(frame["key"])


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "hexgait", *args], capture_output=True, text=True, timeout=300)


def test_sweep_command_line(tmp_path):
    db = str(tmp_path / "r.sqlite")
    result = _cli("sweep", "--db", db, "--servo", "mx106", "--duration", "0.5", "--param", "gait=wave,tripod")
    assert result.returncode == 0, result.stderr
    assert "2 points: 0 already in" in result.stdout
    stored = Path(db).read_bytes()
    export = _cli("results", "export", "--db", db, "--output", str(tmp_path / "r.csv"))
    assert export.returncode == 0 and "2 rows written" in export.stdout
    assert Path(db).read_bytes() == stored  # only read, and no -wal or -shm file left beside it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.sqlite"]
    bad = _cli("sweep", "--db", db, "--param", "gait=gallop")
    assert bad.returncode == 2 and bad.stderr.startswith("error: parameter gait = 'gallop'")


def test_a_study_walks_at_the_rate_given(tmp_path):
    out = tmp_path / "slope"
    result = _cli("study", "slope", "--quick", "--rate", "50", "--workers", "1", "--out", str(out), "--json")
    assert result.returncode == 0, result.stderr
    with ResultsStore(out / "results.sqlite", read_only=True) as store:
        rows = store.rows()
    assert rows and {row["rate"] for row in rows} == {50.0}
    assert {row["controller"] for row in rows} == {"fixed"}


def test_optimize_searches_stores_and_continues(tmp_path):
    pytest.importorskip("optuna")
    from hexgait.studies.optimize import SPACE, optimize

    db = tmp_path / "search.sqlite"
    conditions = {"servo": "mx106", "settle_time": 0.2}
    first = optimize(db, 3, conditions, seed=1)
    assert set(first.best) == {*SPACE, "cycle_time", "duty_factor"}
    assert first.best_value > 0 and first.paper_value is not None and first.paper_value > 0
    again = optimize(db, 2, conditions, seed=1)
    assert again.trials == 5  # continued the stored search
    assert again.best_value <= first.best_value
    assert len(load_results(db)) >= 4  # the walks tried are rows of the same file
    with pytest.raises(HexgaitError, match="body_height is searched; it cannot also be fixed"):
        optimize(db, 1, {"body_height": 0.1})
    with pytest.raises(HexgaitError, match=r"seed 4294967296: must be a whole number in \[0, 4294967295\]"):
        optimize(db, 1, conditions, seed=2**32)
    with pytest.raises(HexgaitError, match=r"the longest trial, a walk of .* 1,000,000 warm-up cycles"):
        optimize(db, 1, {**conditions, "warmup_cycles": 10**6})


def _children(pid):
    kids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                kids.append(int(entry.name))
    return kids


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to find the pool's workers")
def test_sigkill_of_a_sweep_leaves_no_pool_worker_running(tmp_path):
    args = [
        sys.executable,
        "-m",
        "hexgait",
        "sweep",
        "--db",
        str(tmp_path / "r.sqlite"),
        "--workers",
        "2",
        "--servo",
        "mx106",
        "--duration",
        "30",
        "--param",
        "friction=0.5:1.0:10",
        "--controller",
        "reactive",  # closed loop: run by the pool's processes, not on the sweep's threads
    ]
    sweep = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 60
    while len(_children(sweep.pid)) < 2 and time.monotonic() < deadline:
        time.sleep(0.1)
    workers = _children(sweep.pid)
    assert len(workers) >= 2, "the pool did not start"
    os.kill(sweep.pid, signal.SIGKILL)  # the main process alone: it cannot stop its workers
    sweep.wait()
    deadline = time.monotonic() + 30
    while any(Path(f"/proc/{w}").exists() for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    alive = [w for w in workers if Path(f"/proc/{w}").exists()]
    for worker in alive:
        os.kill(worker, signal.SIGKILL)
    assert not alive


def test_an_interrupt_stops_the_walks_running_on_the_sweeps_threads(tmp_path):
    # Open-loop walks run on the sweep's threads: one of 6 s, then three of 600–602 s (about 40 s of wall time each).
    db = tmp_path / "r.sqlite"
    args = [sys.executable, "-m", "hexgait", "sweep", "--db", str(db), "--workers", "2"]
    args += ["--param", "duration=6,600,601,602"]
    sweep = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while _stored(db) < 1 and sweep.poll() is None and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _stored(db) == 1, sweep.stderr.read() if sweep.poll() is not None else "the short walk did not finish"
    sweep.send_signal(signal.SIGINT)  # the threads are now walking the long points
    try:
        _, stderr = sweep.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        sweep.kill()
        raise AssertionError("the sweep went on walking after the interrupt") from None
    assert sweep.returncode == 130 and stderr.strip().endswith("interrupted"), stderr
    assert _stored(db) == 1


def _stored(db):
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(db) as connection:
            return connection.execute("SELECT count(*) FROM results").fetchone()[0]
    except sqlite3.OperationalError:  # the table is not made yet
        return 0


def test_a_sweep_gives_the_same_rows_on_one_worker_and_on_two(tmp_path):
    # Two workers: the fixed-gait points on two threads, the reactive ones on two processes; 0.5 m fails on both.
    grid = {"body_height": [0.05, 0.0625, 0.5], "step_height": [0.025, 0.05], "controller": ["fixed", "reactive"]}
    points = make_points(grid_points(grid, FAST))
    rows = {}
    for workers in (1, 2):  # one worker: each point in turn, here
        with ResultsStore(tmp_path / f"{workers}.sqlite") as store:
            run_sweep(points, store, Execution(workers=workers, progress=False))
            rows[workers] = sorted(_deterministic(store.rows()), key=lambda row: row["key"])
    assert len(rows[1]) == 12
    assert [row["status"] == "ok" for row in rows[1]] == [row["body_height"] < 0.5 for row in rows[1]]
    assert rows[1] == rows[2]
