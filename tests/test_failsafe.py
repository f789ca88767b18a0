"""The hardware walk fails safe: every fault the emulator can inject, a signal at any moment, the SDK's and our own
exceptions, a bus that vanishes — each ends in the requested on-exit state, read back over the bus, and is told in
one line. End to end through ROBOTIS's SDK: against the in-process emulator, and for the command line and the
vanishing bus against `hexgait hw emulate` in a process of its own."""

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

pytest.importorskip("dynamixel_sdk")

from emulated_bus import FAST_HOMING, RETRIES, servo_ids
from hexgait.controllers.base import Command, Controller
from hexgait.controllers.fixed import FixedGait
from hexgait.gait import GaitParameters
from hexgait.hardware.bus import ServoBus
from hexgait.hardware.emulator import BusEmulator, Faults
from hexgait.hardware.mapping import ServoMap
from hexgait.hardware.walker import DeadlineMissed, WalkFault, run_hardware_walk

pytestmark = pytest.mark.usefixtures("prompt_emulator")

CALM = 0.5  # s a tick may be late where the deadline is not what is tested: a busy test machine is not a slow bus
FAULT_AT = 2.5  # s after the first packet: the start-up checks and homing are over, the gait under way
GRID = [(protocol, on_exit) for protocol in (1, 2) for on_exit in ("hold", "release")]


def _torque(device, protocol, ids):
    """Torque Enable of every servo (servo ID → 0 or 1), read back over the bus through a port of its own."""
    bus = ServoBus(device, protocol, retries=RETRIES)
    try:
        torque = bus.torque(ids, wait=0.5)  # long enough for a bus slowed down on purpose
    finally:
        bus.close()
    assert sorted(torque) == sorted(ids), f"servos {sorted(set(ids) - set(torque))} did not answer"
    return {i: int(on) for i, on in torque.items()}


def _walk(robot, emulator, on_exit, gait=None, **options):
    bus = ServoBus(emulator.device, emulator.protocol, retries=options.pop("retries", RETRIES))
    options = {"homing_speed": FAST_HOMING, "late_budget": CALM} | options
    try:
        return run_hardware_walk(robot, gait or GaitParameters(), bus, on_exit=on_exit, **options)
    finally:
        bus.close()


def _wanted(on_exit):
    return 1 if on_exit == "hold" else 0


def _told(on_exit, verified):
    """The words that tell the user what became of the servos."""
    if verified:
        return {
            "hold": "servos hold their last goals (torque on, verified on all 24)",
            "release": "servos released (torque off, verified on all 24)",
        }[on_exit]
    return {
        "hold": "could not verify that the servos hold their last goals: the bus does not answer",
        "release": "the release (torque off) was sent but cannot be verified: the bus does not answer",
    }[on_exit]


# --- faults injected mid-walk: in-process emulator --------------------------------------------------------------


@pytest.mark.parametrize(("protocol", "on_exit"), GRID)
def test_corrupt_replies_stop_the_walk_in_the_requested_state(robot, protocol, on_exit):
    # every status packet arrives with a bad checksum or CRC, as on a damaged cable; writes still get through
    with BusEmulator(servo_ids(robot), protocol, Faults(corrupt_after=FAULT_AT)) as emulator:
        with pytest.raises(WalkFault) as fault:
            _walk(robot, emulator, on_exit)
        message = str(fault.value)
        assert "reading the servos' state failed 5 times ([TxRxResult] Incorrect status packet!)" in message
        assert "the walk stopped at tick" in message and _told(on_exit, verified=False) in message
        assert message.endswith("CUT THE POWER") == (on_exit == "release")
        assert 0 < len(fault.value.log.t) < 120  # the log until the stop
        emulator.faults.corrupt_after = None  # the cable mended: what did the servos keep?
        assert set(_torque(emulator.device, protocol, servo_ids(robot)).values()) == {_wanted(on_exit)}


@pytest.mark.parametrize(("protocol", "on_exit"), [(1, "hold"), (2, "release")])
def test_a_bus_gone_silent_stops_the_walk_in_the_requested_state(robot, protocol, on_exit):
    with BusEmulator(servo_ids(robot), protocol, Faults(silent_after=FAULT_AT)) as emulator:
        started = time.monotonic()
        with pytest.raises(WalkFault, match="There is no status packet") as fault:
            _walk(robot, emulator, on_exit)
        assert time.monotonic() - started < 30.0  # bounded retries, not a hang
        assert _told(on_exit, verified=False) in str(fault.value)
        emulator.faults.silent_after = None
        assert set(_torque(emulator.device, protocol, servo_ids(robot)).values()) == {_wanted(on_exit)}


@pytest.mark.parametrize(("protocol", "on_exit"), GRID)
def test_an_overload_during_the_walk_stops_it_in_the_requested_state(robot, protocol, on_exit):
    with BusEmulator(servo_ids(robot), protocol, Faults(overload={3: FAULT_AT})) as emulator:
        with pytest.raises(WalkFault, match=r"^servo alarm: 3 \(LF_tibia\): overload; the walk stopped at tick") as f:
            _walk(robot, emulator, on_exit)
        torque = _torque(emulator.device, protocol, servo_ids(robot))
    message = str(f.value)
    if on_exit == "release":
        assert message.endswith(_told("release", verified=True)) and set(torque.values()) == {0}
    elif protocol == 1:  # 1.0's Shutdown clears Torque Limit, not Torque Enable
        assert message.endswith(_told("hold", verified=True)) and set(torque.values()) == {1}
    else:  # 2.0's Shutdown switched the overloaded servo's torque off: said, not hidden
        assert message.endswith("(torque on, verified on 23 of 24); servo 3 (LF_tibia) with the torque off")
        assert torque[3] == 0 and {torque[i] for i in torque if i != 3} == {1}


def test_an_overload_while_moving_to_the_stance_stops_the_homing(robot):
    # homing at 0.3 rad/s takes seconds, the heaviest-loaded phase: its alarms are read at least once a second
    with BusEmulator(servo_ids(robot), 1, Faults(overload={3: 1.5})) as emulator:
        with pytest.raises(
            WalkFault, match=r"^servo alarm: 3 \(LF_tibia\): overload; the walk stopped while moving to the standing"
        ) as f:
            _walk(robot, emulator, "release", homing_speed=0.3)
        torque = _torque(emulator.device, 1, servo_ids(robot))
    assert str(f.value).endswith(_told("release", verified=True)) and set(torque.values()) == {0}


@pytest.mark.parametrize(("protocol", "on_exit"), GRID)
def test_an_overload_before_the_torque_is_on_is_refused_before_anything_moves(robot, protocol, on_exit):
    with BusEmulator(servo_ids(robot), protocol, Faults(overload={3: 0.0})) as emulator:
        with pytest.raises(
            WalkFault,
            match=r"^servo alarm before the torque was switched on: 3 \(LF_tibia\): overload; nothing was moved$",
        ):
            _walk(robot, emulator, on_exit)
        assert emulator.goal_log == []
        assert set(_torque(emulator.device, protocol, servo_ids(robot)).values()) == {0}


@pytest.mark.parametrize(("protocol", "on_exit"), [(1, "release"), (2, "hold")])
def test_a_bus_slowing_down_mid_walk_misses_the_deadline_and_stops_the_gait(robot, protocol, on_exit):
    # 0.5 s into the gait every reply comes 70 ms late: a tick lasts longer than the 50 ms period, and the lateness
    # grows until it passes the budget (100 ms here, so that a loaded test machine's own hiccups stay below it)
    with BusEmulator(servo_ids(robot), protocol) as emulator:

        def progress(line):
            if line.startswith("walking"):
                threading.Timer(0.5, lambda: setattr(emulator.faults, "delay", 0.07)).start()

        with pytest.raises(WalkFault) as fault:
            _walk(robot, emulator, on_exit, progress=progress, late_budget=0.1)
        assert isinstance(fault.value.__cause__, DeadlineMissed)
        message = str(fault.value)
        assert "the control loop missed its deadline while walking: tick" in message
        assert "(at most 100 ms, 200% of the 50 ms period); the measured period over the last" in message
        measured = float(message.split(" ticks is ")[1].split(" ms")[0])
        assert measured > 50.0
        assert message.endswith(_told(on_exit, verified=True))
        emulator.faults.delay = 0.0
        assert set(_torque(emulator.device, protocol, servo_ids(robot)).values()) == {_wanted(on_exit)}


def test_a_bug_of_ours_during_the_walk_is_a_fault_with_the_servos_left_safe(robot, monkeypatch):
    calls = []

    def broken(self, ids, wait=None):
        calls.append(1)
        if len(calls) > 10:
            return 1 / 0
        return original(self, ids, wait)

    original = ServoBus.read_state
    monkeypatch.setattr(ServoBus, "read_state", broken)
    with BusEmulator(servo_ids(robot), 1) as emulator:
        with pytest.raises(
            WalkFault,
            match=r"^unexpected error \(a bug in hexgait: please report it\): "
            r"ZeroDivisionError: division by zero \(tests/test_failsafe.py, line \d+, in broken\); "
            r"the walk stopped at tick \d+ of 120",
        ) as fault:
            _walk(robot, emulator, "release")
        assert isinstance(fault.value.__cause__, ZeroDivisionError)
        assert str(fault.value).endswith(_told("release", verified=True))
        assert set(_torque(emulator.device, 1, servo_ids(robot)).values()) == {0}


class _Overreaching(Controller):
    """A closed-loop controller that walks the fixed gait, then at ``tick`` asks for a joint past its limit."""

    def __init__(self, robot, gait, tick):
        self.fixed, self.gait, self.tick = FixedGait(robot, gait), gait, tick
        self.past = robot.joint_limits()[0, 1, 1] + 0.05  # LF femur, above its upper limit

    def stance(self):
        return self.fixed.stance()

    def reset(self):
        self.fixed.reset()

    def step(self, observation):
        command = self.fixed.step(observation)
        if observation.tick != self.tick:
            return command
        q = command.q.copy()
        q[0, 1] = self.past
        return Command(q, command.contact, command.feet_body)


@pytest.mark.parametrize(("protocol", "on_exit"), [(1, "release"), (2, "hold")])
def test_a_closed_loop_target_past_a_joint_limit_stops_the_walk_safely_unsent(robot, protocol, on_exit):
    gait = GaitParameters()
    with BusEmulator(servo_ids(robot), protocol) as emulator:
        with pytest.raises(
            WalkFault,
            match=r"^joint LF_femur \(servo 2\): target .* outside its joint limits .*; it was not sent; "
            r"the walk stopped at tick 5 of 120",
        ) as fault:
            _walk(robot, emulator, on_exit, gait, controller=_Overreaching(robot, gait, tick=5))
        assert str(fault.value).endswith(_told(on_exit, verified=True))
        assert len(fault.value.log.t) == 5  # ticks 0 to 4 were sent, not the fifth
        past = ServoMap.from_robot(robot).reading(1, robot.joint_limits()[0, 1, 1])
        assert all(goals[2] < past for _t, goals in emulator.goal_log)  # no goal beyond the limit reached the bus
        assert set(_torque(emulator.device, protocol, servo_ids(robot)).values()) == {_wanted(on_exit)}


class _Stalling(Controller):
    """A closed-loop controller that walks the fixed gait, but at ``tick`` takes ``seconds`` to decide."""

    def __init__(self, robot, gait, tick, seconds):
        self.fixed, self.gait, self.tick, self.seconds = FixedGait(robot, gait), gait, tick, seconds

    def stance(self):
        return self.fixed.stance()

    def reset(self):
        self.fixed.reset()

    def step(self, observation):
        if observation.tick == self.tick:
            time.sleep(self.seconds)
        return self.fixed.step(observation)


def test_a_closed_loop_step_too_slow_for_its_deadline_stops_the_walk_before_its_goals_leave(robot):
    # the tick's read was on time; its controller's step was not: the deadline holds when the goals would leave
    gait = GaitParameters()
    with BusEmulator(servo_ids(robot), 1) as emulator:
        with pytest.raises(WalkFault, match=r"missed its deadline while walking: tick 5 could leave only") as fault:
            _walk(robot, emulator, "release", gait, controller=_Stalling(robot, gait, tick=5, seconds=4 * CALM))
        assert isinstance(fault.value.__cause__, DeadlineMissed)
        assert len(fault.value.log.t) == 5  # ticks 0 to 4 were sent, not the late fifth
        assert set(_torque(emulator.device, 1, servo_ids(robot)).values()) == {_wanted("release")}


class _Watched(_Stalling):
    """:class:`_Stalling` that also notes each step's tick and each reset, in order."""

    def __init__(self, robot, gait, tick, seconds):
        super().__init__(robot, gait, tick, seconds)
        self.calls = []

    def reset(self):
        self.calls.append("reset")
        super().reset()

    def step(self, observation):
        self.calls.append(observation.tick)
        return super().step(observation)


def test_a_closed_loop_too_slow_for_the_rate_is_refused_before_anything_moves(robot):
    # the bus reads in time, but every step of the controller takes longer than the 50 ms period: the start-up
    # check times the read and the step together, as a closed loop's tick has them
    gait = GaitParameters()
    with BusEmulator(servo_ids(robot), 1) as emulator:
        controller = _Watched(robot, gait, tick=0, seconds=0.06)
        with pytest.raises(WalkFault, match=r"^the bus and the controller are too slow for 20 Hz: reading the state"):
            _walk(robot, emulator, "release", gait, controller=controller)
        assert emulator.goal_log == []
    assert controller.calls[-4:] == [0, 0, 0, "reset"]  # three rehearsed ticks, then the controller as it started


def test_the_rehearsed_ticks_are_undone_and_the_walk_steps_from_tick_0(robot):
    gait = GaitParameters()
    with BusEmulator(servo_ids(robot), 1) as emulator:
        controller = _Watched(robot, gait, tick=-1, seconds=0.0)
        log = _walk(robot, emulator, "release", gait, cycles=1, controller=controller)
    walked = controller.calls[controller.calls.index("reset", 1) + 1 :]
    assert walked == list(range(gait.ticks_per_cycle)) == list(range(len(log.t)))
    assert np.all(log.t_read <= log.t)  # a closed loop reads each tick's state before its goals leave


@pytest.mark.parametrize("protocol", [1, 2])
def test_the_sdk_tripping_over_a_short_reply_is_a_corrupt_reply_not_a_crash(robot, protocol, monkeypatch):
    # dynamixel-sdk indexes a status packet shorter than it expects and raises IndexError (the issue's crash)
    with BusEmulator(servo_ids(robot), protocol) as emulator:
        bus = ServoBus(emulator.device, protocol, retries=3)
        group_read_tx, status_rx = bus.firmware.group_read_tx, bus.firmware.status_rx
        asked = []  # the length of each group read

        def asking(sdk, packet, port, ids, address, length):
            asked.append(length)
            return group_read_tx(sdk, packet, port, ids, address, length)

        def short(sdk, packet, port, servo_id):
            if asked[-1:] == [bus.table.state_block[1]] and len(emulator.goal_log) > 15:
                return [][0]
            return status_rx(sdk, packet, port, servo_id)

        monkeypatch.setattr(bus.firmware, "group_read_tx", asking)
        monkeypatch.setattr(bus.firmware, "status_rx", short)
        with pytest.raises(
            WalkFault,
            match=r"^reading the servos' state failed 3 times \(\[TxRxResult\] "
            r"Incorrect status packet!\)",
        ) as fault:
            run_hardware_walk(robot, GaitParameters(), bus, on_exit="hold", homing_speed=FAST_HOMING, late_budget=CALM)
        bus.close()
        assert str(fault.value).endswith(_told("hold", verified=True))
        assert set(_torque(emulator.device, protocol, servo_ids(robot)).values()) == {1}


@pytest.mark.parametrize("protocol", [1, 2])
def test_a_late_reply_to_a_longer_read_is_not_taken_for_the_answer(robot, protocol):
    # the CI's 30 ms bus: replies to a state read still on their way when the release was read back passed, cut to
    # one byte by the SDK, for Torque Enable: "torque still on", read from Present Position's low byte. Here the
    # late replies are to a read from Model Number on, whose low byte is not 0 in either firmware.
    ids = servo_ids(robot)
    with BusEmulator(ids, protocol, Faults(delay=0.03)) as emulator:
        bus = ServoBus(emulator.device, protocol, retries=RETRIES)
        try:
            bus.set_torque(ids, False)
            model = bus.table.field("model_number")
            assert bus.firmware.group_read_tx(bus.sdk, bus.packet, bus.port, ids, model.address, 4) == 0
            bus.port.is_using = False  # its replies are left to come in late, after the next request has gone out
            torque = bus.torque(ids, wait=0.5)
        finally:
            bus.close()
    assert torque == dict.fromkeys(ids, False)


# --- signals: in-process emulator ---------------------------------------------------------------------------------


@contextlib.contextmanager
def _interrupted_after(seconds):
    """A SIGINT to this process ``seconds`` from now, unless the block has ended by then: a walk that stopped early
    fails its own test, not the next one."""
    timer = threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        yield
    finally:
        timer.cancel()


@pytest.mark.parametrize("on_exit", ["hold", "release"])
def test_a_signal_in_the_first_50_ms_is_a_clean_stop(robot, on_exit):
    with BusEmulator(servo_ids(robot), 1) as emulator:
        bus = ServoBus(emulator.device, 1, retries=RETRIES)
        with _interrupted_after(0.05):
            log = run_hardware_walk(robot, GaitParameters(), bus, on_exit=on_exit, late_budget=CALM)  # no exception
        bus.close()
        torque = _torque(emulator.device, 1, servo_ids(robot))
    assert log.stop_reason == "signal"
    if log.safe_state == "nothing was moved":  # stopped during the start-up checks, as on most machines
        assert emulator.goal_log == [] and set(torque.values()) == {0}
    else:  # a fast machine may have started homing
        assert log.safe_state == _told(on_exit, verified=True) and set(torque.values()) == {_wanted(on_exit)}


@pytest.mark.parametrize(("protocol", "on_exit"), [(1, "hold"), (2, "release")])
def test_a_signal_mid_walk_is_a_clean_stop_in_the_requested_state(robot, protocol, on_exit):
    with BusEmulator(servo_ids(robot), protocol) as emulator:
        with _interrupted_after(FAULT_AT):
            log = _walk(robot, emulator, on_exit)
        torque = _torque(emulator.device, protocol, servo_ids(robot))
    assert log.stop_reason == "signal" and 0 < len(log.t) < 120
    assert log.safe_state == _told(on_exit, verified=True) and set(torque.values()) == {_wanted(on_exit)}


# --- the command line, the emulator in a process of its own -----------------------------------------------------


class Emulator:
    """`hexgait hw emulate` in its own process; ``device`` is the first line it prints."""

    def __init__(self, *options):
        self.process = subprocess.Popen(
            [sys.executable, "-m", "hexgait", "hw", "emulate", *options],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        self.device = self.process.stdout.readline().strip()
        assert self.device.startswith("/dev/")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            self.process.wait(timeout=10)


def _hw_walk(device, *options):
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "hexgait",
            "hw",
            "walk",
            "--port",
            device,
            "--homing-speed",
            "4",
            "--retries",
            str(RETRIES),
            *options,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _finished(walker, timeout=120):
    out, err = walker.communicate(timeout=timeout)
    assert "Traceback" not in out + err, err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    return walker.returncode, out, err, errors


def _when_started(walker):
    """Wait for the walker's first line: its signal handlers are in place and the start-up checks begin."""
    assert walker.stdout.readline().startswith("checking the 24 servos")


@pytest.mark.parametrize(("protocol", "on_exit"), [(1, "release"), (2, "hold")])
def test_the_bus_vanishing_mid_walk_is_one_error_line_and_the_log_is_kept(tmp_path, protocol, on_exit):
    # the issue: a 32-line termios.error traceback, no error line, no attempt at the safe state
    record = tmp_path / "run.npz"
    with Emulator("--protocol", str(protocol)) as emulator:
        walker = _hw_walk(
            emulator.device,
            "--protocol",
            str(protocol),
            "--on-exit",
            on_exit,
            "--late-budget",
            "500",
            "--record",
            str(record),
        )
        _when_started(walker)
        time.sleep(3.0)
        emulator.process.kill()  # the adapter pulled out: the pty is gone
        emulator.process.wait(timeout=10)
        status, _out, err, errors = _finished(walker)
    assert status == 1 and len(errors) == 1, err
    assert errors[0].startswith("error: the serial port ") and "the walk stopped at tick" in errors[0]
    if on_exit == "release":  # nothing can be verified: the emulator is gone, and the user is told to cut the power
        assert "could not release the servos: the bus does not answer" in errors[0] and "CUT THE POWER" in errors[0]
    else:
        assert "could not verify that the servos hold their last goals: the bus does not answer" in errors[0]
    assert errors[0].endswith(f"what was sent and read until the stop is in {record}")
    log = np.load(record)
    assert 0 < len(log["t"]) < 120 and log["q"].shape[1] == 24
    assert json.loads(str(log["meta"]))["stop_reason"].startswith("the serial port ")


@pytest.mark.parametrize("delay", ["60"])
def test_a_slow_bus_at_start_up_is_a_machine_fault_and_nothing_moves(delay):
    # every reply later than the 50 ms control period: the walk cannot hold 20 Hz, and is refused before it moves
    with Emulator("--delay-ms", delay) as emulator:
        status, _out, err, errors = _finished(_hw_walk(emulator.device, "--on-exit", "release"))
        torque = _torque(emulator.device, 1, list(range(1, 25)))
    assert status == 1 and len(errors) == 1, err
    assert "the servos answer too late" in errors[0] or "the bus is too slow" in errors[0], errors[0]
    assert errors[0].endswith("nothing was moved") and set(torque.values()) == {0}


def test_the_issues_30_ms_late_bus_walks_on_schedule_or_is_refused_never_crashes():
    # the issue: --delay-ms 30 crashed with an IndexError from inside the SDK, all torques left on. A state read then
    # takes about 31 ms of the 50 ms period, near the SDK's own wait for a reply: as the machine's load has it, the
    # walk keeps its schedule to the end, or the late replies are a machine fault before anything moves
    with Emulator("--delay-ms", "30") as emulator:
        status, out, err, errors = _finished(_hw_walk(emulator.device, "--on-exit", "release"))
        torque = _torque(emulator.device, 1, list(range(1, 25)))
    assert "Traceback" not in err and set(torque.values()) == {0}
    if status == 0:
        assert errors == [] and "stopped: finished; servos released (torque off, verified on all 24)" in out, out
    else:  # refused at start-up, or stopped by the deadline on a hiccup of the machine: a machine fault, ended safe
        assert status == 1 and len(errors) == 1, err
        assert errors[0].endswith("nothing was moved") or "servos released (torque off, verified on all 24)" in err


@pytest.mark.parametrize("on_exit", ["hold", "release"])
def test_an_overload_before_torque_on_is_refused_from_the_command_line(on_exit):
    with Emulator("--overload", "3@0") as emulator:
        status, _out, err, errors = _finished(_hw_walk(emulator.device, "--on-exit", on_exit))
        torque = _torque(emulator.device, 1, list(range(1, 25)))
    assert status == 1 and errors == [
        "error: servo alarm before the torque was switched on: 3 (LF_tibia): overload; nothing was moved"
    ], err
    assert set(torque.values()) == {0}


def test_corrupt_replies_mid_walk_are_one_error_line_from_the_command_line(tmp_path):
    with Emulator("--protocol", "2", "--corrupt-after", "4") as emulator:
        walker = _hw_walk(
            emulator.device,
            "--protocol",
            "2",
            "--on-exit",
            "release",
            "--late-budget",
            "500",
            "--record",
            str(tmp_path / "run.npz"),
        )
        status, _out, err, errors = _finished(walker)
    assert status == 1 and len(errors) == 1, err
    assert "Incorrect status packet" in errors[0] and _told("release", verified=False) in errors[0]
    assert (tmp_path / "run.npz").exists()


def test_ctrl_c_50_ms_into_the_start_up_is_a_clean_stop():
    with Emulator() as emulator:
        walker = _hw_walk(emulator.device, "--on-exit", "release")
        _when_started(walker)
        time.sleep(0.05)
        walker.send_signal(signal.SIGINT)
        status, out, err, errors = _finished(walker, timeout=60)
        torque = _torque(emulator.device, 1, list(range(1, 25)))
    assert status == 0 and errors == [], err
    assert (
        "stopped: signal; nothing was moved" in out or "stopped: signal; servos released (torque off, verified" in out
    )
    assert set(torque.values()) == {0}


@pytest.mark.parametrize(("protocol", "on_exit"), [(1, "hold"), (2, "release")])
def test_ctrl_c_mid_walk_is_a_clean_stop_from_the_command_line(tmp_path, protocol, on_exit):
    with Emulator("--protocol", str(protocol)) as emulator:
        walker = _hw_walk(
            emulator.device,
            "--protocol",
            str(protocol),
            "--on-exit",
            on_exit,
            "--cycles",
            "3",
            "--late-budget",
            "500",
            "--record",
            str(tmp_path / "hw.npz"),
        )
        _when_started(walker)
        time.sleep(3.0)
        walker.send_signal(signal.SIGINT)
        status, out, err, errors = _finished(walker, timeout=60)
        torque = _torque(emulator.device, protocol, list(range(1, 25)))
    assert status == 0 and errors == [], err
    assert f"stopped: signal; {_told(on_exit, verified=True)}" in out
    assert set(torque.values()) == {_wanted(on_exit)}
    log = np.load(tmp_path / "hw.npz")
    assert 0 < len(log["t"]) < 360 and log["q"].shape[1] == 24
