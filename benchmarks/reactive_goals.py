"""The reactive controller's goals (issue 12), measured: the fixed and the reactive controller side by side, with
ideal foot sensors and with foot forces estimated from the joint torques and late readings.

A walk *passes* when it does not fall and its progress (distance along the commanded direction over V × measured
time) is within [0.75, 1.25]. Each group prints its pass rate with the Wilson 95 % interval, its mean progress with
the Student-t 95 % interval, the falls, the share of walks with progress >= 0.9, the mean cost of transport of the
walks that got somewhere, and the wall time per walk.

    python benchmarks/reactive_goals.py rough --height 0.1 --seeds 20 --workers 2
    python benchmarks/reactive_goals.py rough --height 0.1 --gait tripod --speed 0.02 --seeds 20
    python benchmarks/reactive_goals.py rough --height 0.1 --seeds 20 --rate 50
    python benchmarks/reactive_goals.py rough --height 0.05 --sensing estimated --sensor-delay 0.02
    python benchmarks/reactive_goals.py rough --height 0.05 --sensing estimated --sensor-delay 0.02 --servo mx106
    python benchmarks/reactive_goals.py slope --angles 30,35,40,42,45 --cycles 1
    python benchmarks/reactive_goals.py flat
    python benchmarks/reactive_goals.py curb --step 0.1 --speed 0.02 --cycles 10 --headings=-10,0,10 --foot-radius 0.35
    python benchmarks/reactive_goals.py stairs --step 0.06 --speed 0.02 --cycles 10 --foot-radius 0.35
    python benchmarks/reactive_goals.py rocks --step 0.15 --correlation 0.25 --seeds 10 --speed 0.02 --cycles 10
    python benchmarks/reactive_goals.py terrain --terrain heightmap:ground.csv --grid-spacing 0.01

Slopes, obstacles and single terrains also print each walk: its progress, and whether it fell or slipped (a slope
is *climbed* when the walk neither falls nor slips, as in the slope study; a curb or stairs when it does not fall
and ends with every foot at least 90 % of a step up, ``lowest_foot_m`` in the world frame). Curbs, stairs and rock
fields are the terrain kinds of ``--terrain``: ``curb:STEP:DISTANCE`` and ``stairs:STEP:TREAD:DISTANCE`` walked from
each of ``--headings`` (degrees), and ``rocks:STEP:CORRELATION:SEED`` over ``--seeds`` seeds from ``--first-seed``.
The obstacles are climbed with room for the legs to rise: ``--foot-radius 0.35``, the walk's default.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from hexgait.settings import SENSING_MODES

PROGRESS_BAND = (0.75, 1.25)
GOOD_PROGRESS = 0.9


def walk(params: dict[str, Any]) -> dict[str, Any]:
    """One walk's row: its parameters, fall, progress, cost of transport, reflex counts and wall time."""
    import hexgait
    from hexgait.errors import HexgaitError
    from hexgait.scenario import walk_settings
    from hexgait.walk import simulate_walk

    started = time.perf_counter()
    try:
        result = simulate_walk(hexgait.load_robot(), walk_settings(params))
    except HexgaitError as exc:  # a diverged or refused walk counts as a failure, with its reason
        return {"params": params, "error": str(exc), "wall_s": time.perf_counter() - started}
    m = result.metrics
    commanded = math.hypot(*result.settings.gait.velocity) * m.measured_time_s
    lowest_foot = float(np.min(result.recording.foot_pos[-1, :, 2]))
    return {
        "params": params,
        "fell": m.fell,
        "slipped": m.slipped,
        "progress": m.distance_m / commanded,
        "cost_of_transport": m.cost_of_transport,
        "lowest_foot_m": lowest_foot,
        "climbed": climbed(params, m.fell, lowest_foot),
        "reflexes": result.reflexes(),
        "wall_s": time.perf_counter() - started,
    }


def climbed(params: dict[str, Any], fell: bool, lowest_foot: float) -> bool | None:
    """Whether a walk on a curb or stairs did not fall and ended with every foot at least 90 % of a step up; None
    on other terrains."""
    kind, _, rest = str(params.get("terrain", "")).partition(":")
    if kind not in ("curb", "stairs"):
        return None
    return not fell and lowest_foot >= 0.9 * float(rest.split(":")[0])


def passed(row: dict[str, Any]) -> bool:
    return "error" not in row and not row["fell"] and PROGRESS_BAND[0] <= row["progress"] <= PROGRESS_BAND[1]


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Pass rate, progress and cost of one group of walks."""
    from hexgait.studies.statistics import mean_interval, wilson_interval

    walked = [r for r in rows if "error" not in r]
    passes = sum(passed(r) for r in rows)
    low, high = wilson_interval(passes, len(rows))
    mean, p_low, p_high = mean_interval([r["progress"] for r in walked])
    costs = [r["cost_of_transport"] for r in walked if r["cost_of_transport"] is not None and r["progress"] > 0.5]
    reflexes: dict[str, float] = {}
    for r in walked:
        for name, count in r["reflexes"].items():
            reflexes[name] = reflexes.get(name, 0.0) + count / len(walked)
    return {
        "walks": len(rows),
        "errors": len(rows) - len(walked),
        "passed": passes,
        "pass_rate": passes / len(rows),
        "pass_low": low,
        "pass_high": high,
        "fell": sum(r["fell"] for r in walked),
        "progress_mean": mean,
        "progress_low": p_low,
        "progress_high": p_high,
        "good_progress": sum(not r["fell"] and r["progress"] >= GOOD_PROGRESS for r in walked) / len(rows),
        "cost_of_transport": float(np.mean(costs)) if costs else None,
        "climbed": None if all(r.get("climbed") is None for r in rows) else sum(bool(r.get("climbed")) for r in rows),
        "reflexes_per_walk": reflexes,
        "wall_s_per_walk": float(np.mean([r["wall_s"] for r in rows])),
    }


def scenarios(args: argparse.Namespace) -> list[tuple[str, dict[str, Any]]]:
    """(group label, walk parameters) of every walk the command asks for."""
    base: dict[str, Any] = {
        "gait": args.gait,
        "speed": args.speed,
        "cycles": args.cycles,
        "foot_radius": args.foot_radius,
    }
    if args.servo:
        base["servo"] = args.servo
    if args.rate is not None:
        base["rate"] = args.rate
    sensing = {"sensing": args.sensing, "sensor_delay": args.sensor_delay, "sensor_noise": args.sensor_noise}
    out = []
    for controller in args.controllers.split(","):
        senses = sensing if controller == "reactive" else {}
        label = controller if controller == "fixed" else f"reactive {args.sensing} delay {args.sensor_delay:g} s"
        if args.servo:
            label += f" servo {args.servo}"
        if args.rate is not None:
            label += f" at {args.rate:g} Hz"
        if args.disable and controller == "reactive":
            senses = {**senses, "reactive_disable": args.disable}
            label += f" without {args.disable}"
        common = {**base, "controller": controller, **senses}
        if args.kind == "rough":
            for height in args.height:
                for seed in range(args.first_seed, args.first_seed + args.seeds):
                    out.append((f"rough:{height:g} {label}", {**common, "rough_height": height, "seed": seed}))
        elif args.kind == "slope":
            for angle in args.angles:
                out.append((f"slope:{angle:g} {label}", {**common, "slope_deg": angle}))
        elif args.kind == "flat":
            out.append((f"flat {label}", common))
        elif args.kind == "terrain":
            terrain = {"terrain": args.terrain, "grid_spacing": args.grid_spacing}
            out.append((f"{args.terrain} {label}", {**common, **terrain}))
        elif args.kind == "rocks":
            field = f"rocks:{args.step:g}:{args.correlation:g}"
            out += [
                (f"{field} {label}", {**common, "terrain": f"{field}:{seed}"})
                for seed in range(args.first_seed, args.first_seed + args.seeds)
            ]
        else:
            step = obstacle(args)
            out += [(f"{step} {label}", {**common, "terrain": step, "heading_deg": a}) for a in args.headings]
    return out


def obstacle(args: argparse.Namespace) -> str:
    """The curb or the stairs the command asks for, as a terrain string."""
    if args.kind == "curb":
        return f"curb:{args.step:g}:{args.distance:g}"
    return f"stairs:{args.step:g}:{args.tread:g}:{args.distance:g}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "kind", choices=["rough", "slope", "flat", "curb", "stairs", "rocks", "terrain"], help="which goal's scenarios"
    )
    parser.add_argument("--step", type=float, default=0.1, help="m: curb height, stair riser, rock height")
    parser.add_argument("--distance", type=float, default=0.4, help="m ahead of the start: curb, first stair")
    parser.add_argument("--tread", type=float, default=0.3, help="m, stairs (default 0.3)")
    parser.add_argument("--correlation", type=float, default=0.25, help="m, the rocks' correlation length")
    parser.add_argument(
        "--headings", type=lambda t: [float(v) for v in t.split(",")], default=[0.0], help="°, curb and stairs"
    )
    parser.add_argument("--height", type=lambda t: [float(v) for v in t.split(",")], default=[0.1], help="m, rough")
    parser.add_argument("--seeds", type=int, default=20, help="rough terrains per height, rock fields (default 20)")
    parser.add_argument("--first-seed", type=int, default=0, help="the first of the seeds (default 0)")
    parser.add_argument(
        "--angles", type=lambda t: [float(v) for v in t.split(",")], default=[30.0, 35.0, 40.0, 42.0, 45.0]
    )
    parser.add_argument("--terrain", default="flat", help="a terrain string, for kind terrain")
    parser.add_argument("--grid-spacing", type=float, default=0.05, help="m, for kind terrain")
    parser.add_argument("--gait", default="wave")
    parser.add_argument("--speed", type=float, default=0.01, help="m/s (default 0.01)")
    parser.add_argument("--cycles", type=int, default=5, help="gait cycles measured (default 5)")
    parser.add_argument("--foot-radius", type=float, default=0.3, help="m, the home foot circle (default 0.3)")
    parser.add_argument("--rate", type=float, help="Hz, the control rate of both controllers (default: the walk's, 20)")
    parser.add_argument("--controllers", default="fixed,reactive", help="comma-separated (default fixed,reactive)")
    parser.add_argument("--servo", help="the servo law (default: the walk's, coppeliasim)")
    parser.add_argument("--sensing", default="ideal", choices=SENSING_MODES)
    parser.add_argument("--sensor-delay", type=float, default=0.0, help="s (default 0)")
    parser.add_argument("--sensor-noise", type=float, default=0.0, help="multiples of the nominal noise (default 0)")
    parser.add_argument("--disable", default="", help="reactive pieces switched off, comma-separated (ablation)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", action="store_true", help="print the summaries as JSON")
    args = parser.parse_args()

    planned = scenarios(args)
    started = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = list(pool.map(walk, [params for _, params in planned]))
    groups: dict[str, list[dict[str, Any]]] = {}
    for (label, _), row in zip(planned, rows, strict=True):
        groups.setdefault(label, []).append(row)
    summaries = {label: summary(group) for label, group in groups.items()}
    if args.json:
        print(json.dumps(summaries, indent=2))
        return
    for label, s in summaries.items():
        cot = "—" if s["cost_of_transport"] is None else f"{s['cost_of_transport']:.2f}"
        print(
            f"{label}: pass {s['passed']}/{s['walks']} = {s['pass_rate']:.0%} [{s['pass_low']:.0%}, "
            f"{s['pass_high']:.0%}], progress {s['progress_mean']:.2f} [{s['progress_low']:.2f}, "
            f"{s['progress_high']:.2f}], fell {s['fell']}, progress >= {GOOD_PROGRESS:g} {s['good_progress']:.0%}, "
            f"CoT {cot}, {s['wall_s_per_walk']:.1f} s a walk"
            + ("" if s["climbed"] is None else f", climbed {s['climbed']}/{s['walks']}")
        )
        if args.kind != "rough":
            for row in groups[label]:
                if "error" in row:
                    print(f"    error: {row['error']}")
                else:
                    line = f"    progress {row['progress']:.2f}, fell {row['fell']}, slipped {row['slipped']}"
                    if row["climbed"] is not None:
                        heading = row["params"].get("heading_deg", 0.0)
                        line += f", lowest foot {row['lowest_foot_m'] * 1000:.0f} mm, climbed {row['climbed']}"
                        line += f" (heading {heading:g}°)"
                    print(line)
        if s["reflexes_per_walk"]:
            print("    reflexes a walk: " + ", ".join(f"{k[7:]} {v:.1f}" for k, v in s["reflexes_per_walk"].items()))
    print(f"{len(rows)} walks in {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
