"""The whole hardware path on a simulated robot: `hexgait hw walk` (driver, ROBOTIS's SDK) over a pty to
`hexgait hw emulate --physics` (the emulated servos, the real-time physics).

    python benchmarks/bus_in_the_loop.py [--protocols 1,2] [--rates 20,40,50,100] [--trials 3] [--baud 1000000]

1. Distance: `hw walk --cycles 2` of the paper's gait (wave, 10 mm/s, T = 6 s) on flat ground, as the emulator's
   recording measures it (body displacement along x, from the emulator's start: the robot lies limp, stands up in
   the homing, walks, holds), against `hexgait walk --servo mx106 --cycles 2` of the same gait. A tick may leave
   up to 500 ms late here (``--late-budget 500``): the rate is measured apart.
2. Rate: `hw walk --rate R --cycle-time 1.2 --speed 0.04 --cycles 2` with the state read every tick and the
   default deadline (half a period late at most), ``--trials`` times per rate and protocol; a rate holds when every
   trial finishes without the deadline tripping. Printed: the tick rate each trial measured, or why it stopped.

The emulator models the bus's timing at ``--baud`` (0: not modelled, the pty's own speed). The machine's load
average is printed before and after: on a shared machine the figures move with it.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import hexgait
from hexgait.metrics import compute_metrics
from hexgait.recording import load_recording
from hexgait.scenario import gait_parameters

HEXGAIT = [sys.executable, "-m", "hexgait"]
FAST = ["--cycle-time", "1.2", "--speed", "0.04", "--cycles", "2"]  # whole ticks at every rate tried


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--protocols", default="1,2", help="protocols to measure (default 1,2)")
    parser.add_argument("--rates", default="20,40,50,100", help="control rates to try, Hz (default 20,40,50,100)")
    parser.add_argument("--trials", type=int, default=3, help="walks per rate and protocol (default 3)")
    parser.add_argument("--baud", type=int, default=1_000_000, help="bus timing modelled at BPS (0: not modelled)")
    args = parser.parse_args()
    protocols = [int(p) for p in args.protocols.split(",")]
    rates = [float(r) for r in args.rates.split(",")]
    timing = ["--baud", str(args.baud)] if args.baud else []
    print(f"load average {_load()}; bus timing {f'at {args.baud} bit/s' if args.baud else 'not modelled'}")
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
        with _Emulator(protocol, timing) as emulator:
            held = [rate for rate in rates if _holds(emulator.device, protocol, rate, args.trials)]
        print(f"protocol {protocol}: the highest rate held in every trial: {max(held, default=0):g} Hz")
    print(f"load average {_load()}")


def _emulated_distance(protocol: int, timing: list[str]) -> float | None:
    """The distance of the paper's gait over the simulated robot (None, said, when the walk failed). The deadline is
    not what is measured here: a tick may be half a second late."""
    with tempfile.TemporaryDirectory() as folder:
        record = Path(folder) / "emulated.npz"
        with _Emulator(protocol, [*timing, "--record", str(record)]) as emulator:
            walk = _walk(emulator.device, protocol, ["--cycles", "2", "--late-budget", "500"])
        if walk.returncode != 0:
            print(f"protocol {protocol}: the walk failed: {walk.stderr.strip()}")
            return None
        recording, _meta = load_recording(record)
    return compute_metrics(recording, hexgait.load_robot(), gait_parameters({})).distance_m


def _holds(device: str, protocol: int, rate: float, trials: int) -> bool:
    outcomes = []
    for _ in range(trials):
        walk = _walk(device, protocol, ["--rate", f"{rate:g}", *FAST, "--json"])
        if walk.returncode == 0:
            result = json.loads(walk.stdout)
            outcomes.append((result["stop_reason"] == "finished", f"{result['tick_rate_hz']:.2f} Hz"))
        else:
            outcomes.append((False, walk.stderr.strip().removeprefix("error: ").split(";")[0]))
    print(f"  protocol {protocol}, {rate:g} Hz: " + " | ".join(text for _, text in outcomes))
    return all(ok for ok, _ in outcomes)


def _walk(device: str, protocol: int, options: list[str]) -> subprocess.CompletedProcess[str]:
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
