"""Timestep convergence of physics formulations: which one, at which step, gives the paper's walk to 2 %.

    python benchmarks/timestep_convergence.py [--servo coppeliasim|mx106|coppeliasim,mx106]
        [--candidates NAME,...] [--screen NAME,...] [--rough-candidates NAME,...]
        [--terrains flat,slope:20,slope:35,rough] [--finest-factor 32] [--seeds 20] [--workers 2]
        [--start-ensemble CANDIDATE@STEP,...;...] [--cache FILE] [--json FILE] [--markdown]

For every candidate formulation in :data:`CANDIDATES` (integrator, friction treatment, solver settings: the
``MjModel.opt`` fields it sets after ``build_scene`` compiles the scene) the paper's walk (wave gait, 10 mm/s,
one 6 s cycle after 1 s of settling) runs at the candidate's starting step and every halving down to
``--finest-factor`` times finer (plus the candidate's ``extra`` steps), on each deterministic terrain. The finest
step is the reference; it counts only when the two finest steps agree within 0.5 % on every criterion metric
(Σ RMS power, energy, electrical energy, distance; peak torque is reported too). Each coarser step gets its
relative error against that reference; a distance's error is relative to at least a quarter of the commanded
travel (15 mm), so that a robot sliding back a few millimetres does not turn 0.1 mm into a large error.
``--screen`` candidates get the flat ladder, creep and the stability scan only (to bound the cost).

Rough ground is chaotic (single walks differ by ~25 % from seed to seed, under every formulation), so it is an
ensemble: ``--seeds`` heightfields ``rough:HEIGHT:SEED`` at the coarsest steps of each ladder (down to
``--rough-finest-factor`` times finer), reported as the ensemble mean with its 95 % confidence interval and the
paired (same seed) difference from the finest rough step.

``--start-ensemble``: the same walk from ``--ensemble-size`` start heights 0.05 mm apart, at the given steps, on
``--ensemble-terrains``: how sensitive one walk is to a perturbation far below anything physical. Where that
spread is larger than the 0.5 % agreement asked of a reference, a single walk cannot show convergence.

Creep: the robot standing still (speed 0, step height 0) on a 20° slope for 6 s after settling, at the coarsest
``--creep-steps`` steps of each ladder: how far the feet tips and the body drift in the slope plane. A default must
creep less than 1 mm per 6 s.

A stability scan runs each candidate on flat at the ``--coarse-steps`` above its ladder: a simulation that diverges
(``DivergenceError``) or that returns nonsense is reported, not hidden.

The default proposed per candidate is its coarsest step whose criterion metrics, and those of every finer step of
its halving ladder, are within 2 % of a converged reference on flat, slope:20 and slope:35, and whose creep is
below 1 mm; across candidates, the fastest of those (timed after the study, one walk at a time, interleaved, best of
``--timing-repeats``, together with the first release's default for the ratio; the choice goes by this process's
CPU time, which another job on a shared machine disturbs far less than the wall time, and both are reported).
``--start-ensemble`` adds a second verdict, in which the terrains it shows to be ill-conditioned are left to
ensembles (like rough ground) instead of single-walk convergence.

Formulations are tried by wrapping ``hexgait.physics.simulation.build_scene`` (and, for steps below the 10 µs it
accepts, setting the step after compiling). ``first-release`` below is the first release's formulation
(implicitfast with 3 noslip iterations at 0.25 ms / 2 ms); the library's default now is ``rk4+impratio100`` at
2 ms for ``coppeliasim`` and ``implicitfast+impratio100`` at 2.5 ms for ``mx106`` (docs/physics.md). The
``coppeliasim`` ladder also walks 1.25, 0.625 and 0.3125 ms, steps between the halvings: on slope:20 they show how
much one walk there depends on the step itself (1.25 ms takes another branch of the stance, 15 % less electrical
energy).

The metrics integrate each physics step by the trapezoidal rule (``hexgait.metrics.step_integral``); before
2026-12-21 they summed the step-start samples, which put 2 ms 2.2 % high in electrical energy on flat ground.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from multiprocessing import Pool
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

import hexgait
import hexgait.physics.simulation as simulation
from hexgait.errors import HexgaitError
from hexgait.physics.simulation import DivergenceError
from hexgait.scenario import walk_settings
from hexgait.walk import WalkResult, simulate_walk

FIRST_RELEASE_STEPS = {"coppeliasim": 0.00025, "mx106": 0.002}  # s: the first release's default steps

_BUILD_SCENE = simulation.build_scene  # the library's, before any wrapping
_MIN_LIBRARY_STEP = 1e-5  # s: the smallest step build_scene accepts
_CLEARANCE = simulation._CLEARANCE  # m: the library's start clearance of the feet

# --- the candidates ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Candidate:
    """A physics formulation: ``MjModel.opt`` fields set after compiling, and the coarsest step to try per servo.

    ``opt`` uses names: integrator euler|rk4|implicit|implicitfast, cone pyramidal|elliptic, solver pgs|cg|newton;
    any other field is set as given. Fields not named keep ``build_scene``'s values (the servo law's integrator,
    elliptic cones, no noslip pass, impratio 100, Newton, tolerance 1e-8, 100 iterations).
    """

    opt: dict[str, Any]
    start: dict[str, float]  # servo model → coarsest step of the ladder, s
    note: str = ""
    extra: dict[str, tuple[float, ...]] = field(default_factory=dict)  # servo → steps between the ladder's, s


CANDIDATES: dict[str, Candidate] = {
    "implicitfast+noslip3": Candidate(
        {"integrator": "implicitfast", "noslip_iterations": 3, "impratio": 1.0},
        {"coppeliasim": 0.00025, "mx106": 0.002},
        "the first release's default",
    ),
    "implicitfast+noslip50": Candidate(
        {"integrator": "implicitfast", "noslip_iterations": 50, "noslip_tolerance": 1e-10, "impratio": 1.0},
        {"coppeliasim": 0.0005, "mx106": 0.002},
        "noslip iterated to convergence: Coulomb friction",
    ),
    "implicitfast+impratio100": Candidate(
        {"integrator": "implicitfast", "noslip_iterations": 0, "impratio": 100.0},
        {"coppeliasim": 0.0005, "mx106": 0.005},
    ),
    "euler+impratio100": Candidate(
        {"integrator": "euler", "noslip_iterations": 0, "impratio": 100.0},
        {"coppeliasim": 0.001, "mx106": 0.005},
        extra={"mx106": (0.002,)},
    ),
    "rk4+impratio10": Candidate(
        {"integrator": "rk4", "noslip_iterations": 0, "impratio": 10.0},
        {"coppeliasim": 0.002, "mx106": 0.005},
    ),
    "rk4+impratio100": Candidate(
        {"integrator": "rk4", "noslip_iterations": 0, "impratio": 100.0},
        {"coppeliasim": 0.002, "mx106": 0.005},
        extra={"coppeliasim": (0.00125, 0.000625, 0.0003125)},
    ),
    "rk4+impratio1000": Candidate(
        {"integrator": "rk4", "noslip_iterations": 0, "impratio": 1000.0},
        {"coppeliasim": 0.002, "mx106": 0.005},
    ),
    "rk4+impratio100+tight": Candidate(
        {
            "integrator": "rk4",
            "noslip_iterations": 0,
            "impratio": 100.0,
            "tolerance": 1e-12,
            "iterations": 500,
            "ls_iterations": 200,
            "ls_tolerance": 1e-4,
        },
        {"coppeliasim": 0.002, "mx106": 0.005},
        "solver converged harder",
    ),
}
TODAY = "implicitfast+noslip3"  # the first release's formulation: the baseline of every speed ratio
DEFAULT_CANDIDATES = "implicitfast+noslip3,implicitfast+impratio100,euler+impratio100,rk4+impratio100"
DEFAULT_SCREENED = "implicitfast+noslip50,rk4+impratio10,rk4+impratio1000"  # flat and creep only, for cost
DEFAULT_ROUGH = "implicitfast+noslip3,rk4+impratio100"

_ENUMS: dict[str, Callable[[str], int]] = {
    "integrator": lambda v: int(getattr(mujoco.mjtIntegrator, f"mjINT_{v.upper()}")),
    "cone": lambda v: int(getattr(mujoco.mjtCone, f"mjCONE_{v.upper()}")),
    "solver": lambda v: int(getattr(mujoco.mjtSolver, f"mjSOL_{v.upper()}")),
}


def apply_options(model: mujoco.MjModel, opt: dict[str, Any]) -> None:
    """Set a candidate's fields on a compiled model's ``opt``."""
    for name, value in opt.items():
        setattr(model.opt, name, _ENUMS[name](value) if name in _ENUMS and isinstance(value, str) else value)


# --- what is measured --------------------------------------------------------------------------------------------

CRITERIA = ("sum_rms_power_w", "energy_j", "electrical_energy_j", "distance_m")  # must be within TOLERANCE
REPORTED = (*CRITERIA, "peak_torque_nm")
EXTRA = ("max_slip_m", "body_slide_m", "slipped", "fell", "wall_time_s")
SHORT = {
    "sum_rms_power_w": "ΣRMS P",
    "energy_j": "energy",
    "electrical_energy_j": "elec. E",
    "distance_m": "distance",
    "peak_torque_nm": "peak τ",
}
UNITS = {
    "sum_rms_power_w": "W",
    "energy_j": "J",
    "electrical_energy_j": "J",
    "distance_m": "mm",
    "peak_torque_nm": "N·m",
}
TOLERANCE = 0.02  # a default's largest relative error
DISTANCE_FLOOR = 0.25 * 0.01 * 6.0  # m: a quarter of the paper's commanded travel, V T = 60 mm
REFERENCE_AGREEMENT = 0.005  # the two finest steps must agree this well for the finest to be a reference
CREEP_LIMIT = 0.001  # m per 6 s
DETERMINISTIC = ("flat", "slope:20", "slope:35")
ENSEMBLE_CLEARANCE_STEP = 5e-5  # m between the start clearances of the start-height ensemble
CREEP_PARAMS = {"speed": 0, "step_height": 0, "slope_deg": 20, "duration": 6}
_T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131]
_T975 += [2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042]


@dataclass(frozen=True)
class Job:
    """One walk: a candidate at a step on a terrain (``kind`` walk) or standing on the 20° slope (``creep``)."""

    servo: str
    candidate: str
    kind: str  # walk | creep
    terrain: str
    timestep: float
    seed: int | None = None
    clearance: float | None = None  # m between the feet and the ground at the start; None: the library's

    @property
    def key(self) -> str:
        key = f"{self.servo}|{self.candidate}|{self.kind}|{self.terrain}|{self.timestep:.9g}"
        return key if self.clearance is None else f"{key}|clearance {self.clearance:.6g}"

    def cost(self) -> float:
        """A rough wall-time estimate, to start the longest walks first."""
        per_step = {"rk4": 3.0, "euler": 0.7}.get(str(CANDIDATES[self.candidate].opt.get("integrator")), 1.0)
        per_step *= 2.0 if CANDIDATES[self.candidate].opt.get("noslip_iterations", 0) > 10 else 1.0
        per_step *= 1.5 if self.terrain.startswith("rough") else 1.0
        return 7.0 / self.timestep * per_step


def run_job(job: Job) -> dict[str, Any]:
    """Run one walk in this process and return what the report needs (plain data, for the pool and the cache)."""
    robot = hexgait.load_robot()
    opt = CANDIDATES[job.candidate].opt

    def build(robot: Any, terrain: Any, servo_model: str, friction: float, timestep: float) -> Any:
        # build_scene refuses steps below 10 µs (a guard for users); the study goes finer: build at 10 µs, then set
        # the step on both the model and the Scene (nothing else in the compiled scene depends on it)
        scene = _BUILD_SCENE(robot, terrain, servo_model, friction, max(timestep, _MIN_LIBRARY_STEP))
        if timestep < _MIN_LIBRARY_STEP:
            scene = dataclasses.replace(scene, timestep=timestep)
            scene.model.opt.timestep = timestep
        apply_options(scene.model, opt)
        return scene

    simulation.build_scene = build
    # the start-height ensemble: the library reads its start clearance from this module constant at each walk
    simulation._CLEARANCE = _CLEARANCE if job.clearance is None else job.clearance
    params: dict[str, Any] = {"servo": job.servo, "timestep": max(job.timestep, _MIN_LIBRARY_STEP)}
    params.update(CREEP_PARAMS if job.kind == "creep" else {"terrain": job.terrain})
    settings = dataclasses.replace(walk_settings(params, accuracy_checked=False), timestep=job.timestep)
    out: dict[str, Any] = {"job": job.__dict__, "key": job.key}
    started, cpu = time.perf_counter(), time.process_time()
    try:
        result = simulate_walk(robot, settings)
    except DivergenceError as exc:
        out.update(status="diverged", error=str(exc), walk_wall_s=time.perf_counter() - started)
        return out
    except HexgaitError as exc:
        out.update(status="error", error=str(exc), walk_wall_s=time.perf_counter() - started)
        return out
    out["walk_wall_s"] = time.perf_counter() - started
    out["walk_cpu_s"] = time.process_time() - cpu  # this process only: robust to other load on the machine
    m = {**result.metrics.as_dict(), **result.statistics.as_dict()}
    out["status"] = "ok"
    out["metrics"] = {name: m[name] for name in (*REPORTED, *EXTRA)}
    if job.kind == "creep":
        out["creep"] = _creep(result)
    return out


def _creep(result: WalkResult) -> dict[str, float]:
    """Drift in the slope plane over the measured window (after settling): feet tips and body, m."""
    rec = result.recording
    normal = result.scene.terrain.normal
    uphill = np.cross([0.0, 1.0, 0.0], normal)  # the slope rises along +x: (cos, 0, sin)

    def in_plane(d: np.ndarray) -> np.ndarray:
        return d - (d @ normal)[..., None] * normal

    feet = in_plane(rec.foot_pos[-1] - rec.foot_pos[0])  # (6, 3)
    body = in_plane(rec.body_pos[-1] - rec.body_pos[0])
    return {
        "foot_max_m": float(np.linalg.norm(feet, axis=1).max()),
        "foot_mean_downhill_m": float(-(feet @ uphill).mean()),
        "body_m": float(np.linalg.norm(body)),
        "body_downhill_m": float(-(body @ uphill)),
        "creep_m": float(max(np.linalg.norm(feet, axis=1).max(), np.linalg.norm(body))),
    }


# --- the study ---------------------------------------------------------------------------------------------------


def ladder(candidate: str, servo: str, finest_factor: int) -> list[float]:
    """Steps from the candidate's coarsest down to ``finest_factor`` times finer, halving, coarsest first."""
    start = CANDIDATES[candidate].start[servo]
    halvings = math.ceil(math.log2(finest_factor) - 1e-9)
    return [start / 2**k for k in range(halvings + 1)]


@dataclass
class Study:
    """One servo model's study: which walks to run, and what their results say."""

    servo: str
    candidates: list[str]  # full study: every terrain
    screened: list[str]  # flat ladder, creep and the stability scan only
    rough_candidates: list[str]  # those of ``candidates`` that also get the rough ensemble
    terrains: list[str]  # deterministic terrains of the full study, plus "rough" for the ensemble
    finest_factor: int
    seeds: int
    rough_height: float
    rough_finest_factor: int
    creep_steps: int
    coarse_steps: list[float]
    start_ensemble: dict[str, list[float]] = field(default_factory=dict)  # candidate → steps
    ensemble_terrains: list[str] = field(default_factory=list)
    ensemble_size: int = 8
    results: dict[str, dict[str, Any]] = field(default_factory=dict)

    @property
    def all_candidates(self) -> list[str]:
        return self.candidates + [c for c in self.screened if c not in self.candidates]

    @property
    def deterministic(self) -> list[str]:
        return [t for t in self.terrains if t != "rough"]

    def terrains_of(self, candidate: str) -> list[str]:
        if candidate in self.candidates:
            return [t for t in self.terrains if t != "rough" or candidate in self.rough_candidates]
        return ["flat"]

    def ladder(self, candidate: str) -> list[float]:
        return ladder(candidate, self.servo, self.finest_factor)

    def steps(self, candidate: str) -> list[float]:
        """The ladder and the candidate's extra steps, coarsest first; the last is the reference."""
        ladder = self.ladder(candidate)
        extra = [s for s in CANDIDATES[candidate].extra.get(self.servo, ()) if ladder[-1] < s < ladder[0]]
        return sorted(set(ladder[:-1]) | set(extra), reverse=True) + ladder[-1:]

    def creep_steps_of(self, candidate: str) -> list[float]:
        """Where creep is measured: the coarsest steps of the ladder, and the extra steps."""
        extra = CANDIDATES[candidate].extra.get(self.servo, ())
        return sorted(set(self.ladder(candidate)[: self.creep_steps]) | set(extra), reverse=True)

    def rough_steps(self, candidate: str) -> list[float]:
        steps = self.ladder(candidate)
        return [s for s in steps if s >= steps[0] / self.rough_finest_factor * (1 - 1e-9)]

    def jobs(self) -> list[Job]:
        jobs: list[Job] = []
        for name in self.all_candidates:
            steps = self.steps(name)
            for terrain in self.terrains_of(name):
                if terrain == "rough":
                    for seed in range(self.seeds):
                        jobs += [
                            Job(self.servo, name, "walk", self.rough_terrain(seed), dt, seed)
                            for dt in self.rough_steps(name)
                        ]
                else:
                    jobs += [Job(self.servo, name, "walk", terrain, dt) for dt in steps]
            jobs += [Job(self.servo, name, "creep", "creep:slope:20", dt) for dt in self.creep_steps_of(name)]
            # the stability scan: flat walks at coarser steps than the ladder's
            jobs += [Job(self.servo, name, "walk", "flat", dt) for dt in self.coarse_steps if dt > steps[0] * 1.001]
        for name, steps in self.start_ensemble.items():
            for terrain in self.ensemble_terrains:
                for member in self.start_members(terrain):
                    jobs += [Job(self.servo, name, "walk", timestep=dt, **member) for dt in steps]
        return jobs

    @property
    def clearances(self) -> list[float]:
        """Start clearances of the start-height ensemble: the library's and a little higher."""
        return [_CLEARANCE + k * ENSEMBLE_CLEARANCE_STEP for k in range(self.ensemble_size)]

    def rough_terrain(self, seed: int) -> str:
        return f"rough:{self.rough_height:g}:{seed}"

    def get(self, candidate: str, kind: str, terrain: str, dt: float) -> dict[str, Any] | None:
        return self.results.get(Job(self.servo, candidate, kind, terrain, dt).key)

    def series(self, candidate: str, terrain: str) -> list[tuple[float, dict[str, Any]]]:
        """(step, result) of the candidate's walks on a terrain, coarsest first, scan steps included."""
        found = [
            (r["job"]["timestep"], r)
            for r in self.results.values()
            if r["job"]["candidate"] == candidate
            and r["job"]["kind"] == "walk"
            and r["job"]["terrain"] == terrain
            and r["job"].get("clearance") is None
        ]
        return sorted(found, key=lambda item: -item[0])

    def reference(self, candidate: str, terrain: str) -> tuple[dict[str, float] | None, dict[str, float], float]:
        """The finest step's metrics, the second finest's relative difference from them, and the finest step."""
        steps = self.ladder(candidate)
        fine, second = self.get(candidate, "walk", terrain, steps[-1]), self.get(candidate, "walk", terrain, steps[-2])
        if not (fine and second and fine["status"] == "ok" and second["status"] == "ok"):
            return None, {}, steps[-1]
        agreement = {name: _error(name, second["metrics"][name], fine["metrics"][name]) for name in REPORTED}
        return fine["metrics"], agreement, steps[-1]

    def converged(self, candidate: str, terrain: str) -> bool:
        ref, agreement, _ = self.reference(candidate, terrain)
        return ref is not None and all(abs(agreement[name]) <= REFERENCE_AGREEMENT for name in CRITERIA)

    def errors(self, candidate: str, terrain: str, dt: float) -> dict[str, float] | None:
        ref, _, _ = self.reference(candidate, terrain)
        got = self.get(candidate, "walk", terrain, dt)
        if ref is None or got is None or got["status"] != "ok":
            return None
        return {name: _error(name, got["metrics"][name], ref[name]) for name in REPORTED}

    def creep(self, candidate: str, dt: float) -> float | None:
        got = self.get(candidate, "creep", "creep:slope:20", dt)
        return got["creep"]["creep_m"] if got and got["status"] == "ok" else None

    def ill_conditioned(self, candidate: str, terrain: str) -> bool:
        """Whether the start-height ensemble shows one walk on this terrain, at the finest ensemble step, to be
        more sensitive than the agreement asked of a reference (then no single walk can show convergence)."""
        if candidate not in self.start_ensemble or terrain not in self.ensemble_terrains:
            return False
        _, ran, stats, _, spread = self.start_table(candidate, terrain)[-1]
        if ran < 2:
            return False
        for n in CRITERIA:
            scale = max(abs(stats[n][0]), DISTANCE_FLOOR) if n == "distance_m" else abs(stats[n][0])
            if scale and spread[n] / scale > REFERENCE_AGREEMENT:
                return True
        return False

    def accurate(self, candidate: str, dt: float, exempt: bool = False) -> tuple[bool, str]:
        """Whether every criterion metric is within TOLERANCE of a converged reference on every deterministic
        terrain of the study, and the first reason it is not. ``exempt``: skip the terrains the start-height
        ensemble shows to be ill-conditioned for this candidate."""
        for terrain in self.deterministic:
            if exempt and self.ill_conditioned(candidate, terrain):
                continue
            if terrain not in self.terrains_of(candidate):
                return False, f"screened: not run on {terrain}"
            got = self.get(candidate, "walk", terrain, dt)
            if got is not None and got["status"] != "ok":
                return False, f"{got['status']} on {terrain}"
            if not self.converged(candidate, terrain):
                return False, f"reference on {terrain} not converged"
            err = self.errors(candidate, terrain, dt)
            if err is None:
                return False, f"no result on {terrain}"
            worst = max(CRITERIA, key=lambda n: abs(err[n]))
            if abs(err[worst]) > TOLERANCE:
                return False, f"{SHORT[worst]} {err[worst]:+.1%} on {terrain}"
        return True, ""

    def passes(self, candidate: str, dt: float, exempt: bool = False) -> tuple[bool, str]:
        """Accurate at this step and at every finer step of the halving ladder short of the reference (no lucky
        point of a non-monotone curve), and creeping less than CREEP_LIMIT at this step. The extra steps between
        the ladder's are reported and may be picked themselves, but do not judge the others (docs/physics.md: on a
        slope some of them take another branch of the over-constrained stance)."""
        ladder = self.ladder(candidate)
        for finer in [dt, *(s for s in ladder[:-1] if s < dt)]:
            ok, reason = self.accurate(candidate, finer, exempt)
            if not ok:
                return False, reason if finer == dt else f"at {finer * 1000:g} ms: {reason}"
        creep = self.creep(candidate, dt)
        if creep is None:
            return False, "creep not measured"
        if creep >= CREEP_LIMIT:
            return False, f"creep {creep * 1000:.2f} mm"
        return True, ""

    def proposed(self, candidate: str, exempt: bool = False) -> tuple[float | None, str]:
        """The coarsest passing step of the candidate's ladder (never its reference), or None and why not."""
        why = ""
        for dt in self.steps(candidate)[:-1]:
            ok, reason = self.passes(candidate, dt, exempt)
            if ok:
                return dt, why
            why = why or f"{dt * 1000:g} ms: {reason}"
        return None, why

    def rough_table(self, candidate: str) -> list[tuple[float, int, dict[str, tuple[float, float]], dict]]:
        """The rough ensemble of a candidate (see :meth:`ensemble_table`)."""
        members = [{"terrain": self.rough_terrain(seed)} for seed in range(self.seeds)]
        return self.ensemble_table(candidate, self.rough_steps(candidate), members)

    def start_table(
        self, candidate: str, terrain: str
    ) -> list[tuple[float, int, dict[str, tuple[float, float]], dict]]:
        """The start-height ensemble of a candidate on a deterministic terrain (see :meth:`ensemble_table`)."""
        return self.ensemble_table(candidate, self.start_ensemble[candidate], self.start_members(terrain))

    def start_members(self, terrain: str) -> list[dict[str, Any]]:
        """The walks of a start-height ensemble; the first is the plain walk (the library's clearance)."""
        return [{"terrain": terrain, **({"clearance": c} if k else {})} for k, c in enumerate(self.clearances)]

    def ensemble_table(
        self, candidate: str, steps: list[float], members: list[dict[str, Any]]
    ) -> list[tuple[float, int, dict[str, tuple[float, float]], dict]]:
        """Per step: members that ran, ensemble mean ± 95 % CI per metric, and the paired (same member) difference
        from the finest step ± 95 % CI, relative to the finest step's mean."""
        steps = sorted(steps, reverse=True)
        finest = steps[-1]

        def get(dt: float, member: dict[str, Any]) -> dict[str, Any] | None:
            row = self.results.get(Job(self.servo, candidate, "walk", timestep=dt, **member).key)
            return row if row and row["status"] == "ok" else None

        rows = []
        for dt in steps:
            values: dict[str, list[float]] = {n: [] for n in REPORTED}
            paired: dict[str, list[float]] = {n: [] for n in REPORTED}
            refs: dict[str, list[float]] = {n: [] for n in REPORTED}
            ran = 0
            for member in members:
                got, fine = get(dt, member), get(finest, member)
                if not got:
                    continue
                ran += 1
                for n in REPORTED:
                    values[n].append(got["metrics"][n])
                    if fine:
                        paired[n].append(got["metrics"][n] - fine["metrics"][n])
                        refs[n].append(fine["metrics"][n])
            stats = {n: _mean_ci(values[n]) for n in REPORTED}
            spread = {n: float(np.std(values[n], ddof=1)) if len(values[n]) > 1 else math.nan for n in REPORTED}
            diffs = {}
            for n in REPORTED:
                if paired[n] and dt != finest:
                    mean, ci = _mean_ci(paired[n])
                    scale = abs(float(np.mean(refs[n])))
                    scale = max(scale, DISTANCE_FLOOR) if n == "distance_m" else scale or 1.0
                    diffs[n] = (mean / scale, ci / scale)
            rows.append((dt, ran, stats, diffs, spread))
        return rows


def _error(name: str, value: float, reference: float) -> float:
    """Relative error of a metric; a distance's relative to at least DISTANCE_FLOOR (a robot that barely moves,
    e.g. sliding back on a steep slope, would otherwise turn a fraction of a millimetre into a large error)."""
    if name == "distance_m":
        return (value - reference) / max(abs(reference), DISTANCE_FLOOR)
    return _relative(value, reference)


def _relative(value: float, reference: float) -> float:
    if reference == 0:
        return 0.0 if value == 0 else math.inf
    return (value - reference) / abs(reference)


def _mean_ci(values: Sequence[float]) -> tuple[float, float]:
    n = len(values)
    if n == 0:
        return math.nan, math.nan
    mean = float(np.mean(values))
    if n == 1:
        return mean, math.nan
    t = _T975[n - 2] if n - 2 < len(_T975) else 1.96
    return mean, t * float(np.std(values, ddof=1)) / math.sqrt(n)


# --- running -----------------------------------------------------------------------------------------------------


def run_all(jobs: list[Job], workers: int, cache: Path | None, label: str) -> dict[str, dict[str, Any]]:
    results: dict[str, dict[str, Any]] = {}
    if cache is not None and cache.exists():
        for line in cache.read_text().splitlines():
            row = json.loads(line)
            results[row["key"]] = row
    todo = sorted({j.key: j for j in jobs if j.key not in results}.values(), key=lambda j: -j.cost())
    total_cost = sum(j.cost() for j in todo) or 1.0
    print(
        f"[{label}] {len(jobs)} walks, {len(jobs) - len(todo)} from the cache, {len(todo)} to run",
        file=sys.stderr,
        flush=True,
    )
    started, done_cost = time.perf_counter(), 0.0
    with Pool(workers, maxtasksperchild=8) as pool:
        for k, row in enumerate(pool.imap_unordered(run_job, todo, chunksize=1), 1):
            results[row["key"]] = row
            if cache is not None:
                with cache.open("a") as f:
                    f.write(json.dumps(row) + "\n")
            done_cost += Job(**row["job"]).cost()
            elapsed = time.perf_counter() - started
            eta = elapsed * (total_cost / done_cost - 1.0)
            j = row["job"]
            status = row["status"] if row["status"] != "ok" else f"{row['walk_wall_s']:.1f} s"
            print(
                f"  [{label} {k}/{len(todo)} {elapsed:5.0f} s, ~{eta:4.0f} s left] {j['candidate']} {j['kind']} "
                f"{j['terrain']} {j['timestep'] * 1000:g} ms"
                + (f" start clearance {j['clearance'] * 1000:g} mm" if j.get("clearance") is not None else "")
                + f": {status}",
                file=sys.stderr,
                flush=True,
            )
    return results


def time_walks(servo: str, picks: list[tuple[str, float]], repeats: int) -> dict[tuple[str, float], dict[str, float]]:
    """Each (candidate, step) on flat and slope:20, one walk at a time in this process, the picks interleaved
    (so that a change in the machine's load falls on all of them): best of ``repeats``."""
    picks = list(dict.fromkeys(picks))
    walls: dict[tuple[str, float, str], list[float]] = {}
    for _ in range(repeats):
        for name, dt in picks:
            for terrain in ("flat", "slope:20"):
                row = run_job(Job(servo, name, "walk", terrain, dt))
                ok = row["status"] == "ok"
                walls.setdefault((name, dt, terrain), []).append(row["walk_wall_s"] if ok else math.inf)
                walls.setdefault((name, dt, terrain + " cpu"), []).append(row["walk_cpu_s"] if ok else math.inf)
    keys = ("flat", "slope:20", "flat cpu", "slope:20 cpu")
    timings = {(n, dt): {k: min(walls[n, dt, k]) for k in keys} for n, dt in picks}
    for (name, dt), best in timings.items():
        print(
            f"  [timing] {name} at {dt * 1000:g} ms: flat {best['flat']:.2f} s (CPU {best['flat cpu']:.2f} s), "
            f"slope:20 {best['slope:20']:.2f} s (CPU {best['slope:20 cpu']:.2f} s)",
            file=sys.stderr,
        )
    return timings


# --- reporting ---------------------------------------------------------------------------------------------------


def _fmt_value(name: str, value: float) -> str:
    return f"{value * 1000:.2f}" if name == "distance_m" else f"{value:.4g}"


def _fmt_err(err: float) -> str:
    return "—" if err is None or not math.isfinite(err) else f"{err * 100:+.2f} %"


class Out:
    """Plain or markdown tables."""

    def __init__(self, markdown: bool) -> None:
        self.markdown = markdown

    def table(self, header: Sequence[str], rows: Iterable[Sequence[str]], title: str = "") -> None:
        rows = [list(map(str, r)) for r in rows]
        if title:
            print(f"\n**{title}**\n" if self.markdown else f"\n{title}")
        if self.markdown:
            print("| " + " | ".join(header) + " |")
            print("| " + " | ".join("---" for _ in header) + " |")
            for r in rows:
                print("| " + " | ".join(r) + " |")
        else:
            widths = [max(len(h), *(len(r[k]) for r in rows)) if rows else len(h) for k, h in enumerate(header)]
            print("  ".join(h.rjust(w) for h, w in zip(header, widths, strict=True)))
            for r in rows:
                print("  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)))


def report(study: Study, out: Out, timings: dict[tuple[str, float], dict[str, float]]) -> dict[str, Any]:
    servo = study.servo
    today_dt = FIRST_RELEASE_STEPS[servo]
    base = timings.get((TODAY, today_dt), {}).get("flat")
    base_cpu = timings.get((TODAY, today_dt), {}).get("flat cpu")
    summary: dict[str, Any] = {"servo": servo, "candidates": {}}
    print(f"\n## Servo model `{servo}`\n" if out.markdown else f"\n===== servo model {servo} =====")

    def speed(name: str, dt: float) -> str:
        """Today's flat walk time over this one's: wall, and (more robust on a loaded machine) CPU."""
        wall, cpu = (timings.get((name, dt), {}).get(k) for k in ("flat", "flat cpu"))
        return f"{base / wall:.2f}× (CPU {base_cpu / cpu:.2f}×)" if base and wall and base_cpu and cpu else "—"

    # Per candidate: the ladder on each deterministic terrain.
    for name in study.all_candidates:
        for terrain in (t for t in study.terrains_of(name) if t != "rough"):
            ref, agreement, finest = study.reference(name, terrain)
            rows = []
            for dt, r in study.series(name, terrain):
                scan = " (scan)" if dt > study.ladder(name)[0] * 1.001 else ""
                if r["status"] != "ok":
                    rows.append(
                        [f"{dt * 1000:g}{scan}", *([r["status"]] * len(REPORTED)), "", f"{r['walk_wall_s']:.2f}"]
                    )
                    continue
                m = r["metrics"]
                err = study.errors(name, terrain, dt) or {}
                cells = [f"{_fmt_value(n, m[n])} ({'ref' if dt == finest else _fmt_err(err.get(n))})" for n in REPORTED]
                rows.append(
                    [f"{dt * 1000:g}{scan}", *cells, f"{m['max_slip_m'] * 1000:.1f}", f"{r['walk_wall_s']:.2f}"]
                )
            conv = "converged" if study.converged(name, terrain) else "NOT converged"
            agree = ", ".join(f"{SHORT[n]} {_fmt_err(agreement[n])}" for n in CRITERIA) if agreement else "—"
            header = ["step ms", *(f"{SHORT[n]} {UNITS[n]}" for n in REPORTED), "max slip mm", "wall s"]
            title = f"{servo} · {name} · {terrain}: reference {finest * 1000:g} ms {conv} (second finest: {agree})"
            out.table(header, rows, title)

    # Ensembles: rough seeds, and start heights on deterministic terrains (how sensitive is one walk?).
    def ensemble(rows_in: list, what: str, title: str) -> None:
        rows = []
        for dt, ran, stats, diffs, spread in rows_in:
            cells = []
            for n in REPORTED:
                mean, ci = stats[n]
                scale = 1000 if n == "distance_m" else 1
                cell = f"{mean * scale:.4g} ± {ci * scale:.2g} (sd {spread[n] / abs(mean) * 100 if mean else 0:.1f} %)"
                if n in diffs:
                    cell += f" Δ {diffs[n][0] * 100:+.1f} ± {diffs[n][1] * 100:.1f} %"
                cells.append(cell)
            rows.append([f"{dt * 1000:g}", str(ran), *cells])
        out.table(["step ms", what, *(f"{SHORT[n]} {UNITS[n]}" for n in REPORTED)], rows, title)

    legend = (
        "mean ± 95 % CI (sd: one walk's spread, relative); Δ: paired (same {}) difference from the finest step, "
        "relative to its mean, ± 95 % CI"
    )
    for name in (c for c in study.candidates if "rough" in study.terrains_of(c)):
        title = f"{servo} · {name} · rough:{study.rough_height:g} ensemble: {legend.format('seed')}"
        ensemble(study.rough_table(name), "seeds", title)
    for name in study.start_ensemble:
        for terrain in study.ensemble_terrains:
            clearances = f"{study.clearances[0] * 1000:g}–{study.clearances[-1] * 1000:g} mm"
            title = f"{servo} · {name} · {terrain}, start clearance {clearances}: {legend.format('start')}"
            ensemble(study.start_table(name, terrain), "starts", title)

    # Creep.
    rows = []
    for name in study.all_candidates:
        for dt in study.creep_steps_of(name):
            got = study.get(name, "creep", "creep:slope:20", dt)
            if not got:
                continue
            if got["status"] != "ok":
                rows.append([name, f"{dt * 1000:g}", got["status"], "", "", "", ""])
                continue
            c = got["creep"]
            rows.append(
                [
                    name,
                    f"{dt * 1000:g}",
                    f"{c['foot_max_m'] * 1000:.3f}",
                    f"{c['foot_mean_downhill_m'] * 1000:+.3f}",
                    f"{c['body_m'] * 1000:.3f}",
                    f"{c['body_downhill_m'] * 1000:+.3f}",
                    f"{got['metrics']['electrical_energy_j']:.1f}",
                ]
            )
    header = ["candidate", "step ms", "feet max mm", "feet downhill mm", "body mm", "body downhill mm", "elec. E J"]
    out.table(header, rows, f"{servo} · creep standing on slope:20 for 6 s (in the slope plane)")

    # References side by side: does each friction model converge to one limit whatever the integrator?
    rows = []
    for name in study.all_candidates:
        for terrain in (t for t in study.terrains_of(name) if t != "rough"):
            ref, agreement, finest = study.reference(name, terrain)
            if ref is None:
                rows.append([name, terrain, f"{finest * 1000:g}", *(["—"] * len(REPORTED)), "NO"])
                continue
            rows.append(
                [
                    name,
                    terrain,
                    f"{finest * 1000:g}",
                    *(f"{_fmt_value(n, ref[n])} ({_fmt_err(agreement[n])})" for n in REPORTED),
                    "yes" if study.converged(name, terrain) else "NO",
                ]
            )
    header = ["candidate", "terrain", "ref step ms", *(f"{SHORT[n]} {UNITS[n]}" for n in REPORTED), "converged"]
    out.table(header, rows, f"{servo} · references (finest step; in brackets: second finest against it)")

    # Candidates at their proposed default (or, failing one, their coarsest step).
    rows = []
    for name in study.all_candidates:
        dt, why = study.proposed(name)
        loose, loose_why = study.proposed(name, exempt=True)
        shown = dt or loose or (today_dt if name == TODAY else study.ladder(name)[0])
        if dt is not None:
            verdict = "passes" + (f"; coarser fails ({why})" if why else "")
        elif loose is not None:
            verdict = f"fails strictly ({why}); passes with ill-conditioned terrains judged by ensemble only"
            verdict += f"; coarser fails ({loose_why})" if loose_why and loose_why != why else ""
        else:
            verdict = f"fails: {why}"
        entry: dict[str, Any] = {
            "proposed_timestep": dt,
            "proposed_timestep_ill_conditioned_exempt": loose,
            "shown_timestep": shown,
            "why_not_coarser": why,
            "ill_conditioned": [t for t in study.deterministic if study.ill_conditioned(name, t)],
        }
        for k, terrain in enumerate(study.deterministic):
            err = study.errors(name, terrain, shown) or {}
            creep = study.creep(name, shown)
            first = k == 0
            rows.append(
                [
                    name if first else "",
                    f"{shown * 1000:g}" if first else "",
                    terrain + (" (ill-conditioned)" if study.ill_conditioned(name, terrain) else ""),
                    *(_fmt_err(err.get(n)) for n in REPORTED),
                    (f"{creep * 1000:.3f}" if creep is not None else "—") if first else "",
                    speed(name, shown) if first else "",
                    verdict if first else "",
                ]
            )
            entry.setdefault("errors", {})[terrain] = err
        entry["creep_m"] = study.creep(name, shown)
        entry["wall_flat_s"] = timings.get((name, shown), {}).get("flat")
        entry["cpu_flat_s"] = timings.get((name, shown), {}).get("flat cpu")
        summary["candidates"][name] = entry
    header = ["candidate", "step ms", "terrain", *SHORT.values(), "creep mm", "speed vs first release", "verdict"]
    title = (
        f"{servo} · candidates at their coarsest passing step, else their coarsest step (error against the "
        f"candidate's own reference; speed: flat walk wall time of {TODAY} at {today_dt * 1000:g} ms over this one; "
        "ill-conditioned: a start-height ensemble spreads more than 0.5 % at its finest step)"
    )
    out.table(header, rows, title)

    rows = [
        [
            name,
            f"{dt * 1000:g}",
            f"{t['flat']:.2f} ({t['flat cpu']:.2f})",
            f"{t['slope:20']:.2f} ({t['slope:20 cpu']:.2f})",
            speed(name, dt),
        ]
        for (name, dt), t in timings.items()
    ]
    title = f"{servo} · wall (CPU) time per walk (7 s simulated), one at a time, interleaved, best of the repeats"
    out.table(["candidate", "step ms", "flat s", "slope:20 s", "flat speed vs first release"], rows, title)

    for exempt in (False, True):
        if exempt and not study.start_ensemble:
            break
        rule = "ill-conditioned terrains judged by ensemble only" if exempt else "strict"
        passing = {n: study.proposed(n, exempt)[0] for n in study.candidates}
        passing = {n: dt for n, dt in passing.items() if dt is not None and (n, dt) in timings}
        if passing:
            best = min(passing, key=lambda n: timings[n, passing[n]]["flat cpu"])
            summary["chosen_ill_conditioned_exempt" if exempt else "chosen"] = {
                "candidate": best,
                "timestep": passing[best],
                "opt": CANDIDATES[best].opt,
            }
            print(
                f"\nCHOSEN for {servo} ({rule}): {best} at {passing[best] * 1000:g} ms, {speed(best, passing[best])} "
                f"as fast as the first release's default; MjModel.opt: {CANDIDATES[best].opt}"
            )
        else:
            print(f"\nno candidate meets every criterion for {servo} ({rule})")
    return summary


# --- main --------------------------------------------------------------------------------------------------------


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--servo", default="coppeliasim", help="coppeliasim, mx106, or both (comma-separated)")
    parser.add_argument("--candidates", default=DEFAULT_CANDIDATES, help=f"full study; from: {', '.join(CANDIDATES)}")
    parser.add_argument("--screen", default=DEFAULT_SCREENED, help="candidates studied on flat (and creep) only")
    parser.add_argument("--rough-candidates", default=DEFAULT_ROUGH, help="full candidates that get the ensemble")
    parser.add_argument("--terrains", default="flat,slope:20,slope:35,rough", help="'rough' is the ensemble")
    parser.add_argument("--finest-factor", type=int, default=32, help="the reference is this many times finer")
    parser.add_argument("--seeds", type=int, default=20, help="rough ensemble size")
    parser.add_argument("--rough-height", type=float, default=0.05, help="m, of rough:HEIGHT:SEED")
    parser.add_argument("--rough-finest-factor", type=int, default=4, help="rough steps down to this many times finer")
    parser.add_argument("--creep-steps", type=int, default=3, help="creep at this many coarsest steps of each ladder")
    parser.add_argument("--coarse-steps", default="0.005,0.0025", help="stability scan on flat above each ladder, s")
    parser.add_argument(
        "--start-ensemble",
        default="",
        help="CANDIDATE@STEP,STEP;... : walks from --ensemble-size start heights at these steps, to measure how "
        "sensitive one walk is (no ensemble by default)",
    )
    parser.add_argument("--ensemble-terrains", default="flat,slope:35", help="terrains of the start-height ensemble")
    parser.add_argument("--ensemble-size", type=int, default=8, help="start heights: 2 mm, 2.05 mm, ...")
    parser.add_argument("--timing-repeats", type=int, default=3)
    parser.add_argument("--time", default="", help="CANDIDATE@STEP,STEP;... : more (candidate, step) to time")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--cache", type=Path, default=None, help="JSON lines file: reuse and extend finished walks")
    parser.add_argument("--json", type=Path, default=None, help="write the summary here")
    parser.add_argument("--markdown", action="store_true", help="print tables as markdown")
    args = parser.parse_args()

    def names(text: str) -> list[str]:
        found = [c.strip() for c in text.split(",") if c.strip()]
        unknown = [c for c in found if c not in CANDIDATES]
        if unknown:
            sys.exit(f"unknown candidates {unknown}; known: {', '.join(CANDIDATES)}")
        return found

    candidates, screened, rough = names(args.candidates), names(args.screen), names(args.rough_candidates)
    if TODAY not in candidates:
        candidates.insert(0, TODAY)  # the baseline of every ratio
    terrains = [t.strip() for t in args.terrains.split(",") if t.strip()]
    servos = [s.strip() for s in args.servo.split(",")]
    coarse = [float(s) for s in args.coarse_steps.split(",") if s.strip()]
    extra_timings = []
    for item in (i for i in args.time.split(";") if i.strip()):
        name, _, steps = item.partition("@")
        extra_timings += [(names(name)[0], float(x)) for x in steps.split(",")]
    start_ensemble: dict[str, list[float]] = {}
    for item in (i for i in args.start_ensemble.split(";") if i.strip()):
        name, _, steps = item.partition("@")
        start_ensemble[names(name)[0]] = [float(x) for x in steps.split(",")]

    started = time.perf_counter()
    studies = [
        Study(
            servo,
            candidates,
            [c for c in screened if c not in candidates],
            [c for c in rough if c in candidates],
            terrains,
            args.finest_factor,
            args.seeds,
            args.rough_height,
            args.rough_finest_factor,
            args.creep_steps,
            coarse,
            start_ensemble,
            [t.strip() for t in args.ensemble_terrains.split(",") if t.strip()],
            args.ensemble_size,
        )
        for servo in servos
    ]
    results = run_all([j for s in studies for j in s.jobs()], args.workers, args.cache, "+".join(servos))
    print(f"walks done in {time.perf_counter() - started:.0f} s", file=sys.stderr, flush=True)

    summaries = []
    for study in studies:
        study.results = {k: r for k, r in results.items() if r["job"]["servo"] == study.servo}
        picks = [(TODAY, FIRST_RELEASE_STEPS[study.servo])]
        for name in study.candidates:
            for exempt in (False, True):
                dt, _ = study.proposed(name, exempt)
                picks += [(name, dt)] if dt is not None else []
            picks += [(name, study.ladder(name)[0])]  # the coarsest step too, for the speed it would give
        picks += [(name, dt) for name, dt in extra_timings if name in study.all_candidates]
        timings = time_walks(study.servo, picks, args.timing_repeats)
        summary = report(study, Out(args.markdown), timings)
        summary["timings"] = {f"{n}@{dt:g}": t for (n, dt), t in timings.items()}
        summaries.append(summary)
    total = time.perf_counter() - started
    print(f"\nwhole study: {total:.0f} s wall, {args.workers} workers")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"summaries": summaries, "wall_s": total}, indent=1, default=str))


if __name__ == "__main__":
    main()
