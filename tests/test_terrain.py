import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexgait.physics.model import add_ground
from hexgait.terrain import TerrainError, parse_terrain


def _ground_height(terrain, x, y):
    """Where MuJoCo's ground really is, by casting a ray down onto it."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    add_ground(spec, terrain)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    geomid = np.array([-1], dtype=np.int32)
    heights = []
    for px, py in zip(np.atleast_1d(x), np.atleast_1d(y), strict=True):
        distance = mujoco.mj_ray(model, data, np.array([px, py, 5.0]), np.array([0, 0, -1.0]), None, 1, -1, geomid)
        heights.append(5.0 - distance)
    return np.array(heights)


def test_rough_terrain_is_uniform_in_zero_to_max_and_seeded():
    a, b, c = parse_terrain("rough:0.05:3"), parse_terrain("rough:0.05:3"), parse_terrain("rough:0.05:4")
    assert a.heights.min() >= 0.0 and a.heights.max() <= 0.05
    assert a.heights.mean() == pytest.approx(0.025, abs=0.002)
    np.testing.assert_array_equal(a.heights, b.heights)
    assert not np.array_equal(a.heights, c.heights)


def test_heightfield_altitudes_are_where_mujoco_puts_the_ground():
    terrain = parse_terrain("rough:0.08:1", grid_spacing=0.1)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-1.5, 1.5, 20), rng.uniform(-1.5, 1.5, 20)
    # Grid points are exact in both; between them MuJoCo's triangles and bilinear interpolation differ a little.
    gx, gy = np.round(x / 0.1) * 0.1, np.round(y / 0.1) * 0.1
    np.testing.assert_allclose(_ground_height(terrain, gx, gy), terrain.height_at(gx, gy), atol=1e-6)


def test_csv_heightmap_first_row_is_the_far_side(tmp_path):
    path = tmp_path / "step.csv"
    rows = np.zeros((5, 5))
    rows[0, :] = 0.1  # the first row of the file: the +y edge, as in a picture
    np.savetxt(path, rows, delimiter=",")
    terrain = parse_terrain(f"heightmap:{path}", grid_spacing=0.25)
    assert _ground_height(terrain, [0.0], [0.5])[0] == pytest.approx(0.1, abs=1e-6)
    assert _ground_height(terrain, [0.0], [-0.5])[0] == pytest.approx(0.0, abs=1e-6)


def test_png_heightmap_is_scaled_by_its_white_altitude(tmp_path):
    from matplotlib import image

    path = tmp_path / "hill.png"
    pixels = np.zeros((4, 4))
    pixels[1:3, 1:3] = 1.0
    image.imsave(path, pixels, cmap="gray", vmin=0, vmax=1)
    terrain = parse_terrain(f"heightmap:{path}:0.2", grid_spacing=0.1)
    assert terrain.heights.max() == pytest.approx(0.2)
    assert terrain.heights.min() == pytest.approx(0.0)


def test_slope_rises_along_x():
    terrain = parse_terrain("slope:30")
    heights = _ground_height(terrain, [-1.0, 0.0, 2.0], [0.3, 0.0, -1.0])
    np.testing.assert_allclose(heights, np.array([-1.0, 0.0, 2.0]) * math.tan(math.radians(30)), atol=1e-9)
    np.testing.assert_allclose(terrain.normal, [-0.5, 0.0, math.sqrt(3) / 2])


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("lava", "is not valid; use flat | slope:DEG | rough:MAX_M[:SEED]"),
        ("slope:95", "must be in [0, 90)"),
        ("slope:steep", "slope angle 'steep' is not a number"),
        ("rough:-0.1", "maximum altitude -0.1 m must be in (0, 1]"),
        ("rough:0.05:x", "seed 'x' must be a whole number"),
        ("heightmap:/nonexistent.csv", "does not exist"),
    ],
)
def test_bad_terrains_are_refused(text, fragment):
    with pytest.raises(TerrainError, match=None) as error:
        parse_terrain(text)
    assert fragment in str(error.value)


def _neighbour_step(heights):
    """The largest altitude difference between neighbouring grid points."""
    return max(np.abs(np.diff(heights, axis=0)).max(), np.abs(np.diff(heights, axis=1)).max())


@given(amplitude=st.floats(0.01, 1.0), correlation=st.floats(0.2, 1.0), seed=st.integers(0, 2**32))
@settings(max_examples=30, deadline=None)
def test_rocks_span_zero_to_the_amplitude_and_are_smooth(amplitude, correlation, seed):
    rocks = parse_terrain(f"rocks:{amplitude}:{correlation}:{seed}")
    assert rocks.heights.shape == (81, 81) and rocks.half_extent == (2.0, 2.0)
    assert rocks.heights.min() == 0.0 and rocks.heights.max() == pytest.approx(amplitude, rel=1e-12)
    # Neighbours 50 mm apart differ by about amplitude × spacing / correlation (at most 1.3× that over 300 fields).
    assert _neighbour_step(rocks.heights) < 2.0 * amplitude * 0.05 / correlation
    assert _neighbour_step(parse_terrain(f"rough:{amplitude}:{seed}").heights) > 0.8 * amplitude  # unlike rough


def test_the_rocks_correlation_falls_to_1_over_e_at_the_correlation_length():
    lag = 4  # grid points: 0.2 m at 0.05 m
    correlations = []
    for seed in range(10):
        field = parse_terrain(f"rocks:0.1:0.2:{seed}").heights
        field = field - field.mean()
        correlations.append(np.mean(field * np.roll(field, lag, axis=1)) / np.mean(field**2))
    assert np.mean(correlations) == pytest.approx(math.exp(-1), abs=0.05)


def test_rocks_are_seeded_and_follow_the_grid_spacing():
    a, b, c = (parse_terrain(f"rocks:0.15:0.3:{s}") for s in (3, 3, 4))
    np.testing.assert_array_equal(a.heights, b.heights)
    assert not np.array_equal(a.heights, c.heights)
    np.testing.assert_array_equal(parse_terrain("rocks:0.15:0.3").heights, parse_terrain("rocks:0.15:0.3:0").heights)
    fine = parse_terrain("rocks:0.15:0.3", grid_spacing=0.025)
    assert fine.heights.shape == (161, 161) and fine.half_extent == (2.0, 2.0)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("rocks:0.1", "rocks takes rocks:AMPLITUDE_M:CORRELATION_M[:SEED]"),
        ("rocks:0:0.3", "amplitude 0.0 m must be in (0, 1]"),
        ("rocks:0.1:0.02", "correlation length 0.02 m must be in [0.05, 1] m, from the grid spacing"),
        ("rocks:0.1:2", "correlation length 2.0 m must be in [0.05, 1] m"),
        ("rocks:0.1:0.3:-1", "seed '-1' must be a whole number >= 0"),
    ],
)
def test_bad_strings_of_the_new_kinds_are_refused_in_one_line(text, fragment):
    with pytest.raises(TerrainError) as error:
        parse_terrain(text)
    message = str(error.value)
    assert message.startswith(f"terrain {text!r}: ") and fragment in message and "\n" not in message


def test_the_correlation_length_is_checked_against_the_grid_spacing_given():
    with pytest.raises(TerrainError, match=r"correlation length 0.2 m must be in \[0.25, 1\] m"):
        parse_terrain("rocks:0.1:0.2", grid_spacing=0.25)
