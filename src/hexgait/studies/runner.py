"""Running a sweep: every point one walk, on this machine's cores, a Ray cluster or MuJoCo Warp's batched worlds (a
GPU), into a results store.

A point that raises fails its own row (``status = failed``, the message in ``error``), never the sweep. Points
already in the store, computed by the same code (:func:`~hexgait.fingerprint.source_fingerprint`), are skipped, so
a sweep that was stopped — even by SIGKILL — resumes where it stopped; rows computed by other code are stale and
are run again. The results are the same whatever the backend and the number of workers: each point is a
deterministic simulation, and only the wall-time columns differ — except on the warp backend, whose single
precision moves the metrics by about 1e-3 of their value (docs/warp.md).
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import json
import os
import signal
import socket
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, ThreadPoolExecutor, as_completed, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, fields
from functools import lru_cache
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from hexgait import __version__, budget
from hexgait.controllers.registry import check_controller
from hexgait.description import load_robot, robot_file
from hexgait.errors import HexgaitError, UnknownNameError
from hexgait.fingerprint import source_fingerprint
from hexgait.scenario import effective_parameters, walk_settings
from hexgait.settings import BYTES_PER_STEP, SECONDS_PER_STEP, check_walk_budget
from hexgait.studies.progress import Progress
from hexgait.studies.store import ResultsStore

BACKENDS = ("local", "ray", "warp")
_WORKER_RETRIES = 2  # times a point is resubmitted after the process running it died
_CONNECT_TIMEOUT = 10.0  # s to reach a Ray cluster's address
_WARP_WORLDS = 256  # points in one MuJoCo Warp batch: their recordings are held in memory together
_PR_SET_PDEATHSIG = 1  # Linux prctl option: the signal a process gets when its parent dies


@dataclass(frozen=True)
class Point:
    """One scenario of a sweep: its key, the parameters as given, and the robot file."""

    key: str
    params: dict[str, Any]
    robot: str


def make_points(scenarios: Sequence[dict[str, Any]], robot: str | Path | None = None) -> list[Point]:
    """Points for scenarios; each key hashes the effective parameters and the robot file's text."""
    load_robot(robot)  # a bad robot file is one error for the whole sweep, not one per point
    robot_path = str(robot_file(robot))
    robot_text = Path(robot_path).read_text(encoding="utf-8")
    robot_hash = hashlib.sha256(robot_text.encode()).hexdigest()
    points, steps = [], 0
    for params in scenarios:
        effective = effective_parameters(params)  # refuses unknown parameters and bad values up front
        settings = walk_settings(params)
        check_controller(settings.controller, settings.gait, settings.reactive_disable)  # now, not as failed rows
        check_walk_budget(settings, f"point ({_shown(params)}): a walk")  # refused now, not as a failed row
        steps += settings.physics_steps
        identity = json.dumps({"params": effective, "robot": robot_hash}, sort_keys=True)
        points.append(Point(hashlib.sha256(identity.encode()).hexdigest()[:32], dict(params), robot_path))
    budget.check(f"{len(points):,} points of {steps:,} physics steps in all", seconds=steps * SECONDS_PER_STEP)
    return points


def _shown(params: dict[str, Any]) -> str:
    return ", ".join(f"{name} = {value}" for name, value in params.items()) or "the defaults"


class _Stopped(BaseException):
    """The sweep stopped (an interrupt) while a thread was walking a point: that point has no row."""


def run_point(point: Point, stop: threading.Event | None = None) -> dict[str, Any]:
    """Simulate one point and return its results row; an error fails the row with its message. Once ``stop`` is
    set the walk ends at its next rollout by raising :class:`_Stopped`: it has no row."""
    started = time.perf_counter()
    row: dict[str, Any] = {"key": point.key, "hexgait_version": __version__, "source_fingerprint": source_fingerprint()}
    try:
        from hexgait.walk import simulate_walk  # the physics: in the worker, not where sweeps are only planned

        robot = _robot(point.robot)
        row["robot"] = robot.name
        row.update(effective_parameters(point.params))
        result = simulate_walk(robot, walk_settings(point.params), progress=_stopper(stop))
        row.update(result.metrics.as_dict())
        row.update(result.statistics.as_dict())
        row.update(result.reflexes())
        row["status"], row["error"] = "ok", None
    except Exception as exc:  # one point's failure, whatever it is, must not stop the sweep
        row.update(_failure(exc))
    row["point_wall_time_s"] = time.perf_counter() - started
    return row


def _stopper(stop: threading.Event | None) -> Callable[[float], None] | None:
    if stop is None:
        return None

    def check(_: float) -> None:
        if stop.is_set():
            raise _Stopped

    return check


@lru_cache(maxsize=8)
def _robot(path: str) -> Any:
    return load_robot(path)


@dataclass(frozen=True)
class Execution:
    """Where and how points run: ``local``, ``ray`` or ``warp``, how many workers (None: every core), a Ray
    cluster's address (None: a local Ray), and whether to show progress."""

    backend: str = "local"
    workers: int | None = None
    address: str | None = None
    progress: bool = True


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep did: points in all, skipped (already stored by the same code), run, failed, and stale (stored
    by other code, so run again); wall and simulated seconds."""

    total: int
    skipped: int
    ran: int
    failed: int
    stale: int
    wall_time_s: float
    simulated_s: float

    @classmethod
    def combine(cls, summaries: Sequence[SweepSummary]) -> SweepSummary:
        """One summary of several sweeps."""
        return cls(*(sum(getattr(s, f.name) for s in summaries) for f in fields(cls)))

    @property
    def throughput(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.simulated_s / self.wall_time_s if self.wall_time_s > 0 else 0.0


def check_execution(execution: Execution) -> None:
    """Refuse a backend that does not exist, a worker count below one, or a Ray cluster nothing answers at."""
    if execution.backend not in BACKENDS:
        raise UnknownNameError("backend", execution.backend, BACKENDS)
    if execution.workers is not None and execution.workers < 1:
        raise HexgaitError(f"workers {execution.workers}: must be >= 1")
    if execution.address is not None:
        if execution.backend != "ray":
            raise HexgaitError("--address is for the ray backend; the local backend runs on this machine")
        _check_reachable(execution.address)


def run_sweep(
    points: Sequence[Point],
    store: ResultsStore,
    execution: Execution | None = None,
    retry_failed: bool = False,
    label: str = "sweep",
) -> SweepSummary:
    """Run the points not yet stored (and, with ``retry_failed``, those that failed) and store their rows."""
    execution = execution or Execution()
    check_execution(execution)
    workers = execution.workers or os.cpu_count() or 1
    unique = list({p.key: p for p in points}.values())
    accepted = _accepted_fingerprints(execution.backend)
    stored = store.fingerprints()
    current = {key for key, f in store.fingerprints("ok").items() if f in accepted}
    if not retry_failed:
        current |= {key for key, f in store.fingerprints("failed").items() if f in accepted}
    todo = [p for p in unique if p.key not in current]
    stale = sum(p.key in stored and stored[p.key] not in accepted for p in todo)
    started = time.perf_counter()
    meter = Progress(len(todo), label, enabled=execution.progress)
    failed, simulated = 0, 0.0
    run = {"local": _run_local, "ray": _run_ray, "warp": _run_warp}[execution.backend]
    for row in run(todo, workers, execution.address):
        store.write(row)
        failed += row["status"] == "failed"
        simulated += row.get("sim_time_s") or 0.0
        meter.advance(row["status"] == "failed")
    meter.close()
    return SweepSummary(
        len(unique), len(unique) - len(todo), len(todo), failed, stale, time.perf_counter() - started, simulated
    )


def _accepted_fingerprints(backend: str) -> set[str]:
    """The code whose rows a sweep on ``backend`` reuses: this code on C MuJoCo; a Warp sweep also its own rows."""
    if backend != "warp":
        return {source_fingerprint()}
    from hexgait.physics.warp import computed_by

    return {source_fingerprint(), computed_by()}


def walks_at_once(execution: Execution, params: dict[str, Any]) -> int:
    """How many walks of ``params`` a sweep on ``execution`` runs side by side at no cost of their own: the local
    backend's threads for an open-loop walk; one otherwise (a process pool starts its workers for each sweep, and a
    cluster or the GPU schedules its own)."""
    if execution.backend != "local":
        return 1
    return (execution.workers or os.cpu_count() or 1) if _open_loop(params) else 1


def _run_local(points: Sequence[Point], workers: int, address: str | None) -> Iterator[dict[str, Any]]:
    """Open-loop walks run on ``workers`` threads of this process, the others (a controller that steps every tick)
    on a pool of ``workers`` processes; with one worker, or one point of a kind, each runs here in turn."""
    if workers == 1:
        yield from (run_point(p) for p in points)
        return
    threaded, pooled = _split_open_loop(points)
    yield from _run_threads(threaded, workers)
    if len(pooled) == 1:
        yield run_point(pooled[0])
    elif pooled:
        yield from _run_pool(pooled, workers)


def _open_loop(params: dict[str, Any]) -> bool:
    """Whether a walk of ``params`` is planned before it runs: the fixed gait, or a settings error (which its row
    reports)."""
    try:
        return walk_settings(params).controller == "fixed"
    except Exception:  # its own row says what is wrong
        return True


def _split_open_loop(points: Sequence[Point]) -> tuple[list[Point], list[Point]]:
    """The points whose walk is planned before it runs, and the others."""
    threaded: list[Point] = []
    pooled: list[Point] = []
    for point in points:
        (threaded if _open_loop(point.params) else pooled).append(point)
    return threaded, pooled


def _run_threads(points: Sequence[Point], workers: int) -> Iterator[dict[str, Any]]:
    """Points on ``workers`` threads, each row as it is done. An open-loop walk spends nearly all its time in MuJoCo's
    rollout of a gait cycle, which releases Python's lock, so one walk's planning and metrics run while the others'
    physics does; a process pool would also pay for starting its workers. Stopping the sweep (an interrupt)
    cancels the points not started and ends the running walks at their next rollout."""
    if len(points) < 2:
        yield from (run_point(p) for p in points)
        return
    _check_memory_at_once(points, workers)
    pool, stop = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="hexgait-walk"), threading.Event()
    try:
        for future in as_completed([pool.submit(run_point, p, stop) for p in points]):
            yield future.result()
    finally:
        stop.set()
        pool.shutdown(wait=True, cancel_futures=True)


def _check_memory_at_once(points: Sequence[Point], workers: int) -> None:
    """Refuse the sweep if its ``workers`` largest walks, recorded at once in this process, would not fit in memory
    (each walk checks only its own; a point whose settings are wrong fails its own row)."""
    steps = []
    for point in points:
        with contextlib.suppress(Exception):
            steps.append(walk_settings(point.params).physics_steps)
    largest = sorted(steps, reverse=True)[:workers]
    budget.check(f"{len(largest)} walks at once (--workers {workers})", memory=sum(largest) * BYTES_PER_STEP)


def _warp_batches(points: Sequence[Point]) -> tuple[list[list[Point]], list[Point]]:
    """Points in batches of one :class:`~hexgait.physics.batch.BatchKey` (each at most :data:`_WARP_WORLDS`
    points), and the points that run alone: with a fixed gait of their own, a closed-loop controller, or a
    settings error (which their row reports)."""
    from hexgait.physics.batch import batch_key

    groups: dict[Any, list[Point]] = {}
    alone = []
    for point in points:
        try:
            settings = walk_settings(point.params)
            key = (point.robot, batch_key(settings))
        except Exception:  # its own row says what is wrong
            alone.append(point)
            continue
        if settings.controller != "fixed":
            alone.append(point)
            continue
        groups.setdefault(key, []).append(point)
    batches: list[list[Point]] = []
    for group in groups.values():
        if len(group) < 2:
            alone.extend(group)
            continue
        batches.extend(group[i : i + _WARP_WORLDS] for i in range(0, len(group), _WARP_WORLDS))
    return batches, alone


def run_worlds(points: Sequence[Point]) -> Iterator[dict[str, Any]]:
    """Simulate points that share a model as the worlds of one MuJoCo Warp model on its default device
    (:func:`~hexgait.physics.warp.simulate_worlds`) and return their rows, each as :func:`run_point` would give it."""
    from hexgait.metrics import compute_metrics
    from hexgait.physics.warp import computed_by, simulate_worlds

    started = time.perf_counter()
    robot = _robot(points[0].robot)
    settings = [walk_settings(p.params) for p in points]
    simulations, fingerprint = simulate_worlds(robot, settings), computed_by()
    share = (time.perf_counter() - started) / len(points)
    for point, walk, simulation in zip(points, settings, simulations, strict=True):
        row: dict[str, Any] = {
            "key": point.key,
            "hexgait_version": __version__,
            "source_fingerprint": fingerprint,
            "robot": robot.name,
            **effective_parameters(point.params),
        }
        if isinstance(simulation, Exception):
            row.update(_failure(simulation))
        else:
            row.update(compute_metrics(simulation.recording, robot, walk.gait).as_dict())
            row.update(simulation.statistics.as_dict())
            row["status"], row["error"] = "ok", None
        row["point_wall_time_s"] = share
        yield row


def _failure(exc: Exception) -> dict[str, Any]:
    """The status and error of a point that raised: a user's mistake by its message, anything else by its type and
    where it came from."""
    if isinstance(exc, HexgaitError):
        return {"status": "failed", "error": str(exc)}
    where = traceback.extract_tb(exc.__traceback__)
    name = where[-1].name if where else "?"
    return {"status": "failed", "error": f"{type(exc).__name__}: {exc} ({name})"}


def _run_pool(points: Sequence[Point], workers: int) -> Iterator[dict[str, Any]]:
    """Points on a pool of ``workers`` processes, each row as it is done. A worker that dies is replaced and its
    points resubmitted; stopping the sweep (an interrupt) cancels the points not started."""
    pending = list(points)
    tries: dict[str, int] = {}
    while pending:
        pool = ProcessPoolExecutor(
            max_workers=workers, mp_context=get_context("spawn"), initializer=_die_with_parent, initargs=(os.getpid(),)
        )
        futures = {pool.submit(run_point, p): p for p in pending}
        pending = []
        try:
            while futures:
                finished, _ = wait(futures, return_when=FIRST_COMPLETED)
                for future in finished:
                    point = futures.pop(future)
                    yield future.result()
        except BrokenProcessPool:
            # A worker died (killed, out of memory): the pool is gone; resubmit what it had not finished.
            for unfinished in [point, *futures.values()]:
                tries[unfinished.key] = tries.get(unfinished.key, 0) + 1
                if tries[unfinished.key] > _WORKER_RETRIES:
                    yield _worker_died(unfinished)
                else:
                    pending.append(unfinished)
        finally:
            pool.shutdown(wait=not futures, cancel_futures=True)


def _die_with_parent(parent: int) -> None:
    """In a pool worker: end when the sweep's process ends, even by SIGKILL, which gives it no chance to stop its
    workers. Linux delivers a signal to the worker when its parent dies (prctl PR_SET_PDEATHSIG); elsewhere a thread
    watches the parent. A Ctrl-C reaches the whole process group: the sweep's process handles it, not the workers."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
            if os.getppid() == parent:  # else the parent died before the request took effect
                return
            os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, name="hexgait-parent-watch", daemon=True).start()


def _check_reachable(address: str) -> None:
    """Refuse, within seconds, a Ray address nothing listens on: Ray itself retries for minutes."""
    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit():
        raise HexgaitError(f"--address {address!r}: need HOST:PORT, e.g. 10.0.0.5:6379")
    try:
        with socket.create_connection((host, int(port)), timeout=_CONNECT_TIMEOUT):
            pass
    except OSError as exc:
        raise HexgaitError(f"cannot reach the Ray cluster at {address!r}: {exc}") from None


@contextlib.contextmanager
def _stdout_to_stderr() -> Iterator[None]:
    """Standard output goes to standard error, at the level of file descriptors, for as long as the block runs."""
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def _worker_died(point: Point) -> dict[str, Any]:
    return {
        "key": point.key,
        "hexgait_version": __version__,
        "source_fingerprint": source_fingerprint(),
        **effective_parameters(point.params),
        "status": "failed",
        "error": (
            f"the worker process running this point died {_WORKER_RETRIES + 1} times (out of memory, killed, or — "
            "from a script — a sweep started outside `if __name__ == '__main__':`, which every spawned worker runs "
            "again)"
        ),
        "point_wall_time_s": None,
    }


def _run_warp(points: Sequence[Point], workers: int, address: str | None) -> Iterator[dict[str, Any]]:
    """Walks that share a model and a length run as the worlds of one MuJoCo Warp model (:data:`_WARP_WORLDS` at
    most at a time) on its default device, a GPU when there is one; the others as on the local backend. A batch
    MuJoCo Warp cannot simulate faithfully (a heightfield) refuses the sweep before anything runs."""
    try:
        from hexgait.physics.warp import check_walk
    except ModuleNotFoundError as exc:
        if exc.name not in ("warp", "mujoco_warp"):
            raise
        raise HexgaitError("the warp backend needs MuJoCo Warp: pip install 'hexgait[gpu]'") from None
    batches, alone = _warp_batches(points)
    for batch in batches:
        check_walk(walk_settings(batch[0].params))
    with _stdout_to_stderr():  # Warp prints what it compiles to standard output; that is for --json alone
        for batch in batches:
            yield from run_worlds(batch)
    yield from _run_local(alone, workers, None)


def _run_ray(points: Sequence[Point], workers: int, address: str | None) -> Iterator[dict[str, Any]]:
    try:
        import ray
    except ImportError:
        raise HexgaitError("the ray backend needs Ray: pip install 'hexgait[cluster]'") from None
    with _stdout_to_stderr():  # Ray prints to standard output (a lost node, say); that is for --json alone
        yield from _ray_rows(ray, points, workers, address)


def _ray_rows(ray: Any, points: Sequence[Point], workers: int, address: str | None) -> Iterator[dict[str, Any]]:
    started_here = not ray.is_initialized()
    if started_here:
        options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False, "logging_level": "ERROR"}
        if address is None:
            options["num_cpus"] = workers
        try:
            ray.init(address=address, **options)
        except ConnectionError as exc:
            raise HexgaitError(f"cannot reach the Ray cluster at {address!r}: {exc}") from None
    remote = ray.remote(num_cpus=1, max_retries=3, retry_exceptions=False)(run_point)  # retried if a worker dies
    refs = {remote.remote(p): p for p in points}
    try:
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1)
            for ref in ready:
                point = refs.pop(ref)
                try:
                    yield ray.get(ref)
                except ray.exceptions.RayError as exc:  # the retries are spent
                    yield {**_worker_died(point), "error": f"ray: {type(exc).__name__}: {exc}"}
    finally:
        if started_here:
            ray.shutdown()
