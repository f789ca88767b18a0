"""The gait on the real robot: the very controllers, generator and kinematics of the simulation, driven from the
servos' state and sent to the servo bus at the control rate, with the safety a first power-up needs and a safe end
whatever happens (docs/hardware.md).

1. SIGINT and SIGTERM are turned into a request to stop before anything is sent (the command line does it first of
   all); from then on a signal at any moment is a clean stop.
2. An open-loop controller (the fixed gait) plans every tick first — the gait refuses unreachable targets and
   joint-limit violations, the servo map refuses ticks outside the servos' limits — so nothing moves unless the whole
   walk can be sent. A closed-loop controller is stepped every tick from an observation of the servos' state, read
   in one Bulk Read (1.0) or Sync Read (2.0) at the tick's moment (joint angles, speeds, and torques estimated from
   their load or current; no foot sensors, no IMU), and the targets it gives are checked and sent at once: a
   target that is not finite, outside its joint's limits or outside its servo's tick limits is a fault that stops
   the walk safely (6.), never clamped.
3. Start-up checks, before anything moves. Refused as mistakes of the set-up (:class:`~hexgait.errors.HexgaitError`,
   exit status 2): a missing servo (listing the IDs found and those expected), a servo at Status Return Level 0, in
   a mode that ignores Goal Position, or with firmware position limits narrower than the description's
   ``tick_limits``, a leg outside its limits. Refused as machine faults (:class:`WalkFault`, exit status 1): corrupt
   or late replies, a bus too slow for the control rate (the fastest of three state reads longer than a period; for
   a closed loop, of three rehearsed ticks: the read, the controller's step on the standing stance and the targets'
   check), an alarm (overload, overheating, input voltage) already raised. Return Delay Time is set to 0 where it
   is not.
4. The legs move slowly (``homing_speed``) in a straight line in joint space from wherever they are to the standing
   stance (where a closed-loop controller's robot then stands still for :data:`SETTLE_TIME`, as in the simulation,
   since it senses from the first tick; the alarms are read once a second meanwhile), then the gait runs: one Sync
   Write of all 24 goal positions per tick, tick k at k / rate on an absolute schedule; the state (position, speed,
   load) and the alarms its status packets carry read back every ``read_every`` ticks (an open-loop controller's
   after the goals, a closed-loop one's before).
5. The deadline: a tick that cannot leave within half a period of its moment (25 ms at 20 Hz) stops the walk, with
   the measured period; a closed loop's goals are checked as they leave, after the read and the controller's step.
   The schedule being absolute, the same rule bounds a rolling overrun: a loop x % slower than its rate is 50 %
   late after 50 / x ticks (10 %: 5 ticks, 0.25 s at 20 Hz).
6. Every path out — the end of the gait, a signal, a fault, any exception at all — leaves the servos in the
   ``on_exit`` state once a goal was sent: ``hold`` (torque on at the last goals) or ``release`` (Torque Enable 0),
   verified by reading Torque Enable back, and says so: "servos released (torque off, verified on all 24)", or what
   could not be done ("could not release the servos: the bus does not answer (…); CUT THE POWER"). Before the first
   goal nothing was moved and nothing is sent on the way out: the servos stay as they were found.
"""

from __future__ import annotations

import collections
import contextlib
import gc
import math
import signal
import time
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexgait import budget
from hexgait.controllers.base import Command, Controller, Observation, OpenLoopController, Plan
from hexgait.controllers.fixed import FixedGait
from hexgait.description import RobotDescription
from hexgait.errors import FaultError, HexgaitError
from hexgait.gait import GaitParameters
from hexgait.hardware.backend import DynamixelBackend, JointState
from hexgait.hardware.bus import BusError, ServoBus, exception_name
from hexgait.hardware.mapping import ServoMap
from hexgait.recording import Recording
from hexgait.settings import DEFAULT_SETTLE_TIME

ON_EXIT = ("hold", "release")
DEFAULT_HOMING_SPEED = 0.3  # rad/s of the fastest joint while moving to the stance
SETTLE_TIME = DEFAULT_SETTLE_TIME  # s a closed-loop controller's robot stands in the stance before the gait
MAX_LATE_BUDGET = 5.0  # s: the reply wait of a state read is a period plus the late budget
LATE_BUDGET = 0.5  # periods a tick may leave after its moment, by default, before the walk is stopped
_PACE_READS = 3  # state reads timed at start-up; the fastest must fit in a period
_BYTES_PER_TICK = 1024  # the log of a tick: 24 targets, goal ticks, angles, speeds and torques (an estimate)


class DeadlineMissed(FaultError):  # noqa: N818 - named for what happened
    """The control loop fell further behind its schedule than its budget allows."""


@dataclass(frozen=True)
class HardwareLog:
    """What a hardware walk sent and read. ``t`` (n,) s since the gait started, when each tick's goals left;
    ``t_read`` (n,) s, the middle of each tick's state read, between its request and its last reply (NaN without
    one); ``q_target`` (n, 24) rad sent at
    each tick, ``contact_planned`` (n, 6) the legs the controller had in support; ``q`` (rad), ``omega`` (rad/s),
    ``tau`` (N·m, from Present Load × stall torque with Protocol 1.0 or Present Current × Kt with 2.0) (n, 24) read
    back, NaN at ticks without a read; ``goal_ticks`` (n, 24); ``rate`` (Hz); ``stop_reason``: "finished",
    "signal", or the fault's cause; ``safe_state``: what became of the servos, as read back ("servos hold their last
    goals (torque on, verified on all 24)", "nothing was moved", …); ``events``: how many times each of the
    controller's reflexes fired (:meth:`~hexgait.controllers.base.Controller.events`; none for the fixed gait)."""

    t: np.ndarray
    t_read: np.ndarray
    q_target: np.ndarray
    contact_planned: np.ndarray
    goal_ticks: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    tau: np.ndarray
    rate: float
    stop_reason: str
    safe_state: str
    events: dict[str, int]

    def recording(self) -> Recording:
        """The log as a :class:`~hexgait.recording.Recording` (source ``hardware``), one row per control tick."""
        return Recording(
            source="hardware",
            dt=1.0 / self.rate,
            rate=self.rate,
            t=self.t,
            t_read=self.t_read,
            q_target=self.q_target,
            contact_planned=self.contact_planned,
            q=self.q,
            omega=self.omega,
            tau=self.tau,
            power=self.tau * self.omega,
            goal_ticks=self.goal_ticks,
        )


class WalkFault(FaultError):  # noqa: N818 - named like FaultError, whose kind it is
    """A hardware walk stopped by a fault: the message names the cause, where the walk was, and what became of the
    servos; ``log`` holds what was sent and read until then; ``__cause__`` is the original exception."""

    def __init__(self, message: str, log: HardwareLog) -> None:
        super().__init__(message)
        self.log = log


def check_walk(
    robot: RobotDescription,
    gait: GaitParameters,
    cycles: int = 1,
    read_every: int = 1,
    on_exit: str = "hold",
    homing_speed: float = DEFAULT_HOMING_SPEED,
    late_budget: float | None = None,
    controller: Controller | None = None,
) -> Plan | None:
    """Every refusal of :func:`run_hardware_walk` that needs no bus, to be made before a port is opened: the options,
    the walk's length (:mod:`hexgait.budget`: its log in memory, its time) and, for an open-loop controller (default
    the fixed gait), its whole plan — unreachable targets, joint limits, ticks outside the servos' limits. Returns that
    plan (None for a closed-loop controller); the arguments are those of :func:`run_hardware_walk`."""
    if on_exit not in ON_EXIT:
        raise HexgaitError(f"on-exit {on_exit!r}: choose hold or release")
    controller = controller or FixedGait(robot, gait)
    rate = controller.gait.rate
    if not 1 <= read_every <= rate:
        raise HexgaitError(
            f"read every {read_every} ticks: must be in [1, {math.floor(rate)}] at {rate:g} Hz, so that the alarms are "
            "read at least once a second"
        )
    if not 0 < homing_speed <= robot.servo.speed_limit:
        raise HexgaitError(f"homing speed {homing_speed} rad/s: must be in (0, {robot.servo.speed_limit:.3f}]")
    if late_budget is not None and not 0 < late_budget <= MAX_LATE_BUDGET:
        raise HexgaitError(
            f"late budget {late_budget * 1000:g} ms: must be in (0, {MAX_LATE_BUDGET * 1000:g}] ms (a longer one "
            "would stretch every state read as much)"
        )
    if not isinstance(controller, OpenLoopController) and read_every != 1:
        raise HexgaitError(f"read every {read_every} ticks: a closed-loop controller reads the state every tick")
    if cycles < 1:
        raise HexgaitError(f"cycles {cycles}: must be a whole number >= 1")
    ticks = cycles * controller.gait.ticks_per_cycle
    budget.check(
        f"a hardware walk of {cycles:,} cycles ({ticks:,} control ticks, {ticks / rate:,.0f} s at {rate:g} Hz)",
        memory=ticks * _BYTES_PER_TICK,
        seconds=ticks / rate,
    )
    servos = ServoMap.from_robot(robot)
    servos.to_ticks(controller.stance().q.reshape(24))  # refuses ticks outside the servos' limits
    if not isinstance(controller, OpenLoopController):
        return None
    plan = controller.plan(ticks)
    servos.to_ticks(plan.q.reshape(-1, 24))
    return plan


def run_hardware_walk(
    robot: RobotDescription,
    gait: GaitParameters,
    bus: ServoBus,
    cycles: int = 1,
    read_every: int = 1,
    on_exit: str = "hold",
    homing_speed: float = DEFAULT_HOMING_SPEED,
    progress: Callable[[str], None] | None = None,
    stop: StopOnSignal | None = None,
    late_budget: float | None = None,
    controller: Controller | None = None,
    plan: Plan | None = None,
) -> HardwareLog:
    """Walk ``cycles`` gait cycles on the robot behind ``bus``; see the module docstring for the safety rules.

    Args:
        gait: the gait (of ``controller``, when one is given).
        cycles: whole gait cycles to walk.
        read_every: read the state (and the alarms) every this many ticks, at most once per second's ticks.
        on_exit: "hold" or "release", the servos' state on every way out.
        homing_speed: rad/s of the fastest joint on the way to the standing stance.
        progress: called with a line for the user at each stage.
        stop: the signal handlers to honour, when the caller installed them earlier (the command line does, first
            thing); by default they are installed here, for the duration of the walk.
        late_budget: s a tick may leave after its moment before the walk is stopped (default
            :data:`LATE_BUDGET` periods: 25 ms at 20 Hz).
        controller: what tells the legs where to go (default: the paper's fixed gait, :class:`FixedGait`). A
            closed-loop controller reads the state every tick.
        plan: what :func:`check_walk` returned for these arguments, when the caller checked them before opening the
            bus (so that the walk is not planned twice); by default they are checked here.

    Returns the log when the gait finished or a signal stopped it (``stop_reason`` "finished" or "signal") and the
    servos were verified in the ``on_exit`` state. Raises :class:`~hexgait.errors.HexgaitError` for a refusal before
    anything moved, and :class:`WalkFault` for everything else.
    """
    controller = controller or FixedGait(robot, gait)
    stop = stop or StopOnSignal()
    with stop:  # from here on a signal, even while the walk is planned, is a clean stop
        if plan is None:
            plan = check_walk(robot, gait, cycles, read_every, on_exit, homing_speed, late_budget, controller)
        late_budget = LATE_BUDGET / controller.gait.rate if late_budget is None else late_budget
        backend = DynamixelBackend(robot, bus)
        walk = _Walk(
            robot, controller, plan, backend, cycles, read_every, on_exit, homing_speed, late_budget, progress, stop
        )
        try:
            with _without_collector_pauses():
                reason = walk.run()
        except HexgaitError as exc:
            if not walk.armed:
                raise  # a refusal: nothing was moved
            raise walk.fault(exc) from exc
        except BaseException as exc:  # whatever it is, the servos are left safe and the user told
            raise walk.fault(exc) from exc
        return walk.finish(reason)


def describe_exception(exc: BaseException) -> str:
    """One line naming what went wrong: hexgait's own errors by their message; anything else by who raised it, its
    type and message, and the line it came from."""
    if isinstance(exc, HexgaitError | FaultError):
        return str(exc)
    frames = traceback.extract_tb(exc.__traceback__)
    files = [Path(frame.filename).parts for frame in frames]
    if isinstance(exc, OSError) or type(exc).__module__ == "termios" or any("serial" in parts for parts in files):
        origin = "the serial port or the operating system failed"
    elif any("dynamixel_sdk" in parts for parts in files):
        origin = "the servo SDK failed"
    else:
        origin = "unexpected error (a bug in hexgait: please report it)"
    where = f" ({'/'.join(files[-1][-2:])}, line {frames[-1].lineno}, in {frames[-1].name})" if frames else ""
    return f"{origin}: {exception_name(exc)}: {exc}{where}"


@contextlib.contextmanager
def _without_collector_pauses() -> Iterator[None]:
    """No pause of Python's garbage collector in the control loop: a full collection of the 140,000 objects that
    NumPy, MuJoCo and hexgait leave takes over 100 ms on a busy machine (measured), two 20 Hz ticks. The objects alive
    before the walk are frozen out of its reach and the collector is off until the walk ends (the loop makes no
    cyclic garbage)."""
    enabled = gc.isenabled()
    gc.collect()
    gc.freeze()
    gc.disable()
    try:
        yield
    finally:
        gc.unfreeze()
        if enabled:
            gc.enable()


class StopOnSignal:
    """Turns SIGINT and SIGTERM into a request to stop (``requested``) inside a ``with`` block; nested blocks keep
    the outermost's handlers. Outside the main thread signals stay as they are."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: dict[int, Any] = {}
        self._depth = 0

    def __enter__(self) -> StopOnSignal:
        if self._depth == 0:
            for sig in (signal.SIGINT, signal.SIGTERM):
                try:
                    self._previous[sig] = signal.signal(sig, self._request)
                except ValueError:  # not the main thread
                    break
        self._depth += 1
        return self

    def __exit__(self, *exc: object) -> None:
        self._depth -= 1
        if self._depth == 0:
            for sig, handler in self._previous.items():
                signal.signal(sig, handler)
            self._previous.clear()

    def _request(self, *_: object) -> None:
        self.requested = True


class _Walk:
    """One walk: the targets, the start-up checks, homing, the gait, and the way out."""

    def __init__(
        self,
        robot: RobotDescription,
        controller: Controller,
        plan: Plan | None,
        backend: DynamixelBackend,
        cycles: int,
        read_every: int,
        on_exit: str,
        homing_speed: float,
        late_budget: float,
        progress: Callable[[str], None] | None,
        stop: StopOnSignal,
    ) -> None:
        self.robot, self.controller, self.gait, self.backend, self.stop = (
            robot,
            controller,
            controller.gait,
            backend,
            stop,
        )
        self.read_every, self.on_exit, self.homing_speed, self.late_budget = (
            read_every,
            on_exit,
            homing_speed,
            late_budget,
        )
        self.say = progress or (lambda _line: None)
        self.ids = backend.ids
        self.stance = controller.stance().q.ravel()
        self.ticks = cycles * self.gait.ticks_per_cycle
        self.plan: list[Command] | None = None
        if plan is not None:  # checked (check_walk), as the stance: every target reachable, within the servos' limits
            self.plan = [Command(plan.q[k], plan.contact[k], plan.feet_body[k]) for k in range(self.ticks)]
        controller.reset()
        self.period = 1.0 / self.gait.rate
        self.reply_wait = self.period + late_budget  # a state read any longer misses the next tick's deadline
        self.log = _Log(self.ticks, self.gait.rate)
        self.armed = False  # from the first goal sent on, every way out leaves the servos in the on_exit state
        self.where = "before anything was moved"

    def run(self) -> str:
        """From the start-up checks to the last tick: "finished", or "signal" when a stop was requested."""
        if self.stop.requested:
            return "signal"
        present = self._check_start()
        path = self._homing_path(present)
        if self.stop.requested:
            return "signal"
        self.armed = True
        self.where = "while moving to the standing stance"
        self.backend.send(self.backend.goal_ticks(present))
        self.backend.set_torque(True)
        schedule = _Schedule(self.period, self.late_budget, "while moving to the standing stance")
        if not isinstance(self.controller, OpenLoopController):  # it senses from tick 0: the robot must be still
            path = np.vstack([path, np.repeat(path[-1:], round(SETTLE_TIME * self.gait.rate), axis=0)])
        alarms_every = max(1, math.floor(self.gait.rate))  # the alarms read at least once a second, as while walking
        for k, ticks in enumerate(path):
            if self.stop.requested:
                return "signal"
            schedule.wait(k)
            self.backend.send(ticks)
            if k % alarms_every == alarms_every - 1:
                self._raise_alarms(self.backend.read(self.reply_wait))
        return self._gait()

    def _check_start(self) -> np.ndarray:
        """The start-up checks of the module docstring; the present joint angles (rad)."""
        self.say(f"checking the {len(self.ids)} servos ({self.backend.name})")
        present = self.backend.find()
        for check in (self.backend.check_goal_ranges, self._shorten_return_delay, self._check_pace_and_alarms):
            if self.stop.requested:
                break
            check()
        return present

    def _shorten_return_delay(self) -> None:
        line = self.backend.shorten_return_delay()
        if line:
            self.say(line)

    def _check_pace_and_alarms(self) -> None:
        """No alarm before the torque is on, and a tick that fits in a control period: the state read and, for a
        closed loop, the controller's step and the check of its targets (rehearsed on the standing stance, the
        controller reset afterwards)."""
        durations = []
        closed = self.plan is None
        for _ in range(_PACE_READS):
            began = time.perf_counter()
            state = self.backend.read(self.reply_wait)
            if closed:
                self._rehearse_step()
            durations.append(time.perf_counter() - began)
            if state.alarms:
                raise BusError(f"servo alarm before the torque was switched on: {self._alarm_text(state.alarms)}")
        if closed:
            self.controller.reset()
        fastest, servos = min(durations) * 1000, f"the state of the {len(self.ids)} servos"
        if fastest <= self.period * 1000:
            return
        if closed:
            what = (
                f"the bus and the controller are too slow for {self.gait.rate:g} Hz: reading {servos} and computing "
                f"the targets it leads to takes {fastest:.0f} ms (the fastest of {_PACE_READS} rehearsed ticks)"
            )
        else:
            what = (
                f"the bus is too slow for {self.gait.rate:g} Hz: reading {servos} takes {fastest:.0f} ms (the "
                f"fastest of {_PACE_READS} reads)"
            )
        raise BusError(f"{what}, longer than the {self.period * 1000:.0f} ms control period")

    def _rehearse_step(self) -> None:
        """A closed loop's work in a tick, but for the bus, on the standing stance (still, no torques)."""
        zeros = np.zeros((6, 4))
        self._step(Observation(0, 0.0, self.controller.stance().q.reshape(6, 4), zeros, zeros))

    def _step(self, observation: Observation) -> tuple[Command, np.ndarray]:
        """The controller's command for ``observation`` and its goal ticks (joint and tick limits: refused, not
        clamped)."""
        command = self.controller.step(observation)
        return command, self.backend.target_ticks(command.q.reshape(24))

    def _homing_path(self, start: np.ndarray) -> np.ndarray:
        """Goal ticks of a straight line in joint space from ``start`` to the stance, the fastest joint at the
        homing speed, one point per tick."""
        distance = float(np.max(np.abs(self.stance - start)))
        steps = max(1, math.ceil(distance / self.homing_speed / self.period))
        self.say(f"moving to the standing stance in {steps * self.period:.1f} s")
        path = start + np.linspace(0.0, 1.0, steps + 1)[1:, None] * (self.stance - start)
        return self.backend.goal_ticks(path)  # within limits at both ends, so all along the line: checked anyway

    def _gait(self) -> str:
        n = self.ticks
        self.say(f"walking {n} ticks at {self.gait.rate:g} Hz")
        schedule = _Schedule(self.period, self.late_budget, "while walking")
        for tick in range(n):
            if self.stop.requested:
                return "signal"
            self.where = f"at tick {tick} of {n} ({tick * self.period:.2f} s into the gait)"
            if self.plan is not None:  # planned and checked: sent on the tick, the state read after it
                command = self.plan[tick]
                ticks = self.backend.target_ticks(command.q.reshape(24))
                t = schedule.wait(tick)
                self.backend.send(ticks)
                self.log.sent(tick, t, command, ticks)
                if tick % self.read_every == 0:
                    self._read(tick, schedule)
            else:  # closed loop: the state read on the tick, the targets it leads to checked and sent at once
                schedule.wait(tick)
                state = self._read(tick, schedule)
                command, ticks = self._step(
                    Observation(tick, tick * self.period, *(x.reshape(6, 4) for x in (state.q, state.omega, state.tau)))
                )  # no foot sensors, no IMU
                t = schedule.leave(tick)  # the read and the step count against the deadline: checked as the goals leave
                self.backend.send(ticks)
                self.log.sent(tick, t, command, ticks)
        return "finished"

    def _read(self, tick: int, schedule: _Schedule) -> JointState:
        """The state read at ``tick`` and logged, dated by the middle of the read (the servos answer one after the
        other, so their states are of moments spread over it); an alarm in it stops the walk."""
        asked = schedule.now()
        state = self.backend.read(self.reply_wait)
        self.log.read(tick, (asked + schedule.now()) / 2.0, state)
        self._raise_alarms(state)
        return state

    def _raise_alarms(self, state: JointState) -> None:
        """An alarm in a state read stops the walk."""
        if state.alarms:
            raise BusError(f"servo alarm: {self._alarm_text(state.alarms)}")

    def _alarm_text(self, raised: dict[int, list[str]]) -> str:
        return "; ".join(f"{i} ({self.backend.joint_of(i)}): {', '.join(names)}" for i, names in raised.items())

    def _names(self, ids: list[int]) -> str:
        listed = ", ".join(f"{i} ({self.backend.joint_of(i)})" for i in ids)
        return f"servo {listed}" if len(ids) == 1 else f"servos {listed}"

    # --- the way out --------------------------------------------------------------------------------------------

    def finish(self, reason: str) -> HardwareLog:
        """The servos left safe after the gait finished or a signal stopped it; a state that could not be verified
        is a fault."""
        verified, safe = self.leave_safe()
        log = self.log.result(reason, safe, self.controller.events())
        if not verified:
            ended = "the gait finished" if reason == "finished" else "the walk was stopped by a signal"
            raise WalkFault(f"{ended}, but {safe}", log)
        return log

    def fault(self, exc: BaseException) -> WalkFault:
        """The servos left safe after ``exc``, and the fault that tells it."""
        cause = describe_exception(exc)
        _verified, safe = self.leave_safe()
        message = f"{cause}; {safe}" if not self.armed else f"{cause}; the walk stopped {self.where}; {safe}"
        return WalkFault(message, self.log.result(cause, safe, self.controller.events()))

    def leave_safe(self) -> tuple[bool, str]:
        """Put the servos in the ``on_exit`` state as far as the bus still carries it, and read Torque Enable back:
        (whether the state was verified on every servo, what became of them)."""
        if not self.armed:
            return True, "nothing was moved"
        failure: Exception | None = None
        if self.on_exit == "release":
            try:
                self.backend.set_torque(False)
            except Exception as exc:  # the bus is gone: the read-back says what is left
                failure = exc
        try:
            torque = self.backend.torque(self.reply_wait)
        except Exception as exc:  # reported, never raised: the fault comes first
            return False, self._unreachable(failure or exc, sent=failure is None)
        return self._verdict(torque)

    def _unreachable(self, exc: Exception, sent: bool) -> str:
        why = describe_exception(exc)
        if self.on_exit == "release":
            if sent:
                return (
                    "the release (torque off) was sent but cannot be verified: the bus does not answer "
                    f"({why}); CUT THE POWER"
                )
            return f"could not release the servos: the bus does not answer ({why}); CUT THE POWER"
        return (
            f"could not verify that the servos hold their last goals: the bus does not answer ({why}); while "
            "powered they hold them, out of reach: cut the power to stop them"
        )

    def _verdict(self, torque: dict[int, bool]) -> tuple[bool, str]:
        """What the Torque Enable read back says of the on-exit state."""
        release = self.on_exit == "release"
        n = len(self.ids)
        silent = [i for i in self.ids if i not in torque]
        wrong = [i for i in self.ids if i in torque and torque[i] == release]
        done = n - len(silent) - len(wrong)
        verified = f"all {n}" if done == n else f"{done} of {n}"
        if release:
            reached = f"servos released (torque off, verified on {verified})"
        else:
            reached = f"servos hold their last goals (torque on, verified on {verified})"
        if done == n:
            return True, reached
        problems = []
        if wrong:
            problems.append(f"{self._names(wrong)} with the torque {'still on' if release else 'off'}")
        if silent:
            problems.append(f"{self._names(silent)} not answering")
        if release:
            return False, f"could not release all the servos: {reached}; {'; '.join(problems)}; CUT THE POWER"
        return False, f"{reached}; {'; '.join(problems)}"


class _Schedule:
    """Tick k is due ``k · period`` after the first; one that cannot leave within ``budget`` s of its moment raises
    :class:`DeadlineMissed`, naming the period measured over the last second."""

    def __init__(self, period: float, budget: float, where: str) -> None:
        self.period, self.budget, self.where = period, budget, where
        self.started = time.perf_counter()
        self.recent: collections.deque[float] = collections.deque(maxlen=max(1, round(1.0 / period)))

    def wait(self, tick: int) -> float:
        """Sleep until tick's moment; the time it leaves, s since the first tick."""
        delay = self.started + tick * self.period - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
        t = self.leave(tick)
        self.recent.append(self.started + t)
        return t

    def now(self) -> float:
        """The time, s since the first tick."""
        return time.perf_counter() - self.started

    def leave(self, tick: int) -> float:
        """Check, as tick's goals are about to leave after the work done since its moment (a state read, a
        controller's step), that they are within the budget; the time they leave, s since the first tick."""
        due = self.started + tick * self.period
        now = time.perf_counter()
        if now - due > self.budget:
            raise DeadlineMissed(self._missed(tick, now, now - due))
        return now - self.started

    def _missed(self, tick: int, now: float, late: float) -> str:
        ms = 1000.0
        measured = (now - self.recent[0]) / len(self.recent)
        return (
            f"the control loop missed its deadline {self.where}: tick {tick} could leave only {late * ms:.0f} ms "
            f"after its moment (at most {self.budget * ms:.0f} ms, {self.budget / self.period:.0%} of the "
            f"{self.period * ms:.0f} ms period); the measured period over the last {len(self.recent)} ticks is "
            f"{measured * ms:.1f} ms, {measured / self.period - 1:+.0%} against the schedule (a slow bus, or a busy "
            "controller)"
        )


class _Log:
    def __init__(self, ticks: int, rate: float) -> None:
        self.rate = rate
        self.t, self.t_read = np.full(ticks, np.nan), np.full(ticks, np.nan)
        self.q_target = np.full((ticks, 24), np.nan)
        self.contact = np.zeros((ticks, 6), dtype=bool)
        self.goal_ticks = np.zeros((ticks, 24), dtype=int)
        self.q, self.omega, self.tau = (np.full((ticks, 24), np.nan) for _ in range(3))
        self.count = 0

    def sent(self, tick: int, t: float, command: Command, ticks: np.ndarray) -> None:
        self.t[tick], self.q_target[tick], self.goal_ticks[tick] = t, command.q.reshape(24), ticks
        self.contact[tick] = command.contact
        self.count = tick + 1

    def read(self, tick: int, at: float, state: JointState) -> None:
        self.t_read[tick] = at
        self.q[tick], self.omega[tick], self.tau[tick] = state.q, state.omega, state.tau

    def result(self, reason: str, safe_state: str, events: dict[str, int]) -> HardwareLog:
        n = self.count
        return HardwareLog(
            self.t[:n],
            self.t_read[:n],
            self.q_target[:n],
            self.contact[:n],
            self.goal_ticks[:n],
            self.q[:n],
            self.omega[:n],
            self.tau[:n],
            self.rate,
            reason,
            safe_state,
            events,
        )
