import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexgait.description import LEG_NAMES
from hexgait.errors import GaitError, UnreachableError
from hexgait.gait import (
    GAIT_NAMES,
    GaitGenerator,
    GaitParameters,
    custom_pattern,
    named_pattern,
    stability_margin,
)
from hexgait.gait.generator import transfer_duration
from hexgait.gait.trajectory import SupportMotion, TransferArc, eased_in


def _run(robot, cycles=2, **kwargs):
    gait = kwargs.pop("gait", "wave")
    return GaitGenerator(robot, GaitParameters(pattern=named_pattern(gait), **kwargs)).run(cycles)


@pytest.mark.parametrize("gait", GAIT_NAMES)
def test_each_legs_share_of_contact_samples_is_the_duty_factor(robot, gait):
    trajectory = _run(robot, gait=gait, cycles=3)
    np.testing.assert_allclose(trajectory.contact.mean(axis=0), named_pattern(gait).duty_factor, atol=1e-12)


def test_wave_lifts_exactly_one_leg_and_tripod_exactly_three(robot):
    assert set((~_run(robot, gait="wave").contact).sum(axis=1)) == {1}
    tripod = _run(robot, gait="tripod").contact
    assert set((~tripod).sum(axis=1)) == {3}
    first = [LEG_NAMES.index(n) for n in ("LF", "RM", "LR")]
    second = [LEG_NAMES.index(n) for n in ("RF", "LM", "RR")]
    for row in tripod:
        assert len(set(row[first])) == 1 and len(set(row[second])) == 1 and row[first[0]] != row[second[0]]


def test_eq14_relates_the_phase_durations(robot):
    for gait in GAIT_NAMES:
        p = GaitParameters(pattern=named_pattern(gait))
        support = p.support_ticks / p.rate
        assert support == pytest.approx(p.pattern.duty_factor * p.cycle_time)
        assert p.transfer_ticks / p.rate == pytest.approx(transfer_duration(support, p.pattern.duty_factor))
        assert (p.support_ticks + p.transfer_ticks) == p.ticks_per_cycle


@settings(max_examples=40, deadline=None)
@given(
    gait=st.sampled_from(GAIT_NAMES),
    vx=st.floats(-0.02, 0.02),
    vy=st.floats(-0.01, 0.01),
    yaw_rate=st.floats(-0.02, 0.02),
)
def test_feet_in_support_move_at_minus_v_and_turn_at_minus_omega(robot, gait, vx, vy, yaw_rate):
    trajectory = _run(robot, gait=gait, velocity=(vx, vy), yaw_rate=yaw_rate)
    rate = trajectory.parameters.rate
    angle = -yaw_rate / rate
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    before, after = trajectory.feet_body[:-1], trajectory.feet_body[1:]
    # A support sample is followed by Eq. 15 (the step into a lift-off tick included).
    stepped = trajectory.contact[:-1]
    expected = (before[..., :2] - np.array([vx, vy]) / rate) @ rotation.T
    np.testing.assert_allclose(after[..., :2][stepped], expected[stepped], atol=1e-15)
    np.testing.assert_array_equal(after[..., 2][stepped], before[..., 2][stepped])


@pytest.mark.parametrize("gait", GAIT_NAMES)
def test_strokes_are_centred_on_home_and_repeat_every_cycle(robot, gait):
    trajectory = _run(robot, gait=gait, cycles=3, velocity=(0.012, -0.004))
    p = trajectory.parameters
    n = p.ticks_per_cycle
    # Once every leg has taken its first step, the path repeats with the cycle.
    np.testing.assert_allclose(trajectory.feet_body[2 * n :], trajectory.feet_body[n : 2 * n], atol=1e-12)
    # Mid-support: every foot on its home position.
    for leg in range(6):
        mid = p.liftoff_ticks[leg] + p.transfer_ticks + p.support_ticks // 2 + n
        np.testing.assert_allclose(trajectory.feet_body[mid, leg], trajectory.home[leg], atol=1e-12)
    np.testing.assert_array_equal(trajectory.feet_body[0], trajectory.home)  # from the standing stance
    np.testing.assert_allclose(np.hypot(*trajectory.home[:, :2].T), p.foot_radius)


def test_transfer_feet_are_in_the_air_and_reach_the_step_height(robot):
    trajectory = _run(robot, step_height=0.05)
    ground = -trajectory.parameters.body_height
    height = trajectory.feet_body[..., 2] - ground
    assert np.all(height[trajectory.contact] == 0.0)
    lifting = ~trajectory.contact
    assert np.all(height[lifting] >= 0.0)
    assert height.max() == pytest.approx(0.05)


def test_transfer_arc_is_an_ellipse_from_pep_to_aep():
    pep, aep = np.array([-0.02, 0.3, -0.06]), np.array([0.03, 0.3, -0.06])
    arc = TransferArc(pep, aep, 0.04)
    np.testing.assert_allclose(arc.at(0.0), pep, atol=1e-15)
    np.testing.assert_allclose(arc.at(1.0), aep, atol=1e-15)
    points = arc.at(np.linspace(0, 1, 51))
    centre, a, b = 0.5 * (pep + aep), 0.025, 0.04
    np.testing.assert_allclose(((points[:, 0] - centre[0]) / a) ** 2 + ((points[:, 2] - centre[2]) / b) ** 2, 1.0)


_POINTS = st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3).map(np.array)


@settings(max_examples=60, deadline=None)
@given(pep=_POINTS, aep=_POINTS, height=st.floats(0.0, 0.1), fraction=st.floats(0.0, 1.0), reach=st.floats(0.1, 1.0))
def test_a_landing_transfer_keeps_the_arcs_height_and_is_over_its_end_from_its_reach_on(
    pep, aep, height, fraction, reach
):
    arc = TransferArc(pep, aep, height)
    position = arc.landing(fraction, reach)
    assert position[2] == arc.at(fraction)[2]
    np.testing.assert_allclose(position[:2], arc.at(min(1.0, fraction / reach))[:2], atol=1e-15)
    if fraction >= reach:
        np.testing.assert_allclose(position[:2], aep[:2], atol=1e-12)
    np.testing.assert_array_equal(arc.landing(fraction, 1.0), arc.at(fraction))


@settings(max_examples=100, deadline=None)
@given(
    share=st.one_of(st.just(0.0), st.floats(1e-3, 0.9)),
    fractions=st.lists(st.floats(0.0, 1.0), min_size=2, max_size=20),
)
def test_an_eased_transfer_starts_from_rest_never_leads_the_uneased_one_and_ends_with_it(share, fractions):
    fractions = sorted(fractions)
    eased = [eased_in(f, share) for f in fractions]
    assert eased == sorted(eased)  # it never goes back
    assert all(0.0 <= e <= f + 1e-15 for e, f in zip(eased, fractions, strict=True))
    assert eased_in(0.0, share) == 0.0 and eased_in(1.0, share) == 1.0
    if share == 0.0:
        assert eased == fractions
        return
    start, pace = 1e-6 * share, 1.0 / (share * (2.0 - share))
    assert eased_in(start, share) / start == pytest.approx(pace * start)  # from rest: its pace grows from 0
    before, after = (eased_in(share + d, share) - eased_in(share, share) for d in (-1e-6 * share, 1e-6 * share))
    assert -before == pytest.approx(after, rel=1e-4)  # no jump of pace where it stops accelerating
    assert eased_in(share, share) < share  # behind the uneased transfer by then


@settings(max_examples=60, deadline=None)
@given(ticks=st.floats(-50, 50), vx=st.floats(-0.05, 0.05), w=st.floats(-0.5, 0.5))
def test_powers_of_the_support_step_compose(ticks, vx, w):
    motion = SupportMotion(np.array([vx, 0.01]), w, 20.0)
    point = np.array([0.3, -0.1, -0.06])
    np.testing.assert_allclose(
        motion.power(motion.power(point, ticks), 1.0), motion.power(point, ticks + 1.0), atol=1e-12
    )
    np.testing.assert_allclose(motion.power(motion.power(point, ticks), -ticks), point, atol=1e-12)


def test_stability_margin_geometry():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    assert stability_margin(np.array([0.5, 0.5]), square) == pytest.approx(0.5)
    assert stability_margin(np.array([0.9, 0.5]), square) == pytest.approx(0.1)
    assert stability_margin(np.array([1.5, 0.5]), square) == pytest.approx(-0.5)
    assert stability_margin(np.array([0.5, 1.0]), square[:2]) == pytest.approx(-1.0)  # two feet: no polygon
    assert stability_margin(np.array([0.0, 0.0]), np.empty((0, 2))) == -np.inf


def test_wave_is_statically_stable_and_a_far_forward_com_is_not(robot):
    assert _run(robot).stability_margin.min() > 0.05
    # A tripod with every leg's stroke far behind home leaves the CoM behind the support polygon's edge less
    # often than a wave gait would: its margin is smaller.
    assert _run(robot, gait="tripod").stability_margin.min() < _run(robot).stability_margin.min()


def test_custom_pattern_and_bad_gaits(robot):
    phases = dict(zip(LEG_NAMES, (0.0, 0.25, 0.5, 0.5, 0.75, 0.0), strict=True))
    trajectory = GaitGenerator(robot, GaitParameters(pattern=custom_pattern(phases, 0.75))).run(2)
    np.testing.assert_allclose(trajectory.contact.mean(axis=0), 0.75)
    with pytest.raises(GaitError, match=r"duty factor 1\.2: must be strictly between 0 and 1"):
        named_pattern("wave", 1.2)
    with pytest.raises(GaitError, match="gait 'gallop' does not exist; available gaits: wave"):
        named_pattern("gallop")
    with pytest.raises(GaitError, match="missing RR"):
        custom_pattern({k: v for k, v in phases.items() if k != "RR"}, 0.75)
    with pytest.raises(GaitError, match=r"cycle time 6.01 s × rate 20 Hz = 120.2 control ticks"):
        GaitParameters(cycle_time=6.01)
    with pytest.raises(GaitError, match="support phase must last a whole number"):
        GaitParameters(pattern=named_pattern("wave", 0.8137))


@settings(max_examples=15, deadline=None)
@given(gait=st.sampled_from(GAIT_NAMES), vx=st.floats(-0.02, 0.02), yaw_rate=st.floats(-0.02, 0.02))
def test_the_ticks_solved_at_once_are_those_stepped_one_by_one(robot, gait, vx, yaw_rate):
    generator = GaitGenerator(robot, GaitParameters(pattern=named_pattern(gait), velocity=(vx, 0.0), yaw_rate=yaw_rate))
    ticks = generator.parameters.ticks_per_cycle + 7
    contact, feet, q = generator.ticks(ticks)
    samples = [generator.step() for _ in range(ticks)]  # ticks() leaves the generator reset
    assert np.array_equal(contact, [s.contact for s in samples])
    assert np.array_equal(feet, [s.feet_body for s in samples])
    assert np.array_equal(q, [s.q for s in samples])  # bit for bit: the same IK, batched


def test_an_unreachable_tick_solved_at_once_names_its_own_time(robot):
    generator = GaitGenerator(robot, GaitParameters(velocity=(0.05, 0.0)))  # a stroke too long for the reach
    with pytest.raises(UnreachableError, match=r"at t = [1-9]\d*\.\d{3} s") as batched:  # not the first tick
        generator.ticks(generator.parameters.ticks_per_cycle)
    with pytest.raises(UnreachableError) as stepped:
        for _ in range(generator.parameters.ticks_per_cycle):
            generator.step()
    assert str(batched.value) == str(stepped.value)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=3, max_size=6, unique=True),
    st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
)
def test_the_margin_is_the_distance_to_the_support_polygon_signed_by_inside(feet, com):
    from hypothesis import assume
    from scipy.spatial import ConvexHull, QhullError

    points, point = np.array(feet), np.array(com)
    try:
        hull = ConvexHull(points)
    except QhullError:
        assume(False)  # feet on one line: no polygon (the geometry test covers two feet)
    assume(hull.volume > 1e-6)
    corners = points[hull.vertices]
    edges = np.roll(corners, -1, axis=0) - corners
    along = np.clip(np.einsum("ij,ij->i", point - corners, edges) / np.einsum("ij,ij->i", edges, edges), 0, 1)
    distance = np.linalg.norm(point - corners - along[:, None] * edges, axis=1).min()
    inside = np.all(hull.equations[:, :2] @ point + hull.equations[:, 2] <= 0)
    assert stability_margin(point, points) == pytest.approx(distance if inside else -distance, abs=1e-12)
