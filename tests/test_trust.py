"""Numbers a user can trust: studies that a rerun does not change, searches that do not mix, stored rows that are
never reused by other code, a measured window that is exactly what it says, verdicts with stated tests."""

import json
import random
import sqlite3
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexgait.fingerprint import source_fingerprint
from hexgait.metrics import trapezoid
from hexgait.scenario import walk_settings
from hexgait.studies import ResultsStore
from hexgait.studies.grid import grid_points
from hexgait.studies.paper.body_height import BodyHeight, near_optimal
from hexgait.studies.paper.foot_radius import FootRadius
from hexgait.studies.paper.rough import Plan, Rough, passed
from hexgait.studies.paper.slope import Slope
from hexgait.studies.report import FIRST_RELEASE_CLAIMS, FIRST_RELEASE_WALK, render_report, reproduce
from hexgait.studies.runner import Execution, make_points, run_sweep
from hexgait.studies.study import run_study
from hexgait.walk import simulate_walk

FAST = {"servo": "mx106", "settle_time": 0.2}  # the cheaper servo model, a short settling
SERIAL = Execution(workers=1, progress=False)
TINY_PLAN = Plan(2, (0.1,), (0,), (0,), (), (0.1,), ("elevator",), (0.1,))  # one walk of each closed-loop part


class SmallSlope(Slope):
    """The slope study on a two-point grid: everything it finds above 0° comes from its bisection."""

    quick_grid = {"slope_deg": [0.0, 60.0]}  # noqa: RUF012


def test_a_study_rerun_on_its_store_gives_identical_findings_and_table(tmp_path):
    study = SmallSlope()
    with ResultsStore(tmp_path / "r.sqlite") as store:
        first = run_study(study, store, tmp_path / "a", quick=True, execution=SERIAL, overrides=FAST)
        again = run_study(study, store, tmp_path / "b", quick=True, execution=SERIAL, overrides=FAST)
    assert len(first.rows) > 4, "the bisection ran"
    assert sum(s.ran for s in again.sweeps) == 0 and sum(s.skipped for s in again.sweeps) == len(first.rows)
    assert again.findings == first.findings
    assert (tmp_path / "b" / "slope.csv").read_bytes() == (tmp_path / "a" / "slope.csv").read_bytes()
    assert first.findings["max_climbable_slope_deg"] > 0.0  # found by bisection, then reused


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6), low=st.sampled_from([0.0, 20.0, 25.0]), width=st.sampled_from([5.0, 10.0, 60.0]))
def test_the_slope_bisection_walking_two_at_once_asks_the_same_points_in_fewer_rounds(seed, low, width):
    """Whatever the walks' outcomes (monotone in the slope or not), the speculative bisection's rows are those of
    the one-at-a-time bisection, in their order."""

    def outcome(slope):
        return random.Random(f"{seed}:{slope}").random() < 0.5

    def runner(calls):
        def run(scenarios):
            calls.append(len(scenarios))
            return [_slope_row(s["slope_deg"], outcome(s["slope_deg"])) for s in scenarios]

        return run

    grid = [_slope_row(low, True), _slope_row(low + width, False)]
    one, two = [], []
    alone = Slope().refine(grid, {}, runner(one), at_once=1)
    paired = Slope().refine(grid, {}, runner(two), at_once=2)
    assert [r["slope_deg"] for r in paired] == [r["slope_deg"] for r in alone]
    assert one == [1] * len(alone) and max(two) <= 2 and len(two) <= len(one)
    assert len(two) < len(one) or len(alone) < 2 or not any(outcome(r["slope_deg"]) for r in alone[:-1])


def _slope_row(slope, climbs):
    return {"slope_deg": slope, "status": "ok", "fell": False, "slipped": not climbs, "distance_m": 0.05}


def _tiny(study, grid, **attributes):
    return type(f"Tiny{type(study).__name__}", (type(study),), {"quick_grid": grid, **attributes})()


def test_reproduce_on_its_own_store_rewrites_the_same_report_but_its_timing_line(tmp_path, monkeypatch):
    tiny = {
        "body-height": _tiny(BodyHeight(), {"step_height": [0.025], "body_height": [0.05, 0.0625]}),
        "foot-radius": _tiny(FootRadius(), {"step_height": [0.025], "foot_radius": [0.3, 0.35]}),
        "slope": _tiny(Slope(), {"slope_deg": [0.0, 60.0]}),
        "rough": _tiny(Rough(), {"rough_height": [0.025, 0.1], "seed": [0, 1]}, quick_plan=TINY_PLAN),
    }
    monkeypatch.setattr("hexgait.studies.report.STUDIES", tiny)
    first = reproduce(tmp_path, quick=True, execution=SERIAL, overrides=FAST)
    report = first.report.read_text().splitlines()
    tables = {p.name: p.read_bytes() for p in tmp_path.glob("*.csv")}
    again = reproduce(tmp_path, quick=True, execution=SERIAL, overrides=FAST)
    rerun = again.report.read_text().splitlines()
    differing = [(a, b) for a, b in zip(report, rerun, strict=True) if a != b]
    assert all(a.startswith("Timing:") for a, _ in differing)
    assert next(line for line in rerun if line.startswith("Timing:")).startswith("Timing: all ")  # all reused
    assert {p.name: p.read_bytes() for p in tmp_path.glob("*.csv")} == tables
    assert "## What moved since the first release" not in report  # a quick run is not the first release's
    full = render_report(first, quick=False, overrides={}).splitlines()  # as a full run with the defaults shows it
    moved = full[full.index("## What moved since the first release") + 1 :]
    moved = moved[: next(i for i, line in enumerate(moved) if line.startswith("## "))]
    for claim, before in FIRST_RELEASE_CLAIMS.items():  # every claim the first release made, beside ours now
        assert sum(line.startswith(f"| {claim} | {before} | ") for line in moved) == 1, claim
    walk = next(line for line in moved if line.startswith("| the paper's walk: "))
    assert all(f"`{metric}`" in walk for metric in FIRST_RELEASE_WALK)


def test_a_search_is_identified_by_everything_that_defines_its_objective(tmp_path):
    pytest.importorskip("optuna")
    from hexgait.studies.optimize import optimize

    db = tmp_path / "search.sqlite"
    slow = {**FAST, "warmup_cycles": 0, "speed": 0.005}
    fast = {**FAST, "warmup_cycles": 0, "speed": 0.02}
    first = optimize(db, 2, slow, seed=3, execution=SERIAL)
    other = optimize(db, 2, fast, seed=3, execution=SERIAL)
    assert other.study_name != first.study_name
    assert other.trials == 2  # a separate search: it does not report the other one's trials as its own
    again = optimize(db, 1, slow, seed=3, execution=SERIAL)
    assert again.study_name == first.study_name and again.trials == 3  # identical conditions: continued
    assert again.best_value <= first.best_value


def test_an_improvement_inside_the_numerical_error_is_not_significant():
    from hexgait.studies.numerics import NumericalError
    from hexgait.studies.optimize import SearchResult

    error = NumericalError("electrical_cost_of_transport", 10.0, 10.0, 0.03, 0.001)
    close = SearchResult({}, 9.8, 10.0, error, error, 5, "s")
    far = SearchResult({}, 8.0, 10.0, error, error, 5, "s")
    assert close.improvement == pytest.approx(0.02) and not close.significant
    assert far.significant


def _one_point(tmp_path):
    points = make_points(grid_points({"step_height": [0.03]}, {**FAST, "duration": 0.5}))
    return points, tmp_path / "r.sqlite"


def test_a_row_computed_by_other_code_is_recomputed_and_counted_stale(tmp_path):
    points, db = _one_point(tmp_path)
    with ResultsStore(db) as store:
        assert run_sweep(points, store, SERIAL).ran == 1
        assert run_sweep(points, store, SERIAL).ran == 0  # same code: reused
    with sqlite3.connect(db) as connection:
        connection.execute("UPDATE results SET source_fingerprint = 'older-code', sum_rms_power_w = -1")
    with ResultsStore(db) as store:
        summary = run_sweep(points, store, SERIAL)
        (row,) = store.rows()
    assert (summary.ran, summary.stale) == (1, 1)
    assert row["source_fingerprint"] == source_fingerprint() and row["sum_rms_power_w"] > 0


def test_version_and_export_carry_the_source_fingerprint(tmp_path):
    version = subprocess.run([sys.executable, "-m", "hexgait", "--version"], capture_output=True, text=True)
    assert version.returncode == 0 and source_fingerprint() in version.stdout
    points, db = _one_point(tmp_path)
    with ResultsStore(db) as store:
        run_sweep(points, store, SERIAL)
        store.export(tmp_path / "r.csv", "csv")
    import pandas as pd

    assert list(pd.read_csv(tmp_path / "r.csv")["source_fingerprint"]) == [source_fingerprint()]


def test_the_fingerprint_changes_with_the_source(tmp_path, monkeypatch):
    import hexgait.fingerprint as fingerprint

    package = tmp_path / "hexgait"
    package.mkdir()
    (package / "metrics.py").write_text("GRAVITY = 9.81\n")
    monkeypatch.setattr(fingerprint, "_PACKAGE", package)
    fingerprint.source_fingerprint.cache_clear()
    before = fingerprint.source_fingerprint()
    (package / "metrics.py").write_text("GRAVITY = 9.80665\n")
    fingerprint.source_fingerprint.cache_clear()
    after = fingerprint.source_fingerprint()
    fingerprint.source_fingerprint.cache_clear()
    assert before != after


def test_the_fingerprint_and_the_report_name_numpys_vector_paths(monkeypatch):
    import hexgait.fingerprint as fingerprint

    fingerprints, texts = [], []
    for features in (["X86_V3"], ["X86_V3", "X86_V4", "AVX512_ICL"], []):  # AVX2, AVX-512, none dispatched
        monkeypatch.setattr(fingerprint, "numpy_simd", lambda features=features: features)
        fingerprint.source_fingerprint.cache_clear()
        fingerprints.append(fingerprint.source_fingerprint())
        texts.append(fingerprint.platform_text())
    fingerprint.source_fingerprint.cache_clear()
    assert len(set(fingerprints)) == 3
    assert texts[1].endswith("with SIMD X86_V3, X86_V4, AVX512_ICL") and texts[2].endswith("baseline only")


def test_warmup_cycles_move_the_measured_window_by_whole_cycles(robot):
    two = simulate_walk(robot, walk_settings({"servo": "mx106", "cycle_time": 1.2, "speed": 0.02, "cycles": 2}))
    warm = simulate_walk(robot, walk_settings({"servo": "mx106", "cycle_time": 1.2, "speed": 0.02, "warmup_cycles": 1}))
    half = len(two.recording.t) // 2
    assert len(warm.recording.t) == half
    for name in ("t", "q", "tau", "omega", "body_pos", "foot_force", "qpos"):
        np.testing.assert_array_equal(getattr(warm.recording, name), getattr(two.recording, name)[half:])
    assert warm.metrics.measured_time_s == pytest.approx(1.2)
    assert warm.statistics.sim_time_s == two.statistics.sim_time_s  # the warm-up is walked, only not measured
    ticks = len(two.recording.tau_tick_end) // 2
    np.testing.assert_array_equal(warm.recording.tau_tick_end, two.recording.tau_tick_end[ticks:])
    ends = two.recording.tau_tick_end[ticks:] * two.recording.omega_tick_end[ticks:]
    power = np.sqrt(trapezoid(two.recording.power[half:] ** 2, ends**2, two.recording.dt) / 1.2).sum()
    assert warm.metrics.sum_rms_power_w == pytest.approx(power, rel=1e-12)


def test_walk_json_reports_the_warmup():
    args = ["walk", "--servo", "mx106", "--cycle-time", "1.2", "--speed", "0.02", "--warmup-cycles", "1", "--json"]
    result = subprocess.run([sys.executable, "-m", "hexgait", *args], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    metrics = json.loads(result.stdout)
    assert metrics["warmup_cycles"] == 1 and metrics["measured_time_s"] == pytest.approx(1.2)


def test_a_margin_that_cannot_be_computed_is_null_with_its_count(robot):
    from hexgait.metrics import _min_stability_margin

    walk = simulate_walk(robot, walk_settings({**FAST, "duration": 0.5}))
    steps = walk.settings.steps_per_tick
    airborne = walk.recording.foot_force.copy()
    airborne[steps * 3 - 1 : steps * 4] = 0.0  # no foot loaded at two control ticks (3 and 4)
    rec = walk.recording
    assert _min_stability_margin(rec.com, rec.foot_pos, airborne, steps, 1.0) == (None, 2)
    margin, unsupported = _min_stability_margin(rec.com, rec.foot_pos, rec.foot_force, steps, 1.0)
    assert margin is not None and margin > 0 and unsupported == 0


def _row(**values):
    base = {"status": "ok", "fell": 0, "commanded_distance_m": 0.06, "progress": 1.0}
    return {**base, "lateral_deviation_m": 0.0, **values}


def test_rough_terrain_passes_only_within_the_progress_band_and_the_lateral_bound():
    assert passed(_row())
    assert not passed(_row(progress=1.27))  # 127 % of the commanded travel is not success
    assert not passed(_row(progress=0.73))
    assert not passed(_row(progress=None))  # nothing commanded: nothing to get through
    assert not passed(_row(lateral_deviation_m=0.016))  # 27 % sideways
    assert not passed(_row(fell=1))


def test_a_power_rise_inside_the_numerical_error_does_not_agree():
    findings = {
        "power_trend_spearman_rho": 0.5,
        "power_trend_p_value": 0.2,
        "power_rise_fraction": 0.04,
        "power_w": [(0.0, 2.39), (10.0, 2.62), (20.0, 2.47)],
    }
    flat = Slope()._power_claim(findings, relative_error=0.03)
    assert not flat.agrees and "Spearman" in flat.test and "3.0%" in flat.test
    rising = {**findings, "power_trend_p_value": 0.01, "power_rise_fraction": 0.3}
    assert Slope()._power_claim(rising, relative_error=0.03).agrees


def test_an_optimum_is_only_as_precise_as_the_numerical_error():
    curve = [(0.05, 2.00), (0.0625, 2.03), (0.075, 2.10), (0.1, 2.5)]
    assert near_optimal(curve, 0.01) == [0.05, 0.0625]
    assert near_optimal(curve, 0.0) == [0.05]
