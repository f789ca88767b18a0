"""`hexgait compare A.npz B.npz`: two recordings of the same gait tick by tick, to calibrate the simulation
against the robot (docs/hardware.md)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from hexgait.cli.output import emit_json
from hexgait.cli.paths import FIGURE, output_file


def register(commands: argparse._SubParsersAction) -> None:
    command = commands.add_parser(
        "compare", help="compare two recordings of the same gait (a simulated walk and a hardware log, or two logs)"
    )
    command.add_argument("a", metavar="A.npz", help="a recording written by walk --record or hw walk --record")
    command.add_argument("b", metavar="B.npz", help="the other recording, of the same gait")
    command.add_argument("--plot", metavar="PNG", help="plot tracking, torques and tick timing")
    command.add_argument("--json", action="store_true", help="print the comparison as one JSON object")
    command.set_defaults(handler=run_compare)


def run_compare(args: argparse.Namespace) -> None:
    from hexgait.compare import common_samples, compare
    from hexgait.replay import read_recording

    plot = None if args.plot is None else output_file(args.plot, "--plot", FIGURE)
    a, b = read_recording(Path(args.a)), read_recording(Path(args.b))
    report = compare(a, b)
    if plot is not None:
        from hexgait.compare.figure import plot_comparison

        plot_comparison(*common_samples(a, b), report, a.recording.rate, plot)
    if args.json:
        emit_json(report)
        return
    _print(report)
    if plot is not None:
        print(f"plot written to {plot}")


def _print(r: dict[str, Any]) -> None:
    print(f"A: {r['a']['file']} ({r['a']['source']}), B: {r['b']['file']} ({r['b']['source']})")
    print(
        f"{r['common_ticks']} common ticks ({r['window_s'][0]:.2f}–{r['window_s'][1]:.2f} s), "
        f"{r['ticks_read_by_both']} read by both; targets differ by at most {r['targets_max_difference_deg']:.3f}°"
    )
    print(
        "joint    tracking RMS A / B (°)   B − A RMS (°)   torque gain B/A   correlation   compliance A / B (rad/N·m)"
    )
    for joint, tracking in r["tracking"].items():
        torque, compliance = r["torque"][joint], r["compliance"][joint]
        print(
            f"{joint:7}  {tracking['a_rms_deg']:8.3f} / {tracking['b_rms_deg']:<8.3f}   "
            f"{r['joint_difference'][joint]['rms_deg']:13.3f}   {_number(torque['gain_b_over_a'], 15)}   "
            f"{_number(torque['correlation'], 11)}   {_number(compliance['a_rad_per_nm'])} / "
            f"{_number(compliance['b_rad_per_nm'])}"
        )
    offsets = r["zero_offsets_deg"]
    largest = max(offsets, key=lambda name: abs(offsets[name]))
    print(f"largest mean offset B − A: {largest} {offsets[largest]:+.3f}° (all 24 in --json, zero_offsets_deg)")
    for run, other in (("a", "b"), ("b", "a")):
        if r["read_lag_ms"][run] > 0 and r[other]["source"] == "simulation":
            print(
                f"{other.upper()} sampled {r['read_lag_ms'][run]:.1f} ms into each tick: {run.upper()} read its "
                "state that long after its goals left (median)"
            )
    for run in ("a", "b"):
        timing = r["tick_timing"][run]
        print(
            f"ticks of {run.upper()}: period {timing['mean_period_ms']:.2f} ± {timing['period_std_ms']:.2f} ms, "
            f"at most {timing['max_lateness_ms']:.2f} ms late"
        )
    for name, values in r["metrics"].items():
        ratio = "" if values["b_over_a"] is None else f" (B/A {values['b_over_a']:.3f})"
        print(f"{name} at the control rate: A {values['a']:.4g}, B {values['b']:.4g}{ratio}")


def _number(value: float | None, width: int = 0) -> str:
    return f"{'n/a':>{width}}" if value is None else f"{value:{width}.3g}"
