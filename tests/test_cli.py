"""End-to-end tests of the command line: real processes for the contract, in-process calls for the rest."""

import argparse
import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexgait.cli import build_parser, main
from hexgait.cli.arguments import protect_negative_numbers
from hexgait.description import LEG_NAMES, default_robot_path


def hexgait(*args):
    return subprocess.run([sys.executable, "-m", "hexgait", *args], capture_output=True, text=True, timeout=120)


def run_json(capsys, *args):
    assert main(list(args)) == 0
    return json.loads(capsys.readouterr().out)


def assert_user_error(result, *fragments):
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in lines[0]


def test_robot_json_lists_every_leg_in_si_units():
    result = hexgait("robot", "--json")
    assert result.returncode == 0
    robot = json.loads(result.stdout)
    assert [leg["name"] for leg in robot["legs"]] == list(LEG_NAMES)
    leg = robot["legs"][0]
    assert set(leg) >= {"name", "mount", "coxa", "femur", "tibia", "tarsus", "joint_limits"}
    assert set(leg["mount"]) == {"x", "y", "z", "yaw"}
    assert leg["mount"]["yaw"] == pytest.approx(np.pi / 4)
    assert len(leg["joint_limits"]) == 4 and all(low < high < 4 for low, high in leg["joint_limits"])
    assert robot["mass"] > 1.0


def test_ik_then_fk_returns_to_the_point_with_negative_coordinates():
    forms = [
        ["ik", "0.22,-0.03,-0.1", "--leg", "RM", "--json"],
        ["ik", "--leg", "RM", "--json", "--", "0.22,-0.03,-0.1"],
    ]
    outputs = []
    for args in forms:
        result = hexgait(*args)
        assert result.returncode == 0, result.stderr
        outputs.append(json.loads(result.stdout))
    assert outputs[0] == outputs[1]
    (solution,) = outputs[0]
    assert solution["point"] == [0.22, -0.03, -0.1]
    q = ",".join(repr(v) for v in solution["q"])
    back = hexgait("fk", q, "--leg", "RM", "--json")
    assert back.returncode == 0, back.stderr
    np.testing.assert_allclose(json.loads(back.stdout)["point"], [0.22, -0.03, -0.1], atol=1e-12)


def test_ik_in_the_body_frame_and_both_solutions(capsys):
    home = [0.0, -0.35, -0.0625]  # RM's home foot position at the paper's stance
    knee_up = run_json(capsys, "ik", ",".join(map(str, home)), "--leg", "RM", "--frame", "body", "--json")
    knee_down = run_json(
        capsys,
        "ik",
        *[",".join(map(str, home))],
        "--leg",
        "RM",
        "--frame",
        "body",
        "--solution",
        "2",
        "--json",
    )
    assert knee_up[0]["q"][2] > 0 > knee_down[0]["q"][2]
    for solution in (knee_up, knee_down):
        q = ",".join(repr(v) for v in solution[0]["q"])
        point = run_json(capsys, "fk", q, "--leg", "RM", "--frame", "body", "--json")["point"]
        np.testing.assert_allclose(point, home, atol=1e-12)


def test_gait_json_has_the_documented_shape(capsys):
    document = run_json(
        capsys, "gait", "--gait", "tripod", "--speed", "0.02", "--lateral-speed", "-0.005", "--cycles", "2", "--json"
    )
    assert document["rate_hz"] == 20.0
    assert document["legs"] == list(LEG_NAMES)
    samples = document["samples"]
    assert len(samples) == 2 * 120
    assert {len(s["contact"]) for s in samples} == {6}
    assert np.shape(samples[0]["feet_body"]) == (6, 3) and np.shape(samples[0]["q"]) == (6, 4)
    assert np.diff([s["t"] for s in samples]) == pytest.approx(0.05)
    assert document["stability_margin_min"] > 0


def test_gait_plot_is_written(tmp_path):
    path = tmp_path / "gait.png"
    result = hexgait("gait", "--gait", "ripple", "--plot", str(path))
    assert result.returncode == 0, result.stderr
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "ripple" in result.stdout


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["gait", "--gait", "gallop"], ["invalid choice: 'gallop'", "wave"]),
        (["gait", "--speed", "fast"], ["--speed = 'fast': not a number"]),
        (["gait", "--speed", "0.02,0.01"], ["--speed = '0.02,0.01': not a number"]),
        (["gait", "--cycle-time", "6.01"], ["cycle time 6.01 s", "whole number"]),
        (["gait", "--body-height", "0.5"], ["out of reach", "at t = 0.000 s"]),
        (["gait", "--liftoff-phase", "LF=0"], ["custom gait (liftoff_phase) needs a duty factor"]),
        (["ik", "1,0,0"], ["leg LF", "out of reach", "reach"]),
        (["ik", "0.2,0"], ["need 3 comma-separated numbers"]),
        (["ik", "0.2,0,-0.1", "--leg", "XX"], ["invalid choice: 'XX'"]),
        (["fk", "3,0,0,0"], ["coxa q1 = 3.0000 rad is outside its limits"]),
        (["robot", "--robot", "/nonexistent.toml"], ["does not exist"]),
    ],
)
def test_user_errors_are_one_line_with_exit_status_2(args, fragments):
    assert_user_error(hexgait(*args), *fragments)


def test_bad_robot_file_names_the_key(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(default_robot_path().read_text().replace("[body]", "[body]\nshape = 'round'"))
    assert_user_error(hexgait("gait", "--robot", str(path)), "body: unknown key 'shape'", "known keys: mass")


# --- negative numbers are values, options stay options ---------------------------------------------------------------

_MAGNITUDES = st.one_of(
    st.integers(0, 10**9).map(str),
    st.floats(1e-300, 1e300).flatmap(lambda x: st.sampled_from([repr(x), f"{x:e}", f"{x:E}", f"{x:g}", f"{x:.4f}"])),
    st.sampled_from(["inf", "Infinity", "nan", "NaN", ".5", "5.", "1e-2", "1E+3"]),
)
_SIGNED = st.tuples(st.sampled_from(["", "-", "+"]), _MAGNITUDES).map("".join)
_NEGATIVE_TOKENS = st.one_of(
    _MAGNITUDES.map(lambda m: f"-{m}"),  # -1, -1e-2, -inf, -nan
    st.tuples(_MAGNITUDES, st.lists(_SIGNED, min_size=1, max_size=3)).map(lambda t: ",".join([f"-{t[0]}", *t[1]])),
    st.tuples(_MAGNITUDES, _SIGNED).map(lambda t: f"-{t[0]}:{t[1]}"),  # a range, e.g. --ids -1:5
    st.tuples(_MAGNITUDES, _SIGNED, st.integers(1, 9)).map(lambda t: f"-{t[0]}:{t[1]}:{t[2]}"),
)


def _option_strings(parser: argparse.ArgumentParser) -> set[str]:
    """Every option of the command line, its commands' and their actions' included."""
    found = set()
    for action in parser._actions:
        found |= set(action.option_strings)
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                found |= _option_strings(sub)
    return found


@given(_NEGATIVE_TOKENS)
@settings(max_examples=300, deadline=None)
def test_a_negative_number_list_or_range_is_a_value_not_an_option(token):
    args = build_parser().parse_args(["gait", "--speed", token, "--json"])
    assert args.speed == token and args.json
    args = build_parser().parse_args(["hw", "scan", "--port", "p", "--ids", token])
    assert args.ids == token
    assert build_parser().parse_args(["ik", token, "--leg", "RM"]).points == [token]


def test_every_real_option_is_still_an_option():
    options = _option_strings(build_parser())
    assert {"--speed", "--ids", "--json", "--help", "-h", "--phase-offsets"} <= options
    assert protect_negative_numbers(sorted(options)) == sorted(options)
    for option in sorted(options):
        assert protect_negative_numbers([f"{option}=-1"]) == [f"{option}=-1"]


def test_a_valid_negative_speed_in_exponent_form_walks_the_gait(capsys):
    assert main(["gait", "--speed", "-1e-2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["samples"]


def test_an_old_option_name_says_its_new_one():
    assert_user_error(hexgait("gait", "--phase-offsets", "LF=0"), "--phase-offsets is now called --liftoff-phase")
