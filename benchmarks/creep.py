"""Creep: how far the feet and the body of the standing robot drift down a slope, per physics formulation.

    python benchmarks/creep.py [--servo coppeliasim|mx106] [--candidates NAME,...] [--timestep S] [--slope 20]
        [--duration 6]

The robot stands still (speed 0, step height 0) on the slope after the usual settling; the drift is measured in
the slope plane over the measured window, from the foot tips (``Recording.foot_pos``) and the body origin. The
candidates are those of ``benchmarks/timestep_convergence.py``; without ``--timestep`` each runs at the coarsest
step of its ladder. A default formulation must creep less than 1 mm per 6 s on 20°.
"""

from __future__ import annotations

import argparse

import timestep_convergence as study


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--servo", default="coppeliasim")
    parser.add_argument("--candidates", default=",".join(study.CANDIDATES))
    parser.add_argument("--timestep", type=float, default=None, help="s; default: each candidate's coarsest step")
    parser.add_argument("--slope", type=float, default=20.0, help="degrees")
    parser.add_argument("--duration", type=float, default=6.0, help="s measured after settling")
    args = parser.parse_args()
    study.CREEP_PARAMS = {"speed": 0, "step_height": 0, "slope_deg": args.slope, "duration": args.duration}
    print(f"servo {args.servo}, standing on {args.slope:g}° for {args.duration:g} s; drift in the slope plane, mm")
    print(f"{'candidate':>26} {'step ms':>8} {'feet max':>9} {'feet down':>10} {'body':>7} {'body down':>10}  verdict")
    for name in args.candidates.split(","):
        dt = args.timestep or study.CANDIDATES[name].start[args.servo]
        row = study.run_job(study.Job(args.servo, name, "creep", f"creep:slope:{args.slope:g}", dt))
        if row["status"] != "ok":
            print(f"{name:>26} {dt * 1000:8g}  {row['status']}: {row['error']}")
            continue
        c = row["creep"]
        verdict = "ok" if c["creep_m"] < study.CREEP_LIMIT * args.duration / 6.0 else "creeps"
        print(
            f"{name:>26} {dt * 1000:8g} {c['foot_max_m'] * 1e3:9.3f} {c['foot_mean_downhill_m'] * 1e3:+10.3f} "
            f"{c['body_m'] * 1e3:7.3f} {c['body_downhill_m'] * 1e3:+10.3f}  {verdict}"
        )


if __name__ == "__main__":
    main()
