"""The rough study's controller axis: the paper's part unchanged, every compared controller's closed-loop walks, the
ablation and sensing parts, the report's tables side by side, and `--controller` checked up front."""

import json
import subprocess
import sys

import pytest

from hexgait.cli import main
from hexgait.controllers.reflexes import PIECES
from hexgait.studies.grid import grid_points
from hexgait.studies.paper.rough import QUICK, Plan, Rough, terrain_group
from hexgait.studies.registry import STUDIES
from hexgait.studies.runner import Execution, make_points
from hexgait.studies.store import ResultsStore
from hexgait.studies.study import run_study, study_scenarios

TINY = Plan(
    cycles=2,
    heights=(0.1,),
    seeds=(0,),
    field_seeds=(),
    headings_deg=(),
    ablation_heights=(0.1,),
    ablation_pieces=("elevator",),
    sensing_heights=(0.1,),
)


class TinyRough(Rough):
    """The rough study on one walk a part, with the cheaper servo model."""

    fixed = {**Rough.fixed, "servo": "mx106", "settle_time": 0.2}  # noqa: RUF012
    quick_grid = {"rough_height": [0.1], "seed": [0]}  # noqa: RUF012
    quick_plan = TINY


SERIAL = Execution(workers=1, progress=False)


def hexgait(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "hexgait", *args], capture_output=True, text=True, timeout=120, cwd=cwd
    )


def test_the_papers_part_is_the_fixed_gait_one_cycle_as_before():
    study = Rough()
    scenarios, fixed = study_scenarios(study)
    paper = grid_points(study.grid, fixed)  # what the study walked before it compared controllers
    assert scenarios[: len(paper)] == paper
    assert all("controller" not in s and "cycles" not in s for s in paper)  # the same keys as before: reused


def test_every_compared_controller_walks_every_terrain_and_the_reactive_one_its_ablation_and_sensing():
    scenarios, _ = study_scenarios(Rough(), quick=True, controllers=("fixed", "reactive"))
    loop = [s for s in scenarios if s.get("cycles") == QUICK.cycles]
    by_controller = {c: [s for s in loop if s["controller"] == c] for c in ("fixed", "reactive")}
    plain = [s for s in by_controller["reactive"] if "reactive_disable" not in s and "sensing" not in s]
    assert len(plain) == len(by_controller["fixed"]) > 0
    assert {s.get("reactive_disable") for s in by_controller["reactive"]} == {None, *PIECES}
    assert any(s.get("sensing") == "estimated" and s["sensor_delay"] == 0.02 for s in by_controller["reactive"])
    real = [(s["sensing"], s["sensor_delay"]) for s in by_controller["reactive"] if s.get("servo") == "mx106"]
    assert sorted(real) == [("estimated", 0.02), ("ideal", 0.0)]  # the sensing again, with the real servo's law
    for study, overrides in ((TinyRough(), {}), (Rough(), {"servo": "mx106"})):  # `study rough --servo mx106`
        on_it, _ = study_scenarios(study, quick=True, overrides=overrides, controllers=("reactive",))
        assert {s["servo"] for s in on_it} == {"mx106"}  # a study on that law already: its sensing walks once
        assert [s["sensing"] for s in on_it if "sensing" in s] == ["estimated"]
    assert {terrain_group({"rough_height": None, **s}) for s in plain if "terrain" in s} >= {
        "rocks:0.15:0.25",
        "blocks:0.05:0.15",
        "curb:0.1:0.25",
        "stairs:0.06:0.2:0.25",
    }
    fixed_only, _ = study_scenarios(Rough(), quick=True, controllers=("fixed",))
    assert all(s.get("controller", "fixed") == "fixed" for s in fixed_only)  # no ablation without reactive


def test_the_store_keys_tell_the_controllers_apart():
    fixed, reactive = make_points(
        [{"rough_height": 0.1, "seed": 0}, {"rough_height": 0.1, "seed": 0, "controller": "reactive"}]
    )
    assert fixed.key != reactive.key
    (again,) = make_points([{"rough_height": 0.1, "seed": 0, "controller": "fixed"}])
    assert again.key == fixed.key  # the default spelled out is the same walk


def test_a_field_ensemble_groups_its_seeds_and_a_step_its_headings():
    assert terrain_group({"rough_height": 0.05, "terrain": "rough:0.05:3"}) == "rough:0.05"
    assert terrain_group({"terrain": "rocks:0.15:0.25:7"}) == "rocks:0.15:0.25"
    assert terrain_group({"terrain": "blocks:0.05:0.15:0"}) == "blocks:0.05:0.15"
    assert terrain_group({"terrain": "curb:0.1:0.25"}) == "curb:0.1:0.25"


def test_the_study_compares_the_controllers_side_by_side_and_a_rerun_changes_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(STUDIES, "rough", TinyRough())
    out = tmp_path / "rough"
    argv = [
        "study",
        "rough",
        "--quick",
        "--controller",
        "fixed,reactive",
        "--workers",
        "1",
        "--out",
        str(out),
        "--json",
    ]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    first = json.loads(printed)["findings"]
    assert set(first["closed_loop"]) == {"fixed", "reactive"}
    assert set(first["closed_loop"]["reactive"]) == {"rough:0.1"}
    assert set(first["ablation"]) == {"without elevator on rough:0.1"}
    assert set(first["sensing"]) == {"estimated, 20 ms on rough:0.1"}
    table = (out / "rough.csv").read_bytes()
    assert main(argv) == 0
    assert capsys.readouterr().out == printed  # the same findings, byte for byte, from the stored walks
    assert (out / "rough.csv").read_bytes() == table
    with ResultsStore(out / "results.sqlite") as store:
        again = run_study(TinyRough(), store, out, True, SERIAL, controllers=("fixed", "reactive"))
    assert sum(s.ran for s in again.sweeps) == 0  # every walk reused from the store
    report = "\n".join(again.study.report_table(again.rows))
    assert "| `rough:0.1` |" in report
    assert "| fixed: pass | fixed: progress | fixed: fell | fixed: CoT | reactive: pass |" in report
    assert "| without elevator on `rough:0.1` |" in report and "| estimated, 20 ms on `rough:0.1` |" in report
    assert "The paper could not" in report


def test_an_unknown_controller_or_several_for_a_study_that_compares_none_is_one_error_line(tmp_path):
    for args, fragment in (
        (["study", "rough", "--controller", "fixed,bogus"], "bogus"),
        (["study", "slope", "--controller", "fixed,reactive"], "slope"),
        (["reproduce", "--quick", "--controller", "reactive,reactive"], "repeat"),
    ):
        result = hexgait(*args, "--out", "o", cwd=tmp_path)
        assert result.returncode == 2, result.stderr
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and fragment in lines[0], result.stderr
        assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("controllers", [("reactive",), ("fixed", "reactive")])
def test_the_paper_claim_walks_the_fixed_gait_whatever_the_controllers(controllers):
    scenarios, _ = study_scenarios(Rough(), quick=True, controllers=controllers)
    paper = [s for s in scenarios if "cycles" not in s]
    assert paper and all("controller" not in s for s in paper)


def test_the_real_servos_sensing_walks_are_labelled_apart_and_not_taken_for_the_plain_ones():
    base = {"cycles": 2, "controller": "reactive", "reactive_disable": "none", "rough_height": 0.1, "seed": 0}
    base |= {"status": "ok", "fell": False, "progress": 1.0, "lateral_deviation_m": 0.0, "heading_change_deg": 0.0}
    base |= {"sum_rms_power_w": 1.0, "cost_of_transport": 1.0, "commanded_distance_m": 0.3, "terrain": "rough:0.1:0"}
    paper = {**base, "cycles": 1, "controller": "fixed", "servo": "coppeliasim", "sensing": "ideal", "sensor_delay": 0}
    plain = {**base, "servo": "coppeliasim", "sensing": "ideal", "sensor_delay": 0.0}
    sensings = (("ideal", 0.0), ("estimated", 0.02))
    real = [{**base, "servo": "mx106", "sensing": m, "sensor_delay": d} for m, d in sensings]
    findings = Rough().analyse([paper, plain, *real])
    assert findings["closed_loop"]["reactive"]["rough:0.1"]["runs"] == 1
    assert set(findings["sensing"]) == {
        "ideal, 0 ms, mx106 servos on rough:0.1",
        "estimated, 20 ms, mx106 servos on rough:0.1",
    }
