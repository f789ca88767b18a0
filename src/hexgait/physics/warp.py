"""Many walks in one scene as the worlds of one MuJoCo Warp model, stepped together on a GPU (or on Warp's CPU
device); :mod:`hexgait.physics.batch` says which walks can share one.

Each walk of a batch (walks sharing a :class:`~hexgait.physics.batch.BatchKey`) is one world, started from its own
standing state (:func:`~hexgait.physics.simulation.place_standing`) and driven by its own open-loop controls, each
held for a control tick's physics steps: settling, warm-up and measured window as in
:func:`~hexgait.physics.simulation.simulate`. The recording of the measured window is built by
:func:`~hexgait.physics.sensing.recording` from the worlds' ``sensordata`` and ``qpos``, so the metrics are the same
code as for C MuJoCo. A control tick of every world is one captured Warp graph (a CUDA graph on a GPU, Warp's graph
recording on the CPU), so Python runs once a tick, not once a kernel.

MuJoCo Warp computes in single precision: a walk matches C MuJoCo to a few 1e-6 in body and joint positions after a
second of walking on a plane, flat or sloped, not bit for bit (docs/warp.md has the parity measured). Where it
would not be faithful:

- heightfield terrains are refused (:func:`check_walk`): MuJoCo Warp finds fewer than half of the contacts C MuJoCo
  finds between the feet and a heightfield, so the robot stands lower and walks differently.

MuJoCo Warp 4.2 is needed: 4.0's RK4 moved a ``dcmotor`` actuator's activation (the integral term of the
``coppeliasim`` law, the one law on RK4) by a whole step in each intermediate stage instead of the stage's fraction,
and a walk ended 1e-4 rad from C MuJoCo after 1 s instead of 1e-6 (hexgait corrected it while 4.0 was current).

A world that diverges (a non-finite state, a speed above 1000) or overflows MuJoCo Warp's contact or constraint
memory fails with its own :class:`~hexgait.physics.simulation.DivergenceError`; the other worlds go on.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import mujoco_warp as mjw
import numpy as np
import warp as wp

from hexgait import budget
from hexgait.description import RobotDescription
from hexgait.errors import HexgaitError
from hexgait.physics.batch import BatchKey, batch_key, prepare_walk
from hexgait.physics.model import Scene, build_scene
from hexgait.physics.sensing import recording, tick_ends
from hexgait.physics.simulation import DivergenceError, Simulation
from hexgait.run_statistics import RunStatistics
from hexgait.settings import BYTES_PER_STEP, WalkSettings

_MAX_SPEED = 1000.0  # rad/s or m/s, as for C MuJoCo (hexgait.physics.simulation)
_NCONMAX = 64  # contacts per world: six feet, and room for self-collisions and a body on the ground
_CONTACT_OVERFLOWS = (
    mjw.OverflowType.NEFC
    | mjw.OverflowType.BROADPHASE
    | mjw.OverflowType.NARROWPHASE
    | mjw.OverflowType.CONTACT_MATCH
    | mjw.OverflowType.HFIELD
)


@dataclass(frozen=True)
class _World:
    """One walk made ready: its index among the walks, its start state and its controls."""

    index: int
    qpos: np.ndarray  # (nq,): standing, the feet just above the ground
    targets: np.ndarray  # (ticks, 24): joint targets of every control tick, settling included, rad
    contacts: np.ndarray  # (ticks, 6): planned foot contacts of every tick
    first_measured: int  # the first tick of the measured window, counted from the start of settling


def default_device() -> str:
    """The Warp device a batch runs on when none is named: the first GPU, else the CPU."""
    return str(wp.get_preferred_device())


def describe_device(name: str | None = None) -> str:
    """The device and what it is, e.g. ``cuda:0 (NVIDIA H100 80GB HBM3)``; None: :func:`default_device`."""
    device = _device(name)
    return f"{device} ({device.name})"


def computed_by() -> str:
    """What a row computed on MuJoCo Warp records as the code that computed it: the source fingerprint and MuJoCo
    Warp's version, so that a sweep on C MuJoCo never reuses it (float32, within about 1e-3: docs/warp.md)."""
    from importlib.metadata import version

    from hexgait.fingerprint import source_fingerprint

    return f"{source_fingerprint()}+mujoco-warp-{version('mujoco-warp')}"


def check_walk(settings: WalkSettings) -> None:
    """Refuse a walk MuJoCo Warp cannot simulate faithfully (a heightfield) or that its parity test has not shown
    it to (a terrain of boxes)."""
    terrain = settings.terrain
    if terrain.heights is not None:
        raise HexgaitError(
            f"terrain {terrain.spec!r} is a heightfield: MuJoCo Warp finds fewer than half of the contacts "
            "C MuJoCo finds between the feet and a heightfield (docs/warp.md); run it on the local or ray backend"
        )
    if terrain.boxes is not None:
        raise HexgaitError(
            f"terrain {terrain.spec!r} is made of boxes, which MuJoCo Warp's parity test does not cover "
            "(docs/warp.md); run it on the local or ray backend"
        )


def simulate_worlds(
    robot: RobotDescription, walks: Sequence[WalkSettings], device: str | None = None
) -> list[Simulation | Exception]:
    """Simulate walks of one :class:`~hexgait.physics.batch.BatchKey` as the worlds of one MuJoCo Warp model.

    Args:
        robot: the robot every walk walks.
        walks: the walks, sharing a model and a length (one :class:`~hexgait.physics.batch.BatchKey`).
        device: a Warp device, ``cuda:0`` or ``cpu``; None: :func:`default_device`.

    Returns:
        For each walk its :class:`Simulation`, or the exception it raised (a refused target, a divergence). A walk
        MuJoCo Warp cannot simulate faithfully (:func:`check_walk`), or a device that does not exist, raises
        :class:`HexgaitError` for the whole batch.
    """
    keys = {batch_key(s) for s in walks}
    if len(keys) != 1:
        raise ValueError(f"a batch shares one model and length; these walks have {len(keys)}")
    (key,) = keys
    check_walk(walks[0])
    where = _device(device)
    steps = (key.settle_ticks + key.gait_ticks) * key.steps_per_tick
    budget.check(
        f"a batch of {len(walks)} walks, each of {walks[0].describe_length()}",
        memory=len(walks) * key.gait_ticks * key.steps_per_tick * BYTES_PER_STEP,
    )
    scene = build_scene(robot, walks[0].terrain, key.servo, key.friction, key.timestep)
    results: list[Simulation | Exception | None] = [None] * len(walks)
    worlds = []
    for index, settings in enumerate(walks):
        try:
            worlds.append(_prepare(robot, scene, key, index, settings))
        except Exception as exc:  # the walk's own refusal, as simulate() would raise it
            results[index] = exc
    if worlds:
        started = time.perf_counter()
        outcomes = _run(scene, key, worlds, where)
        wall = (time.perf_counter() - started) / len(worlds)
        for world, outcome in zip(worlds, outcomes, strict=True):
            settings = walks[world.index]
            if isinstance(outcome, Exception):
                results[world.index] = outcome
                continue
            window = slice(world.first_measured * key.steps_per_tick, None)
            sensordata, qpos, ends = outcome
            measured = recording(
                scene,
                settings.gait.rate,
                settings.warmup_ticks * key.steps_per_tick,
                sensordata,
                qpos,
                np.repeat(world.targets, key.steps_per_tick, axis=0)[window],
                np.repeat(world.contacts, key.steps_per_tick, axis=0)[window],
                ends,
            )
            statistics = RunStatistics(steps * key.timestep, steps, wall)
            results[world.index] = Simulation(measured, statistics, scene, settings)
    return [r if r is not None else RuntimeError("a walk of the batch was not simulated") for r in results]


def _device(name: str | None) -> Any:
    """The Warp device of that name; an unknown name is refused naming the devices there are."""
    if name is None:
        return wp.get_preferred_device()
    try:
        return wp.get_device(name)
    except (RuntimeError, ValueError):
        names = ", ".join(str(d) for d in wp.get_devices())
        raise HexgaitError(f"Warp device {name!r} does not exist here; available: {names}") from None


def _prepare(robot: RobotDescription, scene: Scene, key: BatchKey, index: int, settings: WalkSettings) -> _World:
    """The walk's start state and controls, as :func:`~hexgait.physics.simulation.simulate` would run it."""
    walk = prepare_walk(robot, scene, key, settings)
    return _World(index, walk.data.qpos.copy(), walk.targets, walk.contacts, key.settle_ticks + settings.warmup_ticks)


def _run(
    scene: Scene, key: BatchKey, worlds: Sequence[_World], device: Any
) -> list[tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]] | Exception]:
    """Step every world through its ticks. Each outcome is the sensordata (n, nsensordata) and qpos (n, nq) of the
    physics steps of its measured window and the joint torques and speeds at its ticks' ends (evaluated by C
    MuJoCo from the state Warp reached: :func:`~hexgait.physics.sensing.tick_ends`), or its
    :class:`DivergenceError`."""
    kept: list[list[tuple[np.ndarray, ...]]] = [[] for _ in worlds]
    errors: list[Exception | None] = [None] * len(worlds)
    targets = np.stack([w.targets for w in worlds], axis=1)  # (ticks, nworld, 24)
    with wp.ScopedDevice(device):
        batch = _Batch(scene.model, np.stack([w.qpos for w in worlds]), key.steps_per_tick)
        for tick, ctrl in enumerate(targets):
            sensordata, qpos, qvel, act = batch.tick(ctrl)
            unsound = list(_unsound(qpos, qvel))
            for j, bad in enumerate(unsound):
                if bad is not None and errors[j] is None:
                    errors[j] = _diverged(tick, bad, key.steps_per_tick, scene.timestep)
                elif errors[j] is None and tick >= worlds[j].first_measured:
                    kept[j].append((sensordata[:, j], qpos[:, j], qpos[-1, j], qvel[-1, j], act[j]))
            batch.park([j for j, bad in enumerate(unsound) if bad is not None])
        overflow = batch.overflow()
    outcomes: list[tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]] | Exception] = []
    scratch = mujoco.MjData(scene.model)
    for j, error in enumerate(errors):
        if error is None and overflow[j] & _CONTACT_OVERFLOWS:
            error = DivergenceError(
                f"MuJoCo Warp ran out of memory for contacts or constraints ({mjw.OverflowType(int(overflow[j]))!r}) "
                "and dropped some: the results would be wrong (the robot buried in the ground, or tangled)"
            )
        if error is not None:
            outcomes.append(error)
            continue
        sensors, qpos, end_qpos, end_qvel, end_act = zip(*kept[j], strict=True)
        ends = tick_ends(
            scene,
            scratch,
            np.stack(end_qpos).astype(np.float64),
            np.stack(end_qvel).astype(np.float64),
            np.stack(end_act).astype(np.float64),
            worlds[j].targets[worlds[j].first_measured :],
        )
        outcomes.append((np.concatenate(sensors).astype(np.float64), np.concatenate(qpos).astype(np.float64), ends))
    return outcomes


class _Batch:
    """The worlds on the device, a control tick at a time: MuJoCo Warp's model and data of every world, and the
    captured graph of one tick (its physics steps, each followed by a copy of the sensors and the state)."""

    def __init__(self, model: mujoco.MjModel, qpos: np.ndarray, steps_per_tick: int) -> None:
        nworld = len(qpos)
        self.start = qpos.astype(np.float32)
        self.model = mjw.put_model(model)
        self.model.opt.warn_overflow = 0  # overflows are read back world by world (overflow()), not printed
        njmax = 2 * model.nv + 3 * _NCONMAX  # friction loss and a limit on every joint, 3 rows an elliptic contact
        self.data = mjw.put_data(model, mujoco.MjData(model), nworld=nworld, nconmax=_NCONMAX, njmax=njmax)
        self.data.qpos.assign(self.start)
        self.sensordata = wp.zeros((steps_per_tick, nworld, model.nsensordata), dtype=float)
        self.qpos = wp.zeros((steps_per_tick, nworld, model.nq), dtype=float)
        self.qvel = wp.zeros((steps_per_tick, nworld, model.nv), dtype=float)
        self.steps_per_tick = steps_per_tick
        self.graph: Any = None

    def _steps(self) -> None:
        for k in range(self.steps_per_tick):
            mjw.step(self.model, self.data)
            wp.copy(self.sensordata[k], self.data.sensordata)
            wp.copy(self.qpos[k], self.data.qpos)
            wp.copy(self.qvel[k], self.data.qvel)

    def tick(self, ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Hold ``ctrl`` (nworld, nu) for a control tick; the sensordata, qpos and qvel of its physics steps, each
        (steps, nworld, ·), and the actuators' activations at its end (nworld, na). The first tick runs as plain
        launches (Warp compiles its kernels then) and is captured, which runs nothing; the later ticks replay the
        capture."""
        self.data.ctrl.assign(ctrl.astype(np.float32))
        if self.graph is None:
            self._steps()
            with wp.ScopedCapture() as capture:
                self._steps()
            self.graph = capture.graph
        else:
            wp.capture_launch(self.graph)
        # Copies: on the CPU device numpy() is a view of the buffers the next tick overwrites.
        return (
            self.sensordata.numpy().copy(),
            self.qpos.numpy().copy(),
            self.qvel.numpy().copy(),
            self.data.act.numpy().copy(),
        )

    def park(self, worlds: Sequence[int]) -> None:
        """Put diverged worlds back at their start, at rest, so that they cannot flood the contact memory the
        worlds share; their results are discarded."""
        if not worlds:
            return
        for name in ("qpos", "qvel", "act", "qacc_warmstart"):
            array = getattr(self.data, name)
            values = array.numpy().copy()
            values[worlds] = self.start[worlds] if name == "qpos" else 0.0
            array.assign(values)

    def overflow(self) -> np.ndarray:
        """Each world's :class:`mujoco_warp.OverflowType` bits since the start. (nworld,)."""
        return self.data.overflow.numpy()


def _unsound(qpos: np.ndarray, qvel: np.ndarray) -> Iterator[tuple[int, str] | None]:
    """For each world of a tick's qpos (steps, nworld, nq) and qvel (steps, nworld, nv): None, or the first step
    whose state is not finite or whose speed no servo or fall reaches, and which of the two."""
    finite = np.isfinite(qpos).all(axis=2) & np.isfinite(qvel).all(axis=2)  # (steps, nworld)
    fast = np.abs(np.where(np.isfinite(qvel), qvel, 0.0)).max(axis=2) > _MAX_SPEED
    for j in range(qpos.shape[1]):
        broken = np.flatnonzero(~finite[:, j] | fast[:, j])
        if not len(broken):
            yield None
            continue
        step = int(broken[0])
        yield step, ("a non-finite state" if not finite[step, j] else f"a speed above {_MAX_SPEED:g}")


def _diverged(tick: int, bad: tuple[int, str], steps_per_tick: int, timestep: float) -> DivergenceError:
    step, reason = bad
    t = (tick * steps_per_tick + step + 1) * timestep
    return DivergenceError(
        f"simulation diverged near t = {t:.3f} s (counted from the start of settling): {reason}; "
        "try a smaller --timestep"
    )
