"""The gait on the real robot: the very generator and kinematics of the simulation, sent to the servo bus at the
control rate, with the safety a first power-up needs.

1. Every tick's targets are computed first — the gait refuses unreachable targets and joint-limit violations, the
   servo map refuses ticks outside the servos' limits — so nothing moves unless the whole walk can be sent.
2. The bus is scanned; a missing servo stops the start, listing the IDs found and those expected.
3. The legs move slowly (``homing_speed``) in a straight line in joint space from wherever they are to the standing
   stance, then the gait runs: one Sync Write of all 24 goal positions per tick; the state (position, speed, load)
   read back every ``read_every`` ticks; the servos' alarms checked once a second.
4. Ctrl-C or SIGTERM stops the gait where it is (the servos hold their last goals); a communication failure that
   survives the bus's retries, or a servo alarm, stops it too. On every stop the servos are left in the configured
   state: torque held at the current goals, or released.
"""

from __future__ import annotations

import contextlib
import math
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hexgait.description import RobotDescription
from hexgait.errors import HexgaitError
from hexgait.gait import GaitGenerator, GaitParameters
from hexgait.hardware.bus import BusError, ServoBus
from hexgait.hardware.mapping import ServoMap

ON_EXIT = ("hold", "release")
DEFAULT_HOMING_SPEED = 0.3  # rad/s of the fastest joint while moving to the stance
_ALARM_PERIOD = 1.0  # s between alarm checks


class MissingServos(HexgaitError):  # noqa: N818 - it is a refusal to start
    """Some expected servos do not answer."""


@dataclass(frozen=True)
class HardwareLog:
    """What a hardware walk sent and read. ``t`` (n,) s since the gait started; ``q_target`` (n, 24) rad sent at
    each tick; ``q`` (rad), ``omega`` (rad/s), ``tau`` (N·m, from Present Load × stall torque with Protocol 1.0 or
    Present Current × Kt with 2.0) (n, 24) read back, NaN at ticks without a read; ``goal_ticks`` (n, 24);
    ``stop_reason``: "finished", "signal", or the fault's message."""

    t: np.ndarray
    q_target: np.ndarray
    goal_ticks: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    tau: np.ndarray
    stop_reason: str


def run_hardware_walk(
    robot: RobotDescription,
    gait: GaitParameters,
    bus: ServoBus,
    cycles: int = 1,
    read_every: int = 1,
    on_exit: str = "hold",
    homing_speed: float = DEFAULT_HOMING_SPEED,
    progress: Callable[[str], None] | None = None,
) -> HardwareLog:
    """Walk ``cycles`` gait cycles on the robot behind ``bus``; see the module docstring for the safety rules."""
    if on_exit not in ON_EXIT:
        raise HexgaitError(f"on-exit {on_exit!r}: choose hold or release")
    if read_every < 1:
        raise HexgaitError(f"read every {read_every} ticks: must be >= 1")
    if not 0 < homing_speed <= robot.servo.speed_limit:
        raise HexgaitError(f"homing speed {homing_speed} rad/s: must be in (0, {robot.servo.speed_limit:.3f}]")
    servos = ServoMap.from_robot(robot)
    ids = [int(i) for i in servos.ids]
    generator = GaitGenerator(robot, gait)
    stance = generator.standing_stance().q.ravel()
    targets = np.array([generator.step().q.ravel() for _ in range(cycles * gait.ticks_per_cycle)])
    goal_ticks = servos.to_ticks(targets)  # refuses before anything moves
    servos.to_ticks(stance)

    found = bus.scan(ids)
    missing = [i for i in ids if i not in found]
    if missing:
        raise MissingServos(
            f"servos {missing} do not answer ({', '.join(servos.joint_of(i) for i in missing)}); "
            f"found {sorted(found)}, expected {ids}; nothing was moved"
        )
    period = 1.0 / gait.rate
    stop = _StopOnSignal()
    log = _Log(len(targets))
    reason = "finished"
    try:
        with stop:
            present = servos.to_angles(np.array([found[i].position for i in ids]))
            bus.sync_write("goal_position", dict(zip(ids, servos.to_ticks(present), strict=True)))
            bus.set_torque(ids, True)
            _home(bus, servos, ids, present, stance, homing_speed, period, stop, progress)
            if progress:
                progress(f"walking {cycles} cycle(s), {len(targets)} ticks at {gait.rate:g} Hz")
            started = time.perf_counter()
            last_alarm_check = started
            for tick, ticks in enumerate(goal_ticks):
                if stop.requested:
                    reason = "signal"
                    break
                _wait_until(started + tick * period)
                bus.sync_write("goal_position", dict(zip(ids, ticks, strict=True)))
                log.sent(tick, time.perf_counter() - started, targets[tick], ticks)
                if tick % read_every == 0:
                    position, speed, load, _temperature = bus.read_state(ids)
                    torque = load * (robot.servo.stall_torque if bus.protocol == 1 else robot.servo.torque_constant)
                    log.read(tick, servos.to_angles(position), speed * servos.directions, torque * servos.directions)
                if time.perf_counter() - last_alarm_check >= _ALARM_PERIOD:
                    last_alarm_check = time.perf_counter()
                    raised = bus.alarms(ids)
                    if raised:
                        raise BusError(
                            "servo alarm: "
                            + "; ".join(f"{i} ({servos.joint_of(i)}): {', '.join(a)}" for i, a in raised.items())
                        )
    except BusError as exc:
        _leave_safe(bus, ids, on_exit)
        raise BusError(f"{exc}; the gait was stopped and the servos {_state(on_exit)}") from None
    _leave_safe(bus, ids, on_exit)
    return log.result(reason)


def _home(
    bus: ServoBus,
    servos: ServoMap,
    ids: list[int],
    start: np.ndarray,
    stance: np.ndarray,
    speed: float,
    period: float,
    stop: _StopOnSignal,
    progress: Callable[[str], None] | None,
) -> None:
    """Straight line in joint space from ``start`` to the stance, the fastest joint at ``speed``."""
    distance = float(np.max(np.abs(stance - start)))
    steps = max(1, math.ceil(distance / speed / period))
    if progress:
        progress(f"moving to the standing stance in {steps * period:.1f} s")
    path = start + np.linspace(0.0, 1.0, steps + 1)[1:, None] * (stance - start)
    path_ticks = servos.to_ticks(path)  # within limits at both ends, so all along the line: checked anyway
    began = time.perf_counter()
    for k, ticks in enumerate(path_ticks):
        if stop.requested:
            return
        _wait_until(began + k * period)
        bus.sync_write("goal_position", dict(zip(ids, ticks, strict=True)))


def _leave_safe(bus: ServoBus, ids: list[int], on_exit: str) -> None:
    """Hold the last goals (nothing to send) or release the torque; a dead bus cannot be helped, only reported."""
    if on_exit == "release":
        with contextlib.suppress(BusError):  # a Sync Write expects no answer; if even sending fails, the bus is gone
            bus.set_torque(ids, False)


def _state(on_exit: str) -> str:
    return "hold their last goals" if on_exit == "hold" else "were released (torque off)"


def _wait_until(moment: float) -> None:
    delay = moment - time.perf_counter()
    if delay > 0:
        time.sleep(delay)


class _StopOnSignal:
    """Turns SIGINT and SIGTERM into a request to stop at the next tick, inside a ``with`` block."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: dict[int, object] = {}

    def __enter__(self) -> _StopOnSignal:
        for sig in (signal.SIGINT, signal.SIGTERM):
            with contextlib.suppress(ValueError):  # not the main thread: signals stay as they are
                self._previous[sig] = signal.signal(sig, self._request)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)

    def _request(self, *_: object) -> None:
        self.requested = True


class _Log:
    def __init__(self, ticks: int) -> None:
        self.t = np.full(ticks, np.nan)
        self.q_target = np.full((ticks, 24), np.nan)
        self.goal_ticks = np.zeros((ticks, 24), dtype=int)
        self.q, self.omega, self.tau = (np.full((ticks, 24), np.nan) for _ in range(3))
        self.count = 0

    def sent(self, tick: int, t: float, q: np.ndarray, ticks: np.ndarray) -> None:
        self.t[tick], self.q_target[tick], self.goal_ticks[tick] = t, q, ticks
        self.count = tick + 1

    def read(self, tick: int, q: np.ndarray, omega: np.ndarray, tau: np.ndarray) -> None:
        self.q[tick], self.omega[tick], self.tau[tick] = q, omega, tau

    def result(self, reason: str) -> HardwareLog:
        n = self.count
        return HardwareLog(
            self.t[:n], self.q_target[:n], self.goal_ticks[:n], self.q[:n], self.omega[:n], self.tau[:n], reason
        )
