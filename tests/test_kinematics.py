import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from hexgait.errors import HexgaitError, JointLimitError, UnreachableError
from hexgait.kinematics import (
    KNEE_DOWN,
    KNEE_UP,
    body_to_leg,
    body_vectors_to_leg,
    forward_kinematics,
    inverse_kinematics,
    leg_to_body,
    leg_transforms,
    leg_vectors_to_body,
)

LEGS = st.integers(0, 5)
MARGIN = 0.05  # rad away from the straight-knee singularity and the limits


@st.composite
def reachable(draw, geometry, solution):
    """A leg and joint angles within its limits, tarsus vertical, knee bent the way `solution` bends it."""
    leg = draw(LEGS)
    limits = geometry.limits[leg]
    q1 = draw(st.floats(limits[0, 0] + MARGIN, limits[0, 1] - MARGIN))
    q2 = draw(st.floats(limits[1, 0] + MARGIN, limits[1, 1] - MARGIN))
    bend = draw(st.floats(MARGIN, min(np.pi, limits[2, 1]) - MARGIN))
    q3 = bend if solution == KNEE_UP else -bend
    q4 = (np.pi / 2 - q2 - q3 + np.pi) % (2 * np.pi) - np.pi
    assume(limits[3, 0] + MARGIN < q4 < limits[3, 1] - MARGIN)
    q = np.array([q1, q2, q3, q4])
    # The workspace is in front of the coxa axis: a foot behind it is the same point as one in front with q1
    # turned by π, which is another solution, not a failure.
    x, y, _ = forward_kinematics(q, geometry, leg)
    assume(x * np.cos(q1) + y * np.sin(q1) > 0.02)
    return leg, q


def _fk_ik_roundtrip(geometry, data, solution, frame):
    leg, q = data.draw(reachable(geometry, solution))
    point = forward_kinematics(q, geometry, leg)
    target = leg_to_body(point, geometry, leg) if frame == "body" else point
    in_leg = body_to_leg(target, geometry, leg) if frame == "body" else target
    solved = inverse_kinematics(in_leg, geometry, leg, solution=solution)
    reached = forward_kinematics(solved, geometry, leg)
    if frame == "body":
        reached = leg_to_body(reached, geometry, leg)
    np.testing.assert_allclose(reached, target, atol=1e-9, rtol=0)
    np.testing.assert_allclose(solved, q, atol=1e-7)  # the unique solution of that branch
    pitch_of_tarsus = solved[1] + solved[2] + solved[3]
    assert np.isclose(np.cos(pitch_of_tarsus), 0.0, atol=1e-12) and np.sin(pitch_of_tarsus) > 0  # vertical


@pytest.mark.parametrize("solution", [KNEE_UP, KNEE_DOWN])
@pytest.mark.parametrize("frame", ["leg", "body"])
@settings(max_examples=300, deadline=None)
@given(data=st.data())
def test_fk_of_ik_is_the_target(geometry, solution, frame, data):
    _fk_ik_roundtrip(geometry, data, solution, frame)


@settings(max_examples=200, deadline=None)
@given(leg=LEGS, x=st.floats(0.1, 0.3), y=st.floats(-0.1, 0.1), z=st.floats(-0.25, -0.06))
def test_matches_the_papers_equations_where_they_apply(geometry, leg, x, y, z):
    """Eqs. 2-13 with arctan(L1/Z) hold while the ankle is below the femur axis."""
    coxa, femur, tibia, tarsus = geometry.lengths[leg]
    l1 = np.hypot(x, y) - coxa
    depth = -(z + tarsus)  # the paper's Z: ankle below the femur axis, positive
    assume(depth > 1e-3)  # above it, arctan(L1/Z) jumps by π: the case atan2 exists for
    l2 = np.hypot(l1, depth)
    assume(abs(femur - tibia) < l2 < femur + tibia)
    alpha1 = np.arctan(l1 / depth)  # Eq. 5
    alpha2 = np.arccos((tibia**2 - l2**2 - femur**2) / (-2 * l2 * femur))  # Eq. 7
    beta = np.arccos((l2**2 - femur**2 - tibia**2) / (-2 * femur * tibia))  # Eq. 9
    paper = [np.arctan2(y, x), np.pi / 2 - (alpha1 + alpha2), np.pi - beta]
    paper.append(np.pi / 2 - paper[1] - paper[2])
    q = inverse_kinematics(np.array([x, y, z]), geometry, leg, check_limits=False)
    np.testing.assert_allclose(q, paper, atol=1e-9)


def test_ankle_above_the_femur_axis_is_solved(geometry):
    # Body height 25 mm: the foot 55 mm below the coxa axis puts the ankle 25 mm above it.
    point = np.array([0.22, 0.0, -0.055])
    q = inverse_kinematics(point, geometry, 0)
    assert q[1] < 0  # femur raised above the horizontal
    np.testing.assert_allclose(forward_kinematics(q, geometry, 0), point, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(leg=LEGS, direction=st.floats(-1.0, 1.0), height=st.floats(-0.3, 0.3), extra=st.floats(1e-6, 1.0))
def test_points_beyond_reach_raise_naming_the_leg(geometry, leg, direction, height, extra):
    coxa, femur, tibia, tarsus = geometry.lengths[leg]
    reach = femur + tibia + extra
    ankle = np.array([coxa + reach * np.cos(direction), 0.0, reach * np.sin(direction)])
    foot = ankle - [0.0, 0.0, tarsus]
    with pytest.raises(UnreachableError, match=rf"leg {geometry.names[leg]}: .* out of reach"):
        inverse_kinematics(foot, geometry, leg)


def test_joint_limit_violation_raises_naming_joint_and_limits(geometry):
    behind = np.array([-0.2, 0.05, -0.1])  # needs q1 near 166°, beyond the coxa's ±70°
    with pytest.raises(JointLimitError, match=r"leg LM: .* needs coxa q1 = .* outside its limits"):
        inverse_kinematics(behind, geometry, "LM")
    q = inverse_kinematics(behind, geometry, "LM", check_limits=False)
    assert np.all(np.isfinite(q))


def test_batch_equals_point_by_point(geometry):
    rng = np.random.default_rng(0)
    points = np.column_stack([rng.uniform(0.18, 0.26, 50), rng.uniform(-0.05, 0.05, 50), rng.uniform(-0.2, -0.08, 50)])
    legs = rng.integers(0, 6, 50)
    batch = inverse_kinematics(points, geometry, legs)
    one_by_one = np.array([inverse_kinematics(p, geometry, int(k)) for p, k in zip(points, legs, strict=True)])
    np.testing.assert_array_equal(batch, one_by_one)


@settings(max_examples=100, deadline=None)
@given(leg=LEGS, p=st.tuples(*[st.floats(-1, 1)] * 3))
def test_eq1_transform_matrix_and_its_inverse(geometry, leg, p):
    p = np.array(p)
    transform = leg_transforms(geometry, leg)
    np.testing.assert_allclose(transform @ np.append(p, 1.0), np.append(leg_to_body(p, geometry, leg), 1.0), atol=1e-15)
    np.testing.assert_allclose(body_to_leg(leg_to_body(p, geometry, leg), geometry, leg), p, atol=1e-15)


@settings(max_examples=100, deadline=None)
@given(v=st.lists(st.tuples(*[st.floats(-10, 10)] * 3), min_size=6, max_size=6))
def test_vectors_turn_with_eq1s_rotation_and_back(geometry, v):
    """A vector (a force) turns as the difference of two points does: Eq. 1's rotation, not its translation."""
    v = np.array(v)
    legs = np.arange(6)
    turned = leg_to_body(v, geometry, legs) - leg_to_body(np.zeros((6, 3)), geometry, legs)
    np.testing.assert_allclose(leg_vectors_to_body(v, geometry), turned, atol=1e-12)
    np.testing.assert_allclose(body_vectors_to_leg(leg_vectors_to_body(v, geometry), geometry), v, atol=1e-12)


def test_unknown_leg_names_the_valid_ones(geometry):
    with pytest.raises(HexgaitError, match=r"leg 'XX' does not exist; available legs: LF, LM, LR, RF, RM, RR"):
        inverse_kinematics(np.array([0.2, 0, -0.1]), geometry, "XX")
