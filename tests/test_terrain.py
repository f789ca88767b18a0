import math

import mujoco
import numpy as np
import pytest
from hypothesis import assume, given, settings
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


@given(max_height=st.floats(0.01, 1.0), size=st.floats(0.05, 1.0), seed=st.integers(0, 2**32))
@settings(max_examples=30, deadline=None)
def test_blocks_tile_a_square_of_flat_tops_with_steps_at_their_edges(max_height, size, seed):
    terrain = parse_terrain(f"blocks:{max_height}:{size}:{seed}")
    boxes = terrain.boxes
    lower, upper = boxes[:, 0], boxes[:, 1]
    count = round(math.sqrt(len(boxes)))
    assert count**2 == len(boxes) and count * size >= 4.0 - 1e-9 and (count - 1) * size < 4.0
    np.testing.assert_allclose(upper[:, :2] - lower[:, :2], size)
    assert np.all(lower[:, 2] == 0.0) and np.all((upper[:, 2] >= 0.0) & (upper[:, 2] <= max_height))
    assert terrain.half_extent == pytest.approx((count * size / 2, count * size / 2))
    assert upper[:, :2].sum() + lower[:, :2].sum() == pytest.approx(0.0, abs=1e-9)  # centred on the origin
    rng = np.random.default_rng(seed % 1000)
    some = rng.choice(len(boxes), min(len(boxes), 100), replace=False)
    # Flat tops: anywhere on a block, its own height.
    inside = lower[some, None, :2] + rng.uniform(0.01, 0.99, (len(some), 4, 2)) * size
    np.testing.assert_array_equal(terrain.height_at(inside[..., 0], inside[..., 1]), upper[some, None, 2].repeat(4, 1))
    # Vertical edges: a hair either side of the edge between two blocks side by side along x, their two heights.
    grid = boxes.reshape(count, count, 2, 3)  # (rows along y, columns along x)
    pairs = rng.integers(0, [count, count - 1], (100, 2))
    left, right = grid[pairs[:, 0], pairs[:, 1]], grid[pairs[:, 0], pairs[:, 1] + 1]
    edge_x, mid_y = left[..., 1, 0], (left[..., 0, 1] + left[..., 1, 1]) / 2
    np.testing.assert_array_equal(terrain.height_at(edge_x - 1e-9, mid_y), left[..., 1, 2])
    np.testing.assert_array_equal(terrain.height_at(edge_x + 1e-9, mid_y), right[..., 1, 2])
    np.testing.assert_array_equal(terrain.height_at(edge_x, mid_y), np.maximum(left[..., 1, 2], right[..., 1, 2]))


def test_blocks_are_seeded():
    a, b, c = (parse_terrain(f"blocks:0.05:0.2:{s}") for s in (3, 3, 4))
    np.testing.assert_array_equal(a.boxes, b.boxes)
    assert not np.array_equal(a.boxes, c.boxes)
    assert a.boxes.shape == (400, 2, 3)
    assert parse_terrain("blocks:0.05:0.2:3", grid_spacing=0.1).boxes.tobytes() == a.boxes.tobytes()  # exact boxes


@given(height=st.floats(0.005, 1.0), distance=st.floats(0.05, 1.5), x=st.floats(-2.0, 2.0), y=st.floats(-2.0, 2.0))
@settings(max_examples=50, deadline=None)
def test_a_curb_is_one_step_up_at_its_distance(height, distance, x, y):
    curb = parse_terrain(f"curb:{height}:{distance}")
    assert curb.height_at(x, y) == (height if x >= distance else 0.0)
    assert curb.half_extent == (2.0, 2.0)


def test_a_curb_defaults_to_0_4_m_ahead_of_the_start():
    curb = parse_terrain("curb:0.1")
    np.testing.assert_array_equal(curb.height_at([-1.0, 0.0, 0.3999, 0.4, 0.4001, 1.9], 0.0), [0, 0, 0, 0.1, 0.1, 0.1])


@given(rise=st.floats(0.005, 1.0), tread=st.floats(0.05, 1.0), distance=st.floats(0.05, 1.5), x=st.floats(-2.0, 2.0))
@settings(max_examples=50, deadline=None)
def test_stairs_rise_a_step_every_tread_from_their_distance(rise, tread, distance, x):
    assume(tread <= 2.0 - distance)
    stairs = parse_terrain(f"stairs:{rise}:{tread}:{distance}")
    steps = len(stairs.boxes)
    assert stairs.boxes[-1, 1, 0] == 2.0 and stairs.half_extent == (2.0, 2.0)  # the last step runs to the far edge
    assert steps >= 1 and tread * steps <= 2.0 - distance + 1e-9
    step = min(math.floor((x - distance) / tread + 1e-9), steps - 1)
    expected = 0.0 if x < distance else (step + 1) * rise
    assert stairs.height_at(x, 0.3) == pytest.approx(expected, rel=1e-9)


def test_stairs_have_vertical_edges_at_each_tread():
    stairs = parse_terrain("stairs:0.06:0.25")
    edges = 0.4 + 0.25 * np.arange(6)
    np.testing.assert_allclose(stairs.height_at(edges - 1e-6, 0.0), 0.06 * np.arange(6))
    np.testing.assert_allclose(stairs.height_at(edges + 1e-6, 0.0), 0.06 * np.arange(1, 7))
    assert stairs.height_at(1.99, 0.0) == pytest.approx(0.36)  # the sixth step, 0.35 m deep, to the far edge


@pytest.mark.parametrize("text", ["blocks:0.08:0.15:2", "curb:0.1:0.5", "stairs:0.06:0.2"])
def test_boxes_are_where_mujoco_puts_the_ground(text):
    terrain = parse_terrain(text)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-1.9, 1.9, 40), rng.uniform(-1.9, 1.9, 40)
    edges = terrain.boxes[:, :, :2].reshape(-1, 2)
    gap = np.minimum(np.abs(x[:, None] - edges[:, 0]).min(axis=1), np.abs(y[:, None] - edges[:, 1]).min(axis=1))
    x, y = x[gap > 1e-3], y[gap > 1e-3]  # not on a box's edge, where the ray may meet either side
    assert len(x) > 20
    np.testing.assert_allclose(_ground_height(terrain, x, y), terrain.height_at(x, y), atol=1e-9)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("rocks:0.1", "rocks takes rocks:AMPLITUDE_M:CORRELATION_M[:SEED]"),
        ("rocks:0:0.3", "amplitude 0.0 m must be in (0, 1]"),
        ("rocks:0.1:0.02", "correlation length 0.02 m must be in [0.05, 1] m, from the grid spacing"),
        ("rocks:0.1:2", "correlation length 2.0 m must be in [0.05, 1] m"),
        ("rocks:0.1:0.3:-1", "seed '-1' must be a whole number >= 0"),
        ("blocks:0.05", "blocks takes blocks:MAX_M:SIZE_M[:SEED]"),
        ("blocks:1.5:0.2", "maximum height 1.5 m must be in (0, 1]"),
        ("blocks:0.05:0.01", "block size 0.01 m must be in [0.05, 1] m"),
        ("blocks:0.05:wide", "block size 'wide' is not a number"),
        ("curb", "curb takes curb:HEIGHT_M[:DISTANCE_M]"),
        ("curb:-0.1", "curb height -0.1 m must be in (0, 1]"),
        ("curb:nan", "curb height must be finite"),
        ("curb:0.1:0", "edge distance 0.0 m must be in (0, 1.5] m"),
        ("curb:0.1:3", "edge distance 3.0 m must be in (0, 1.5] m"),
        ("stairs:0.06", "stairs takes stairs:RISE_M:TREAD_M[:DISTANCE_M]"),
        ("stairs:0:0.25", "rise 0.0 m must be in (0, 1]"),
        ("stairs:0.06:0.01", "tread 0.01 m must be in [0.05, 1] m"),
        ("stairs:0.06:0.8:1.4", "tread 0.8 m is deeper than the 0.6 m of patch beyond the first edge, 1.4 m ahead"),
        ("stairs:0.06:0.25:0.4:1", "stairs takes"),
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
