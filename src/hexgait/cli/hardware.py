"""`hexgait hw walk | emulate | scan`: the gait on a Dynamixel MX-106 bus, and a bus emulator to try it on."""

from __future__ import annotations

import argparse
import gc
import signal
import sys
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hexgait.cli.arguments import add_json_option, add_robot_option, number
from hexgait.cli.gait import add_gait_options, cycles, gait_options
from hexgait.cli.options import add_parameter_options, parameter_options
from hexgait.cli.output import emit_json
from hexgait.cli.paths import RECORDING, output_file
from hexgait.description import RobotDescription, load_robot
from hexgait.errors import FaultError, HexgaitError
from hexgait.scenario import effective_parameters, gait_parameters

if TYPE_CHECKING:
    from hexgait.controllers.base import Controller
    from hexgait.gait import GaitParameters
    from hexgait.hardware.emulator import Faults
    from hexgait.physics.realtime import RealTimeRobot

_MAX_ID = 252  # the largest Dynamixel ID (253 is reserved, 254 broadcast)
# What `hexgait walk` may choose of a controller's senses; on the bus the servos' readings are all there is.
_SIMULATED_SENSING = ("--sensing", "--sensor-delay", "--sensor-noise", "--sensor-seed")
_BODY_PARAMETERS = ("terrain", "grid_spacing", "heading_deg", "friction", "servo", "timestep")  # of --physics
_BODY_DEFAULTS = {"servo": "mx106"}  # the emulated servos' own law
_MAX_LAG_MS = "250"  # the simulation may trail the host clock by this much before it stops
# The bus thread and the physics thread share the interpreter: hand it over every 0.5 ms rather than 5 ms, so that
# a reply waits no longer for the physics than a servo's would.
_SWITCH_INTERVAL = 0.0005


def register(commands: argparse._SubParsersAction) -> None:
    hw = commands.add_parser("hw", help="the real robot: Dynamixel MX-106 servo bus")
    actions = hw.add_subparsers(dest="action", required=True, metavar="ACTION")

    walk = actions.add_parser("walk", help="run the gait on the servo bus (the simulation's code path)")
    _add_bus_options(walk)
    walk.add_argument("--read-every", default="1", metavar="N", help="read position and load every N ticks (1)")
    walk.add_argument(
        "--on-exit",
        default="hold",
        choices=("hold", "release"),
        help="on any stop: hold the torque at the last goals, or release it (default hold)",
    )
    walk.add_argument(
        "--homing-speed",
        default="0.3",
        metavar="RAD_S",
        help="fastest joint speed while moving to the stance, rad/s (default 0.3)",
    )
    walk.add_argument(
        "--late-budget",
        metavar="MS",
        help="stop when a tick leaves more than MS after its moment (default: half a control period, 25 ms at 20 Hz)",
    )
    walk.add_argument("--record", metavar="FILE.npz", help="save what was sent and read, even after a fault")
    _add_controller_options(walk)
    add_gait_options(walk)
    add_robot_option(walk)
    add_json_option(walk)
    walk.set_defaults(handler=run_hw_walk)

    emulate = actions.add_parser("emulate", help="emulate a chain of MX-106 servos on a pseudo-terminal")
    emulate.add_argument("--protocol", type=int, default=1, choices=(1, 2), help="protocol version (default 1)")
    emulate.add_argument("--missing", default="", metavar="IDS", help="servos that never answer, e.g. 7,8")
    emulate.add_argument("--corrupt-every", default="0", metavar="N", help="corrupt every N-th status packet")
    emulate.add_argument("--corrupt-after", metavar="S", help="corrupt every status packet from S seconds on")
    emulate.add_argument("--delay-ms", default="0", metavar="MS", help="delay before every reply")
    emulate.add_argument("--silent-after", metavar="S", help="stop answering S seconds after the first packet")
    emulate.add_argument("--overload", default="", metavar="ID@S,...", help="servo ID raises overload after S s")
    emulate.add_argument(
        "--baud",
        metavar="BPS",
        help="model the bus's timing at BPS bits/s: 10 bits a byte, one packet at a time (default: not modelled)",
    )
    emulate.add_argument(
        "--physics",
        action="store_true",
        help="the servos drive the simulated robot (MuJoCo, in real time) instead of moving by themselves",
    )
    emulate.add_argument(
        "--record", metavar="FILE.npz", help="with --physics: save the simulated robot's recording when stopped"
    )
    emulate.add_argument(
        "--max-lag",
        metavar="MS",
        help=f"with --physics: stop when the simulation trails the host clock by more than MS (default {_MAX_LAG_MS})",
    )
    add_parameter_options(emulate, "physics", only=_BODY_PARAMETERS, defaults=_BODY_DEFAULTS)
    add_robot_option(emulate)
    emulate.set_defaults(handler=run_hw_emulate)

    scan = actions.add_parser("scan", help="list the servos on the bus: model, firmware, position")
    _add_bus_options(scan)
    scan.add_argument("--ids", default="0:30", metavar="FIRST:LAST", help="IDs to ping (default 0:30)")
    add_json_option(scan)
    scan.set_defaults(handler=run_hw_scan)


def _add_bus_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("bus")
    group.add_argument("--port", required=True, metavar="DEV", help="serial device, e.g. /dev/ttyUSB0")
    group.add_argument("--protocol", type=int, default=1, choices=(1, 2), help="1 (MX-106T default) or 2")
    group.add_argument("--baud", default="1000000", metavar="BPS", help="baud rate (default 1000000)")
    group.add_argument("--retries", default="3", metavar="N", help="tries of every exchange (default 3)")


def _add_controller_options(parser: argparse.ArgumentParser) -> None:
    from hexgait.controllers.reflexes import PIECES
    from hexgait.controllers.registry import CONTROLLERS

    group = parser.add_argument_group("controller")
    group.add_argument(
        "--controller",
        default="fixed",
        choices=tuple(CONTROLLERS),
        help="fixed: the paper's gait, planned and checked before anything moves; reactive: stepped every tick from "
        "the servos' state, foot contact estimated from their load or current (default fixed)",
    )
    group.add_argument(
        "--reactive-disable",
        default="",
        metavar="PIECES",
        help=f"pieces of the reactive controller switched off, comma-separated: {', '.join(PIECES)} (default none)",
    )
    for option in _SIMULATED_SENSING:
        group.add_argument(option, action=_NotOnTheBus, help=argparse.SUPPRESS)


class _NotOnTheBus(argparse.Action):
    """A sensing option of the simulation, which the bus cannot honour: refused in one line."""

    def __call__(
        self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any, option: str | None = None
    ) -> None:
        parser.error(
            f"{option}: on the servo bus a controller gets what the servos report on each tick — foot forces estimated "
            "from their load or current (the robot has no foot sensors, no IMU), nothing to choose"
        )


def _controller(args: argparse.Namespace, robot: RobotDescription, gait: GaitParameters) -> Controller:
    from hexgait.controllers.reflexes import parse_disabled
    from hexgait.controllers.registry import make_controller

    return make_controller(args.controller, robot, gait, parse_disabled(args.reactive_disable))


def _whole(text: str, what: str, low: int = 0) -> int:
    value = number(text, what)
    if value != int(value) or value < low:
        raise HexgaitError(f"{what} {text!r}: must be a whole number >= {low}")
    return int(value)


def _bus(args: argparse.Namespace) -> Any:
    from hexgait.hardware.bus import ServoBus

    return ServoBus(args.port, args.protocol, _whole(args.baud, "baud rate"), _whole(args.retries, "retries", 1))


def run_hw_walk(args: argparse.Namespace) -> None:
    from hexgait.hardware.walker import StopOnSignal

    with StopOnSignal() as stop:  # first of all: from here on a signal is a clean stop, never a traceback
        if args.record:
            output_file(args.record, "--record", RECORDING)  # before anything moves: the log must not be lost
        log = _walk(args, stop)
        _record(args, log)
        rate = (len(log.t) - 1) / (log.t[-1] - log.t[0]) if len(log.t) > 1 else 0.0
        reflexes = {f"reflex_{name}": count for name, count in log.events.items()}
        if args.json:
            emit_json(
                {
                    "ticks": len(log.t),
                    "tick_rate_hz": rate,
                    "stop_reason": log.stop_reason,
                    "safe_state": log.safe_state,
                    "controller": args.controller,
                    **reflexes,
                }
            )
            return
        if reflexes:
            print("reflexes: " + ", ".join(f"{name} {count}" for name, count in log.events.items()))
        print(f"{len(log.t)} ticks sent at {rate:.2f} Hz; stopped: {log.stop_reason}; {log.safe_state}")


def _walk(args: argparse.Namespace, stop: Any) -> Any:
    """The walk the options describe; a fault leaves with its log recorded (``--record``), where it is wanted most."""
    from hexgait.hardware.walker import WalkFault, check_walk, run_hardware_walk

    robot = load_robot(args.robot)
    gait = gait_parameters(gait_options(args))
    walk_cycles, read_every = cycles(args), _whole(args.read_every, "read every", 1)
    homing_speed = number(args.homing_speed, "homing speed")
    late_budget = None if args.late_budget is None else number(args.late_budget, "late budget") / 1000.0
    controller = _controller(args, robot, gait)
    plan = check_walk(  # before the port is opened
        robot, gait, walk_cycles, read_every, args.on_exit, homing_speed, late_budget, controller
    )
    bus = _bus(args)
    say = None if args.json else (lambda line: print(line, flush=True))
    try:
        return run_hardware_walk(
            robot,
            gait,
            bus,
            walk_cycles,
            read_every,
            args.on_exit,
            homing_speed,
            say,
            stop,
            late_budget,
            controller,
            plan,
        )
    except WalkFault as fault:
        raise FaultError(f"{fault}{_record(args, fault.log)}") from None
    finally:
        bus.close()


def _record(args: argparse.Namespace, log: Any) -> str:
    """Write ``--record``; a note for the fault message: where the log went, or why it could not be written."""
    if not args.record:
        return ""
    from hexgait.recording import save_recording

    path = Path(args.record)
    meta = {
        "port": args.port,
        "protocol": args.protocol,
        "stop_reason": log.stop_reason,
        "safe_state": log.safe_state,
        "settings": {**gait_options(args), "controller": args.controller, "reactive_disable": args.reactive_disable},
        "reflexes": log.events,
    }
    try:
        save_recording(log.recording(), path, load_robot(args.robot), meta)
    except OSError as exc:
        note = f"; the record could not be written to {path}: {exc}"
        if log.stop_reason in ("finished", "signal"):
            raise HexgaitError(note.removeprefix("; ")) from None
        return note
    return f"; what was sent and read until the stop is in {path}"


def run_hw_emulate(args: argparse.Namespace) -> None:
    from hexgait.hardware.emulator import BusEmulator, Faults

    robot = load_robot(args.robot)
    ids = [i for leg in robot.legs for i in leg.servo_ids]
    faults = Faults(
        missing={_whole(i, "missing ID") for i in args.missing.split(",") if i.strip()},
        corrupt_every=_whole(args.corrupt_every, "corrupt every"),
        corrupt_after=None if args.corrupt_after is None else number(args.corrupt_after, "corrupt after"),
        delay=number(args.delay_ms, "delay") / 1000.0,
        silent_after=None if args.silent_after is None else number(args.silent_after, "silent after"),
        overload=dict(_overload(item) for item in args.overload.split(",") if item.strip()),
    )
    baud = None if args.baud is None else _whole(args.baud, "baud rate", 1)
    if args.physics:
        _emulate_body(args, robot, ids, faults, baud)
        return
    given = [name for name in ("record", "max_lag", *_BODY_PARAMETERS) if _given(args, name)]
    if given:
        option = "--" + given[0].replace("_", "-")
        raise HexgaitError(f"{option} goes with --physics: without it the servos drive no simulated robot")
    done = _until_signal()
    with BusEmulator(ids, args.protocol, faults, baud=baud) as emulator:
        print(emulator.device, flush=True)  # the first line: the device to open
        sys.stderr.write(f"emulating {_chain(ids, args.protocol, baud)}; stop with Ctrl-C\n")
        done.wait()


def _emulate_body(
    args: argparse.Namespace, robot: RobotDescription, ids: list[int], faults: Faults, baud: int | None
) -> None:
    """The servos on the simulated robot until a signal; its recording (``--record``) once stopped. A simulation
    that cannot keep up with real time stops, says so, and leaves the bus silent until the signal."""
    from hexgait.hardware.emulator import BusEmulator
    from hexgait.hardware.plant import Body
    from hexgait.physics.realtime import RealTimeRobot
    from hexgait.scenario import walk_settings

    record = output_file(args.record, "--record", RECORDING) if args.record else None
    max_lag = number(args.max_lag or _MAX_LAG_MS, "max lag") / 1000.0
    parameters = parameter_options(args, "physics")
    settings = walk_settings(parameters)
    done = _until_signal()
    sys.setswitchinterval(_SWITCH_INTERVAL)
    with (
        RealTimeRobot(robot, settings, max_lag, record=record is not None) as world,
        BusEmulator(ids, args.protocol, faults, Body(robot, world), baud) as emulator,
    ):
        gc.collect()
        gc.freeze()  # what exists now is never collected: no collector pause stalls a reply (see walker.py)
        print(emulator.device, flush=True)  # the first line: the device to open
        sys.stderr.write(
            f"emulating {_chain(ids, args.protocol, baud)} on the simulated robot (terrain {settings.terrain.spec}, "
            f"servo law {settings.servo}, {settings.physics_timestep * 1000:g} ms steps) in real time; "
            "stop with Ctrl-C\n"
        )
        while not done.wait(0.05) and world.failure is None:
            pass  # the bus and the physics serve in their own threads
        if world.failure is not None:
            sys.stderr.write(f"{world.failure}; the simulation has stopped and the bus is silent\n")
            done.wait()
    torque = {servo_id: servo.get("torque_enable") for servo_id, servo in emulator.servos.items()}
    if record is not None:
        _record_body(record, robot, world, parameters, args.protocol, baud, torque)
    if world.failure is not None:
        raise FaultError(world.failure)


def _record_body(
    path: Path,
    robot: RobotDescription,
    world: RealTimeRobot,
    parameters: dict[str, Any],
    protocol: int,
    baud: int | None,
    torque: dict[int, int],
) -> None:
    from hexgait.recording import save_recording

    recording = world.recording()
    if recording is None:
        raise FaultError(f"no physics step was simulated: nothing to record in {path}")
    meta = {
        "settings": effective_parameters(parameters),
        "emulator": {
            "protocol": protocol,
            "baud": baud,
            "stop_reason": world.failure or "signal",
            "torque_enable": {str(servo_id): on for servo_id, on in torque.items()},
        },
    }
    save_recording(recording, path, robot, meta)
    sys.stderr.write(f"recording of {recording.t[-1]:.1f} s written to {path}\n")


def _given(args: argparse.Namespace, name: str) -> bool:
    """Whether option ``name`` was given a value other than its default."""
    value = getattr(args, name)
    return value is not None and value != _BODY_DEFAULTS.get(name)


def _chain(ids: list[int], protocol: int, baud: int | None) -> str:
    timing = "its timing not modelled" if baud is None else f"at {baud:,} bit/s"
    return f"{len(ids)} MX-106 servos (IDs {min(ids)}-{max(ids)}), protocol {protocol}, {timing}"


def _until_signal() -> threading.Event:
    """An event that SIGINT or SIGTERM sets."""
    done = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: done.set())
    return done


def _overload(item: str) -> tuple[int, float]:
    servo, sep, after = item.partition("@")
    if not sep:
        raise HexgaitError(f"overload {item!r}: need ID@SECONDS, e.g. 7@2.5")
    return _whole(servo, "overload ID"), number(after, "overload time")


def run_hw_scan(args: argparse.Namespace) -> None:
    from hexgait.hardware.walker import describe_exception

    try:
        low, high = (int(part) for part in args.ids.split(":"))
    except ValueError:  # not two parts, or not whole numbers
        raise HexgaitError(f"--ids {args.ids!r}: need FIRST:LAST, two whole numbers, e.g. 0:30") from None
    if not 0 <= low <= high <= _MAX_ID:
        raise HexgaitError(f"--ids {args.ids!r}: need 0 <= FIRST <= LAST <= {_MAX_ID} (Dynamixel IDs)")
    ids = list(range(low, high + 1))
    bus = _bus(args)
    try:
        found = bus.scan(ids)
    except (HexgaitError, FaultError):
        raise
    except Exception as exc:  # the scan moves nothing, but says what failed in one line
        raise FaultError(describe_exception(exc)) from None
    finally:
        bus.close()
    if args.json:
        emit_json([vars(info) for info in found.values()])
        return
    print(f"{len(found)} servos on {args.port} (protocol {args.protocol}, IDs {ids[0]}-{ids[-1]} pinged)")
    for info in found.values():
        print(f"  ID {info.id:3d}: model {info.model}, firmware {info.firmware}, position {info.position}")
