"""`hexgait hw walk | emulate | scan`: the gait on a Dynamixel MX-106 bus, and a bus emulator to try it on."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path
from typing import Any

from hexgait.cli.arguments import add_json_option, add_robot_option, number
from hexgait.cli.gait import add_gait_options, cycles, gait_options
from hexgait.cli.output import emit_json
from hexgait.cli.paths import RECORDING, output_file
from hexgait.description import load_robot
from hexgait.errors import FaultError, HexgaitError
from hexgait.scenario import gait_parameters

_MAX_ID = 252  # the largest Dynamixel ID (253 is reserved, 254 broadcast)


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
        if args.json:
            emit_json(
                {
                    "ticks": len(log.t),
                    "tick_rate_hz": rate,
                    "stop_reason": log.stop_reason,
                    "safe_state": log.safe_state,
                }
            )
            return
        print(f"{len(log.t)} ticks sent at {rate:.2f} Hz; stopped: {log.stop_reason}; {log.safe_state}")


def _walk(args: argparse.Namespace, stop: Any) -> Any:
    """The walk the options describe; a fault leaves with its log recorded (``--record``), where it is wanted most."""
    from hexgait.hardware.walker import WalkFault, check_walk, run_hardware_walk

    robot = load_robot(args.robot)
    gait = gait_parameters(gait_options(args))
    walk_cycles, read_every = cycles(args), _whole(args.read_every, "read every", 1)
    homing_speed = number(args.homing_speed, "homing speed")
    late_budget = None if args.late_budget is None else number(args.late_budget, "late budget") / 1000.0
    plan = check_walk(robot, gait, walk_cycles, read_every, args.on_exit, homing_speed, late_budget)  # before the port
    bus = _bus(args)
    say = None if args.json else (lambda line: print(line, flush=True))
    try:
        return run_hardware_walk(
            robot, gait, bus, walk_cycles, read_every, args.on_exit, homing_speed, say, stop, late_budget, plan=plan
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
        "settings": gait_options(args),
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
    done = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: done.set())
    with BusEmulator(ids, args.protocol, faults) as emulator:
        print(emulator.device, flush=True)  # the first line: the device to open
        sys.stderr.write(
            f"emulating {len(ids)} MX-106 servos (IDs {min(ids)}-{max(ids)}), protocol {args.protocol}; "
            "stop with Ctrl-C\n"
        )
        done.wait()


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
