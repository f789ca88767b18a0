"""The whole hardware path on a simulated robot: `hexgait hw walk` (driver, ROBOTIS's SDK) over a pty to
`hexgait hw emulate --physics` (the emulated servos, the real-time physics).

    python benchmarks/bus_in_the_loop.py [rates] [--protocols 1,2] [--rates 20,40,50,100] [--trials 3] [--baud 1000000]
    python benchmarks/bus_in_the_loop.py budget [--protocols 1,2] [--bauds 1000000,3000000] [--rates ...] [--trials 2]
    python benchmarks/bus_in_the_loop.py rough [--protocols 1,2] [--seeds 0:9] [--controllers fixed,reactive]

``rates`` (the default):

1. Distance: `hw walk --cycles 2` of the paper's gait (wave, 10 mm/s, T = 6 s) on flat ground, as the emulator's
   recording measures it (body displacement along x, from the emulator's start: the robot lies limp, stands up in
   the homing, walks, holds), against `hexgait walk --servo mx106 --cycles 2` of the same gait. A tick may leave
   up to 500 ms late here (``--late-budget 500``), the simulation trail the host clock by 2 s: the rate is measured
   apart.
2. Rate: `hw walk --rate R --cycle-time 1.2 --speed 0.04 --cycles 2` with the state read every tick and the
   default deadline (half a period late at most), ``--trials`` times per rate and protocol; a rate holds when every
   trial finishes without the deadline tripping. Printed: the tick rate each trial measured, or why it stopped.

``budget``: the highest control rate at which one full state read (Bulk Read in 1.0, Sync Read in 2.0, and the 24
replies) plus one Sync Write of the 24 goals fits in a period, at each baud rate and protocol — computed from the
bytes of those packets on the wire (:mod:`hexgait.hardware.protocol`'s encoder, 10 bits a byte, the Return Delay
Time the walker sets, 0), and measured as the rates of ``rates``'s second part that hold through the path, with the
emulator modelling the bus at that baud rate.

``rough``: `hw walk --controller C --cycles 3` of the rough study's gait (wave, 10 mm/s, T = 6 s, foot radius
0.3 m, step height 25 mm) on `--terrain rough:0.05:S` for each seed S, with the walker's default homing (0.3 rad/s),
a tick allowed to leave up to 500 ms late and the simulation to trail the host clock by up to 2 s (the rate is not
what is measured). The gait's window of the emulator's recording — from the first physics step after the homing
(and the closed loop's settling) with a target other than the standing stance, for the gait's length — is judged as
`hexgait walk` judges a walk: it gets through when it does not fall and its progress (distance over commanded
distance) is >= 75 %; how many also stay <= 125 % (the reactive study's band) is printed too.

The emulator models the bus's timing at ``--baud`` (0: not modelled, the pty's own speed). The machine's load
average is printed before and after: on a shared machine the figures move with it. A start refused for a reply
later than the SDK waits (a busy machine: nothing moved) is tried again, with a fresh emulator, up to three times;
in ``rough``, so is a walk stopped by a stall of the machine longer than the 500 ms a tick may be late.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import hexgait
from hexgait.controllers.fixed import FixedGait
from hexgait.description import RobotDescription
from hexgait.gait import GaitParameters
from hexgait.hardware.control_table import MX106_P1, MX106_P2
from hexgait.hardware.mapping import ServoMap
from hexgait.hardware.protocol import BROADCAST, BULK_READ, SYNC_READ, SYNC_WRITE, encode
from hexgait.hardware.wire import BITS_PER_BYTE
from hexgait.metrics import compute_metrics
from hexgait.recording import Recording, load_recording
from hexgait.scenario import gait_parameters

HEXGAIT = [sys.executable, "-m", "hexgait"]
FAST = ["--cycle-time", "1.2", "--speed", "0.04", "--cycles", "2"]  # whole ticks at every rate tried
ROUGH_GAIT = {"foot_radius": 0.3, "step_height": 0.025}  # the rough study's (docs/reactive.md)
ROUGH_CYCLES = 3
PASS_PROGRESS = 0.75
# the walker's default homing: on rough ground how the robot stood up decides how its feet start loaded
ROUGH_WALK = ["--homing-speed", "0.3", "--late-budget", "500", "--json"]
CALM_LAG_MS = "2000"  # where the rate is not what is measured, the simulation may trail the host clock this much
TABLES = {1: MX106_P1, 2: MX106_P2}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", nargs="?", default="rates", choices=("rates", "budget", "rough"))
    parser.add_argument("--protocols", default="1,2", help="protocols to measure (default 1,2)")
    parser.add_argument("--rates", help="control rates to try, Hz (rates: 20,40,50,100; budget: up to 200)")
    parser.add_argument("--trials", type=int, default=3, help="walks per rate and protocol (default 3)")
    parser.add_argument("--baud", type=int, default=1_000_000, help="bus timing modelled at BPS (0: not modelled)")
    parser.add_argument("--bauds", default="1000000,3000000", help="budget: baud rates (default 1000000,3000000)")
    parser.add_argument("--seeds", default="0:9", help="rough: seeds FIRST:LAST (default 0:9)")
    parser.add_argument("--controllers", default="fixed,reactive", help="rough: controllers (default fixed,reactive)")
    parser.add_argument("--reactive-disable", default="", help="rough: pieces of the reactive controller switched off")
    args = parser.parse_args()
    protocols = [int(p) for p in args.protocols.split(",")]
    print(f"load average {_load()}")
    if args.mode == "rates":
        _rates(args, protocols)
    elif args.mode == "budget":
        _budget(args, protocols)
    else:
        _rough(args, protocols)
    print(f"load average {_load()}")


# --- rates ----------------------------------------------------------------------------------------------------------


def _rates(args: argparse.Namespace, protocols: list[int]) -> None:
    rates = [float(r) for r in (args.rates or "20,40,50,100").split(",")]
    timing = ["--baud", str(args.baud)] if args.baud else []
    print(f"bus timing {f'at {args.baud} bit/s' if args.baud else 'not modelled'}")
    simulated = json.loads(_run([*HEXGAIT, "walk", "--servo", "mx106", "--cycles", "2", "--json"]).stdout)
    print(f"hexgait walk --servo mx106 --cycles 2: distance {simulated['distance_m'] * 1000:.1f} mm")
    for protocol in protocols:
        distance = _emulated_distance(protocol, timing)
        if distance is None:
            continue
        print(
            f"protocol {protocol}: hw walk --cycles 2 over the simulated robot: distance {distance * 1000:.1f} mm "
            f"({distance / simulated['distance_m'] - 1:+.1%})"
        )
    for protocol in protocols:
        print(
            f"protocol {protocol}: the highest rate held in every trial: {_highest(protocol, timing, rates, args):g} Hz"
        )


def _emulated_distance(protocol: int, timing: list[str]) -> float | None:
    """The distance of the paper's gait over the simulated robot (None, said, when the walk failed). The deadline is
    not what is measured here: a tick may be half a second late."""
    with tempfile.TemporaryDirectory() as folder:
        record = Path(folder) / "emulated.npz"
        walk = _walk_on_fresh_emulator(
            protocol,
            [*timing, "--max-lag", CALM_LAG_MS, "--record", str(record)],
            ["--cycles", "2", "--late-budget", "500"],
        )
        if walk.returncode != 0:
            print(f"protocol {protocol}: the walk failed: {walk.stderr.strip()}")
            return None
        recording, _meta = load_recording(record)
    return compute_metrics(recording, hexgait.load_robot(), gait_parameters({})).distance_m


def _highest(protocol: int, timing: list[str], rates: list[float], args: argparse.Namespace) -> float:
    """The highest of ``rates`` held in every trial through one emulator."""
    with _Emulator(protocol, timing) as emulator:
        held = [rate for rate in rates if _holds(emulator.device, protocol, rate, args.trials)]
    return max(held, default=0.0)


def _holds(device: str, protocol: int, rate: float, trials: int) -> bool:
    outcomes = []
    for _ in range(trials):
        walk = _walk(device, protocol, ["--rate", f"{rate:g}", *FAST, "--json"])
        if _refused_late(walk):  # a busy machine at start-up, nothing moved: tried once more
            walk = _walk(device, protocol, ["--rate", f"{rate:g}", *FAST, "--json"])
        if walk.returncode == 0:
            result = json.loads(walk.stdout)
            outcomes.append((result["stop_reason"] == "finished", f"{result['tick_rate_hz']:.2f} Hz"))
        else:
            outcomes.append((False, walk.stderr.strip().removeprefix("error: ").split(";")[0]))
    print(f"  protocol {protocol}, {rate:g} Hz: " + " | ".join(text for _, text in outcomes))
    return all(ok for ok, _ in outcomes)


# --- budget ---------------------------------------------------------------------------------------------------------


def _budget(args: argparse.Namespace, protocols: list[int]) -> None:
    rates = [float(r) for r in (args.rates or "20,40,50,60,75,80,100,120,150,200").split(",")]
    ids = [int(i) for i in ServoMap.from_robot(hexgait.load_robot()).ids]
    bauds = [int(b) for b in args.bauds.split(",")]
    rows = []
    for protocol in protocols:
        size = _tick_bytes(protocol, ids)
        for baud in bauds:
            wire = size * BITS_PER_BYTE / baud
            print(f"protocol {protocol} at {baud:,} bit/s: {size} bytes a tick, {wire * 1000:.2f} ms on the wire")
            measured = _highest(protocol, ["--baud", str(baud)], rates, args)
            rows.append((protocol, baud, size, wire, measured))
    print("\n| protocol | baud | bytes a tick | on the wire | computed highest rate | measured (of the rates tried) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for protocol, baud, size, wire, measured in rows:
        print(
            f"| {protocol}.0 | {baud / 1e6:g} Mbit/s | {size} | {wire * 1000:.2f} ms | {1 / wire:.0f} Hz | "
            f"{measured:g} Hz |"
        )


def _tick_bytes(protocol: int, ids: list[int]) -> int:
    """The bytes of one tick on the wire: the state read's instruction, the 24 status packets, the Sync Write."""
    table = TABLES[protocol]
    address, length = table.state_block
    goal = table.field("goal_position")
    if protocol == 1:  # Bulk Read: 0x00, then (length, ID, address) per servo
        read = bytes([0]) + b"".join(bytes([length, i, address]) for i in ids)
        instruction = encode(1, BROADCAST, BULK_READ, read)
    else:  # Sync Read: address, length (2 bytes each), the IDs
        read = address.to_bytes(2, "little") + length.to_bytes(2, "little") + bytes(ids)
        instruction = encode(2, BROADCAST, SYNC_READ, read)
    replies = sum(len(encode(protocol, i, 0, bytes(length), status=True)) for i in ids)
    head = (
        bytes([goal.address, goal.size])
        if protocol == 1
        else goal.address.to_bytes(2, "little") + goal.size.to_bytes(2, "little")
    )
    write = head + b"".join(bytes([i]) + bytes(goal.size) for i in ids)
    return len(instruction) + replies + len(encode(protocol, BROADCAST, SYNC_WRITE, write))


# --- rough ----------------------------------------------------------------------------------------------------------


def _rough(args: argparse.Namespace, protocols: list[int]) -> None:
    first, last = (int(part) for part in args.seeds.split(":"))
    seeds = list(range(first, last + 1))
    options = [item for name, value in ROUGH_GAIT.items() for item in (f"--{name.replace('_', '-')}", str(value))]
    gait = gait_parameters(ROUGH_GAIT)
    robot = hexgait.load_robot()
    for protocol in protocols:
        for controller in args.controllers.split(","):
            outcomes = []
            for seed in seeds:
                ablation = ["--reactive-disable", args.reactive_disable] if controller == "reactive" else []
                progress, fell, line = _rough_walk(robot, gait, protocol, controller, seed, [*options, *ablation])
                outcomes.append((progress, fell))
                print(f"  protocol {protocol}, {controller}, rough:0.05:{seed}: {line}", flush=True)
            through = sum(not fell and progress >= PASS_PROGRESS for progress, fell in outcomes)
            within = sum(not fell and PASS_PROGRESS <= progress <= 2 - PASS_PROGRESS for progress, fell in outcomes)
            print(
                f"protocol {protocol}, {controller}: {through} of {len(seeds)} seeds got through (no fall, progress "
                f">= {PASS_PROGRESS:.0%}); {within} with progress also <= {2 - PASS_PROGRESS:.0%}",
                flush=True,
            )


def _rough_walk(
    robot: RobotDescription, gait: GaitParameters, protocol: int, controller: str, seed: int, options: list[str]
) -> tuple[float, bool, str]:
    """(progress, whether it fell, a line that tells the walk); a walk that failed is a fall."""
    with tempfile.TemporaryDirectory() as folder:
        record = Path(folder) / "emulated.npz"
        walk = _walk_on_fresh_emulator(
            protocol,
            ["--terrain", f"rough:0.05:{seed}", "--max-lag", CALM_LAG_MS, "--record", str(record)],
            ["--controller", controller, *options, "--cycles", str(ROUGH_CYCLES), *ROUGH_WALK],
            stalls=True,
        )
        if walk.returncode != 0:
            return 0.0, True, f"the walk failed: {walk.stderr.strip()}"
        result = json.loads(walk.stdout)
        recording, _meta = load_recording(record)
    window = _gait_window(recording, robot, gait, ROUGH_CYCLES * gait.cycle_time)
    metrics = compute_metrics(window, robot, gait)
    progress = metrics.progress or 0.0
    reflexes = ", ".join(f"{k.removeprefix('reflex_')} {v}" for k, v in result.items() if k.startswith("reflex_") and v)
    line = (
        f"fell {metrics.fell}, progress {progress:.0%} ({metrics.distance_m * 1000:.0f} of "
        f"{metrics.commanded_distance_m * 1000:.0f} mm), {result['tick_rate_hz']:.2f} Hz"
        + (f"; reflexes: {reflexes}" if reflexes else "")
    )
    return progress, metrics.fell, line


def _gait_window(recording: Recording, robot: RobotDescription, gait: GaitParameters, duration: float) -> Recording:
    """The physics steps of the gait: ``duration`` s from the first step after the homing (whose last goals are the
    standing stance, in whole ticks, held while a closed-loop controller's robot settles) with other targets."""
    servos = ServoMap.from_robot(robot)
    stance = servos.to_angles(servos.to_ticks(FixedGait(robot, gait).stance().q.reshape(24)))
    standing = np.all(np.abs(recording.q_target - stance) < 1e-9, axis=1)
    stood = int(np.argmax(standing))
    start = stood + int(np.argmax(~standing[stood:]))
    stop = start + round(duration / recording.dt)
    per_sample = {
        f.name: getattr(recording, f.name)[start:stop]
        for f in dataclasses.fields(recording)
        if isinstance(getattr(recording, f.name), np.ndarray) and f.name not in ("ground_normal", "ground_extent")
    }
    return dataclasses.replace(recording, **per_sample)


# --- the processes --------------------------------------------------------------------------------------------------


def _walk_on_fresh_emulator(
    protocol: int, emulator_options: list[str], walk_options: list[str], stalls: bool = False
) -> subprocess.CompletedProcess[str]:
    """`hw walk` against a fresh emulator (whose recording is written once it stops); a start refused for a late
    reply is tried again and, with ``stalls`` (where the rate is not what is measured), so is a walk stopped by a
    stall of the machine (a deadline missed by more than the 500 ms allowed), said."""
    for _ in range(3):
        with _Emulator(protocol, emulator_options) as emulator:
            walk = _walk(emulator.device, protocol, walk_options)
        refused = _refused_late(walk) or "the bus is too slow for 20 Hz" in walk.stderr  # at 20 Hz: a busy machine
        stalled = stalls and "missed its deadline" in walk.stderr
        if stalled:
            print(f"  (tried again: {walk.stderr.strip().removeprefix('error: ').split(';')[0]})")
        if not (refused or stalled):
            break
    return walk


def _refused_late(walk: subprocess.CompletedProcess[str]) -> bool:
    """Whether the walk was refused at start-up, nothing moved, for a reply later than the SDK waits."""
    return "answer too late" in walk.stderr and walk.stderr.rstrip().endswith("nothing was moved")


def _walk(device: str, protocol: int, options: list[str]) -> subprocess.CompletedProcess[str]:
    """`hw walk` with ``options``; the homing fast (2 rad/s) unless they say otherwise."""
    return subprocess.run(
        [*HEXGAIT, "hw", "walk", "--port", device, "--protocol", str(protocol), "--homing-speed", "2", *options],
        capture_output=True,
        text=True,
        timeout=300,
    )


def _run(command: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(command, capture_output=True, text=True, check=True, timeout=300)


class _Emulator:
    """`hexgait hw emulate --physics` in a process of its own, stopped with SIGINT."""

    def __init__(self, protocol: int, options: list[str]) -> None:
        self.process = subprocess.Popen(
            [*HEXGAIT, "hw", "emulate", "--physics", "--protocol", str(protocol), *options],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert self.process.stdout is not None
        self.device = self.process.stdout.readline().strip()
        if not self.device:
            raise SystemExit(f"the emulator did not start: {self.process.communicate()[1].strip()}")

    def __enter__(self) -> _Emulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.process.send_signal(signal.SIGINT)
        _out, err = self.process.communicate(timeout=60)
        if self.process.returncode != 0:
            print(f"  the emulator: {err.strip().splitlines()[-1]}")


def _load() -> str:
    return ", ".join(f"{load:.2f}" for load in os.getloadavg()) + f" on {os.cpu_count()} cores"


if __name__ == "__main__":
    main()
