"""The examples a newcomer runs first: each runs and prints what it says."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).parents[1] / "examples"


@pytest.mark.parametrize(
    ("script", "expected"),
    [
        ("walk.py", "warm-up 1: Σ RMS power"),
        ("sweep.py", "6 walks run"),
        ("custom_controller.py", "LevelledGait: body pitch"),
    ],
)
def test_an_example_runs(tmp_path, script, expected):
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / script)], capture_output=True, text=True, timeout=300, cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    assert expected in result.stdout


def test_the_custom_controller_example_is_short():
    assert len((EXAMPLES / "custom_controller.py").read_text().splitlines()) < 60
