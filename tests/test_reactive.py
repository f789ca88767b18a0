"""The reactive controller on scripted situations, without physics: each observation is what perfect servos and a
scripted ground would report after the command before (a foot is loaded when its target is at or below the ground
under it)."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexgait.controllers.base import Observation
from hexgait.controllers.contact import ContactDetector
from hexgait.controllers.fixed import FixedGait
from hexgait.controllers.posture import (
    body_moved,
    fit_plane,
    plane_angles,
    plane_distance,
    plane_tilt,
    roll_pitch,
    tilt,
)
from hexgait.controllers.reactive import SEARCH, SUPPORT, TRANSFER, ReactiveGait, ReactiveParameters
from hexgait.controllers.reflexes import PIECES, disabled_text, parse_disabled
from hexgait.controllers.registry import make_controller
from hexgait.errors import HexgaitError
from hexgait.gait import GaitParameters, named_pattern, stability_margin
from hexgait.kinematics import body_to_leg, forward_kinematics, inverse_kinematics, leg_to_body
from hexgait.kinematics.frames import body_vectors_to_leg
from hexgait.kinematics.statics import GRAVITY, gravity_in_legs, gravity_torques, point_jacobians

RR = 5  # the rear right leg: the wave gait's first transfer, from tick 0 to 20
FEMUR = 1  # a leg's second joint
LOAD = 10.0  # N on a foot on the ground
ISOLATED = frozenset({"posture", "load_sharing"})  # scripted feet carry no torques: leave those two out
LEVEL = np.array([1.0, 0.0, 0.0, 0.0])  # the IMU's orientation of a level body


def drive(controller, ticks, ground, watch=None, loads=LOAD, orientation=LEVEL):
    """Step ``controller`` for ``ticks`` ticks on a scripted ground; ``ground(leg, foot)`` is the ground's height
    under a foot target (body frame, m); ``watch(controller)`` is called after each step; a foot on the ground
    carries ``loads`` N (one value, or one per leg); the IMU reads ``orientation`` (w, x, y, z). Returns the
    commands."""
    command = controller.stance()
    q = command.q
    feet = command.feet_body
    loads = np.broadcast_to(loads, (6,))
    commands = []
    for tick in range(ticks):
        force = np.array([loads[leg] if feet[leg, 2] <= ground(leg, feet[leg]) + 1e-9 else 0.0 for leg in range(6)])
        zeros = np.zeros((6, 4))
        observation = Observation(tick, tick / controller.rate, q, zeros, zeros, force, orientation)
        command = controller.step(observation)
        commands.append(command)
        q, feet = command.q, command.feet_body
        if watch is not None:
            watch(controller)
    return commands


def phases_and_modes():
    """Lists of each tick's phases and leg modes, and the ``watch`` for :func:`drive` that fills them."""
    phases, modes = [], []

    def watch(c):
        phases.append(c.phase.copy())
        modes.append(list(c.mode))

    return phases, modes, watch


def flat(height):
    return lambda leg, foot: -height


def flat_but(legs, ground, height):
    """The flat ground ``height`` below the body, but at ``ground`` (body frame, m) under the feet of ``legs``."""
    return lambda leg, foot: ground if leg in legs else -height


def test_with_every_piece_off_it_walks_the_fixed_gait(robot):
    for gait in (GaitParameters(), GaitParameters(pattern=named_pattern("tripod"), velocity=(0.02, 0.005))):
        plan = FixedGait(robot, gait).plan(240)
        commands = drive(ReactiveGait(robot, gait, frozenset(PIECES)), 240, flat(gait.body_height))
        np.testing.assert_allclose([c.q for c in commands], plan.q, atol=1e-12)
        np.testing.assert_array_equal([c.contact for c in commands], plan.contact)


def test_on_the_flat_no_reflex_fires_and_the_targets_are_the_fixed_gaits(robot):
    gait = GaitParameters()
    controller = ReactiveGait(robot, gait, ISOLATED)
    commands = drive(controller, 240, flat(gait.body_height))
    np.testing.assert_allclose([c.q for c in commands], FixedGait(robot, gait).plan(240).q, atol=1e-12)
    assert not any(controller.events().values())


@pytest.mark.parametrize("rough", [False, True])
def test_on_rough_ground_a_transfer_foot_is_over_its_touch_down_point_before_it_comes_down(robot, rough):
    gait, p = GaitParameters(), ReactiveParameters()
    ticks = gait.transfer_ticks + 1  # RR's transfer, lift-off to touch-down
    controller = ReactiveGait(robot, gait, frozenset({"load_sharing"}))
    controller.roughness = p.rough if rough else 0.0  # as the touch-downs would have measured it
    commands = drive(controller, ticks, flat(gait.body_height))
    feet = np.array([c.feet_body[RR] for c in commands])
    fixed = FixedGait(robot, gait).plan(ticks).feet_body[:, RR]
    if not rough:  # the paper's arc
        np.testing.assert_allclose(feet, fixed, atol=1e-12)
        return
    swinging = ~np.array([c.contact[RR] for c in commands])  # it aims below the ground and meets it early
    over = (np.arange(ticks) >= p.reach_share * gait.transfer_ticks) & swinging
    assert np.count_nonzero(over) >= 3
    np.testing.assert_allclose(feet[over, :2] - fixed[-1, :2], 0.0, atol=1e-12)  # over the touch-down point
    assert np.all(feet[1:-1, 0] > fixed[1:-1, 0])  # ahead of the paper's arc on the way
    assert np.all(np.diff(feet[over, 2]) < 0.0)  # coming down


def test_a_foot_that_meets_a_block_early_joins_the_support_there(robot):
    gait = GaitParameters()
    block = -gait.body_height + 0.02  # 20 mm above the ground, under RR's touch-down
    controller = ReactiveGait(robot, gait, ISOLATED)
    commands = drive(controller, 30, flat_but({RR}, block, gait.body_height))
    assert controller.events()["early_touchdown"] == 1
    landed = next(k for k, c in enumerate(commands) if c.contact[RR])
    assert landed < gait.transfer_ticks - 2  # before its arc ended
    stance = np.array([c.feet_body[RR] for c in commands[landed + 1 : gait.transfer_ticks + 5]])
    assert np.all(stance[:, 2] == stance[0, 2]) and stance[0, 2] > -gait.body_height + 0.01  # not down to the ground
    np.testing.assert_allclose(np.diff(stance[:, 0]), -gait.velocity[0] / gait.rate, atol=1e-12)  # Eq. 15 from there


def test_a_foot_that_finds_a_hole_searches_down_while_the_others_hold_their_lift_off(robot):
    gait = GaitParameters()
    p = ReactiveParameters()
    bottom = -gait.body_height - 0.08  # an 80 mm hole under RR's touch-down
    controller = ReactiveGait(robot, gait, ISOLATED)
    phases, modes, watch = phases_and_modes()

    commands = drive(controller, 60, flat_but({RR}, bottom, gait.body_height), watch)
    assert controller.events()["searching"] == 1
    searching = [k for k, m in enumerate(modes) if m[RR] == SEARCH]
    lowering = np.diff([commands[k].feet_body[RR, 2] for k in searching[2:]])
    np.testing.assert_allclose(lowering, -p.search_speed / gait.rate, atol=1e-12)
    assert modes[-1][RR] == SUPPORT and commands[-1].feet_body[RR, 2] == pytest.approx(bottom - p.press, abs=0.005)
    held = [k for k in searching if np.array_equal(phases[k], phases[k - 1])]
    assert held, "no lift-off was held while the foot searched"
    rf = 3  # due to lift off at tick 39, while RR still searches
    assert all(modes[k][rf] == SUPPORT for k in searching)


def test_a_stance_foot_set_down_over_a_hole_searches_for_the_ground_before_the_walk_goes_on(robot):
    gait = GaitParameters()
    p = ReactiveParameters()
    lf, bottom = 0, -gait.body_height - 0.08  # LF stands 80 mm above the ground under it
    controller = ReactiveGait(robot, gait, ISOLATED)
    phases, modes, watch = phases_and_modes()

    commands = drive(controller, 40, flat_but({lf}, bottom, gait.body_height), watch)
    searching = [k for k, m in enumerate(modes) if m[lf] == SEARCH]
    assert searching[0] == 0 and searching == list(range(len(searching)))  # from the first tick until it meets it
    lowering = np.diff([commands[k].feet_body[lf, 2] for k in searching])
    np.testing.assert_allclose(lowering, -p.search_speed / gait.rate, atol=1e-12)  # no wait: it stood there
    lifted = [k for k in searching[1:] for leg in range(5) if modes[k][leg] == TRANSFER != modes[k - 1][leg]]
    assert not lifted and len(searching) > 20  # no lift-off meanwhile, although RM's is due at tick 19
    assert any(np.array_equal(phases[k], phases[k - 1]) for k in searching[1:])  # that one held
    assert modes[-1][lf] == SUPPORT and commands[-1].feet_body[lf, 2] == pytest.approx(bottom - p.press, abs=0.005)
    assert controller.roughness > p.start_roughness  # 80 mm below: rougher than the start value it replaces


def test_a_robot_set_down_with_a_foot_off_the_ground_rises_as_on_rough_ground(robot):
    gait = GaitParameters()
    p = ReactiveParameters()
    dip = flat_but({0}, -gait.body_height - 0.02, gait.body_height)  # LF 20 mm above the ground
    rises = {}
    for name, ground in (("even", flat(gait.body_height)), ("uneven", dip)):
        controller = ReactiveGait(robot, gait, frozenset({"load_sharing"}))
        stance = controller.feet.copy()
        drive(controller, 1, ground)
        rises[name] = controller.roughness, float(np.mean(stance[1:5, 2] - controller.feet[1:5, 2]))
    assert rises["even"][0] == 0.0 and rises["even"][1] == pytest.approx(0.0, abs=1e-12)  # the fixed gait's targets
    roughness, rise = rises["uneven"]
    assert roughness == pytest.approx(p.start_roughness, abs=1e-12)
    assert rise > 0.001  # the stance targets go down by millimetres: the body goes up


UNEVEN_LOADS = LOAD * np.array([2.5, 0.5, 0.5, 2.5, 0.5, 0.5])  # every foot touching, two carrying most


@pytest.mark.parametrize(
    ("case", "off", "loads"), [("foot off", {0}, LOAD), ("uneven loads", set(), UNEVEN_LOADS), ("even", set(), LOAD)]
)
def test_a_robot_set_down_on_uneven_ground_stands_up_before_its_first_lift_off(robot, case, off, loads):
    gait = GaitParameters()
    p = ReactiveParameters()
    ground = flat_but(off, -gait.body_height - 0.02, gait.body_height)  # LF 20 mm above the ground, or none
    controller = ReactiveGait(robot, gait, frozenset({"load_sharing"}))
    phases, modes, record = phases_and_modes()
    roughness = []
    watch = lambda c: (record(c), roughness.append(c.roughness))  # noqa: E731
    commands = drive(controller, 40, ground, watch, loads)
    if case == "even":
        assert modes[0][RR] == TRANSFER and controller.roughness == 0.0  # the fixed gait's first lift-off
        return
    lifted = next(k for k, m in enumerate(modes) if m[RR] == TRANSFER)
    assert lifted > 5 and all(m[RR] == SUPPORT for m in modes[:lifted])  # RR lifts off at tick 0 in the fixed gait
    assert all(np.array_equal(phase, phases[0]) for phase in phases[:lifted])  # the schedule held
    lr = 2  # on the ground all along: the body walked on meanwhile, as while a lift-off waits
    step = np.diff([c.feet_body[lr, 0] for c in commands[:lifted]])
    np.testing.assert_allclose(step, -gait.velocity[0] / gait.rate, atol=1e-4)
    seen = commands[lifted - 1].feet_body  # the targets the controller saw (perfect servos) when it let RR go
    height = plane_distance(fit_plane(seen))
    assert height == pytest.approx(gait.body_height + roughness[lifted - 1], abs=p.stand_tolerance)
    assert height > gait.body_height + 0.6 * p.start_roughness  # it rose before it walked
    assert not any(np.array_equal(phase, phases[0]) for phase in phases[lifted + 1 :])  # then it walks


@pytest.mark.parametrize("slope_deg", [30.0, 40.0, 45.0])
def test_on_a_slope_near_the_friction_limit_the_body_crouches_before_it_walks(robot, slope_deg):
    """Beyond ``steep`` the body's height goes down toward ``steep_height`` (reached at ``steepest``), the schedule
    held until it is there; on gentler slopes the walk is the fixed gait's from the first tick."""
    gait = GaitParameters()
    p = ReactiveParameters(uneven_share=100.0)  # scripted loads are even: the set-down's uneven-ground test aside
    pitch = math.radians(slope_deg)
    uphill = np.array([math.cos(pitch / 2.0), 0.0, -math.sin(pitch / 2.0), 0.0])  # the body parallel to the slope
    controller = ReactiveGait(robot, gait, frozenset({"load_sharing"}), p)
    phases, modes, watch = phases_and_modes()
    on_the_slope = lambda leg, foot: math.inf  # noqa: E731  every foot stays on the ground as the body moves
    commands = drive(controller, 60, on_the_slope, watch, orientation=uphill)
    steepness = min(1.0, max(0.0, (pitch - p.steep) / (p.steepest - p.steep)))
    if steepness == 0.0:
        assert modes[0][RR] == TRANSFER  # the fixed gait's first lift-off
        return
    wanted = gait.body_height - steepness * (gait.body_height - p.steep_height)
    lifted = next(k for k, m in enumerate(modes) if m[RR] == TRANSFER)
    assert lifted > 0 and all(np.array_equal(phase, phases[0]) for phase in phases[:lifted])  # it stood first
    height = plane_distance(fit_plane(commands[lifted - 1].feet_body))  # the body parallel to the slope
    assert height == pytest.approx(wanted, abs=p.stand_tolerance)
    support = np.array([m == SUPPORT for m in modes[-1]])
    held = plane_distance(fit_plane(commands[-1].feet_body[support]))  # six posture time constants on
    assert held == pytest.approx(wanted, abs=0.002)


@pytest.mark.parametrize(
    ("slope_deg", "disabled"), [(30.0, {"posture"}), (45.0, {"posture"}), (45.0, {"posture", "load_sharing"})]
)
def test_near_the_friction_limit_a_foot_leaves_the_ground_from_rest_and_lands_when_the_arc_does(
    robot, slope_deg, disabled
):
    """Beyond ``steep``, with load sharing on, a transfer's foot starts from rest over ``lift_ease`` of it, so that
    the stance takes its load over several ticks, and ends where and when the arc ends; on gentler slopes, or with
    load sharing off, the transfer is the arc's, to the bit."""
    gait = GaitParameters()
    pitch = math.radians(slope_deg)
    uphill = np.array([math.cos(pitch / 2.0), 0.0, -math.sin(pitch / 2.0), 0.0])  # the body parallel to the slope
    on_the_slope = lambda leg, foot: math.inf  # noqa: E731  every foot stays on the ground as the body moves

    def walk(lift_ease):
        parameters = ReactiveParameters(uneven_share=100.0, lift_ease=lift_ease)  # scripted loads are even
        controller = ReactiveGait(robot, gait, frozenset(disabled), parameters)
        modes, touchdowns = [], []

        def watch(c):
            modes.append(list(c.mode))
            touchdowns.append([None if t is None else t.arc.touchdown.copy() for t in c.transfers])

        return drive(controller, 60, on_the_slope, watch, orientation=uphill), modes, touchdowns

    (eased, modes, touchdowns), (plain, plain_modes, _) = walk(ReactiveParameters.lift_ease), walk(0.0)
    if slope_deg < math.degrees(ReactiveParameters.steep) or "load_sharing" in disabled:
        np.testing.assert_array_equal([c.q for c in eased], [c.q for c in plain])
        return
    # the first lift-off after the start (the transfers under way at the first tick started before it)
    lifted, leg = next(
        (k, leg) for k in range(1, 60) for leg in range(6) if modes[k][leg] == TRANSFER != modes[k - 1][leg]
    )
    landed = next(k for k in range(lifted, 60) if modes[k][leg] == SUPPORT)
    assert landed == next(k for k in range(lifted, 60) if plain_modes[k][leg] == SUPPORT)  # when the arc lands
    # the tick that lifts it off sends a support target, the next the lift-off point, and the one after the arc's
    first_eased, first_plain = (
        np.linalg.norm(c[lifted + 2].feet_body[leg] - c[lifted + 1].feet_body[leg]) for c in (eased, plain)
    )
    assert 0.0 < first_eased < 0.25 * first_plain  # from rest
    np.testing.assert_allclose(eased[landed + 1].feet_body[leg], touchdowns[landed - 1][leg], atol=1e-4)


def test_with_searching_off_a_stance_foot_over_a_hole_stays_where_it_was_set_down(robot):
    gait = GaitParameters()
    controller = ReactiveGait(robot, gait, ISOLATED | {"searching"})
    modes = []
    drive(controller, 5, flat_but({0}, -gait.body_height - 0.03, gait.body_height), lambda c: modes.append(c.mode[0]))
    assert modes == [SUPPORT] * 5


def test_a_swing_foot_that_hits_a_wall_lifts_higher_from_where_it_was_stopped_and_gets_over(robot):
    gait = GaitParameters()
    controller = ReactiveGait(robot, gait, ISOLATED)
    home, touchdown = controller.generator.home[RR], controller.generator.touchdown[RR]
    wall_x, wall_top = (home[0] + touchdown[0]) / 2.0, -gait.body_height + 0.035  # above the 25 mm apex

    def ground(leg, foot):
        near = leg == RR and wall_x - 0.005 <= foot[0] <= wall_x + 0.005
        return wall_top if near else -gait.body_height

    commands = drive(controller, 60, ground)
    assert controller.events()["elevator"] >= 1
    path = np.array([c.feet_body[RR] for c in commands[: 2 * gait.transfer_ticks]])
    over = (path[:, 0] >= wall_x - 0.005) & (path[:, 0] <= wall_x + 0.005)
    assert np.any(over & (path[:, 2] > wall_top)), "the foot never passed above the wall"
    assert controller.mode[RR] != TRANSFER and commands[-1].feet_body[RR, 2] == pytest.approx(-gait.body_height)
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)  # the arcs move the foot a few mm a tick
    assert steps.max() < 0.015, "the retry's target jumped away from where the foot was stopped"


def test_the_contact_that_fired_a_retry_is_not_taken_for_a_second_obstacle(robot):
    """The wall's contact is still sensed for two ticks after the foot has left it (a late, slow reading): one
    retry, one lift higher, gets over the wall, and the lingering contact fires no second retry."""
    gait = GaitParameters()
    controller = ReactiveGait(robot, gait, ISOLATED)
    home, touchdown = controller.generator.home[RR], controller.generator.touchdown[RR]
    wall_x, wall_top = (home[0] + touchdown[0]) / 2.0, -gait.body_height + 0.035
    lingering = [0]  # ticks for which RR's contact is still sensed

    def ground(leg, foot):
        if leg != RR:
            return -gait.body_height
        near = wall_x - 0.005 <= foot[0] <= wall_x + 0.005
        if near and foot[2] <= wall_top:
            lingering[0] = 2
        elif lingering[0] > 0:
            lingering[0] -= 1
            return np.inf
        return wall_top if near else -gait.body_height

    commands = drive(controller, 60, ground)
    assert controller.events()["elevator"] == 1
    apex = max(c.feet_body[RR, 2] for c in commands[: 2 * gait.transfer_ticks])
    assert wall_top < apex < wall_top + 2 * controller.parameters.elevator_lift  # one lift higher, not two


def _balancing_torques(controller, q, force_body):
    """The joint torques (6, 4) N·m of legs at ``q`` whose feet bear ``force_body`` (6, 3) N, body frame, and their
    own weight, the body level: what :func:`~hexgait.kinematics.statics.estimated_foot_forces` reads back."""
    geometry, masses = controller.geometry, controller.masses
    foot = point_jacobians(q, geometry)[:, 4]
    force_leg = body_vectors_to_leg(force_body, geometry)
    gravity = gravity_in_legs(None, geometry)
    return -(np.einsum("lij,li->lj", foot, force_leg) + gravity_torques(q, gravity, geometry, masses))


def _drive_in(controller, ticks, world):
    """Step ``controller`` for ``ticks`` ticks in a scripted world: ``world(leg, target)`` gives where a foot sent to
    ``target`` (body frame, m) is, the force (3,) N that holds it there (body frame) and whether its touch sensor
    reads :data:`LOAD`. The servos hold the foot there and the joint torques balance that force. Returns the
    commands."""
    geometry, solution = controller.geometry, controller.gait.solution
    command = controller.stance()
    commands = []
    for tick in range(ticks):
        q, force, touch = command.q.copy(), np.zeros((6, 3)), np.zeros(6)
        for leg in range(6):
            foot, force[leg], touched = world(leg, command.feet_body[leg])
            q[leg] = inverse_kinematics(body_to_leg(foot, geometry, np.array(leg)), geometry, leg, solution)
            touch[leg] = LOAD if touched else 0.0
        tau = _balancing_torques(controller, q, force)
        zeros = np.zeros((6, 4))
        observation = Observation(tick, tick / controller.rate, q, zeros, tau, touch, np.array([1.0, 0, 0, 0]))
        command = controller.step(observation)
        commands.append(command)
    return commands


def _riser(leg_on_it, edge, top, floor, push):
    """A world for :func:`_drive_in`: the flat floor, and for one leg a riser from ``edge`` (body x, m) on, ``top``
    high. A foot that comes at it from the floor is stopped by its face, which pushes the foot back by ``push`` on
    its side (the touch sensor reads nothing); one that has been above the top stands on it."""
    above = False

    def world(leg, target):
        nonlocal above
        if leg != leg_on_it:
            return target, np.zeros(3), target[2] <= floor
        above = above or target[2] >= top
        if target[0] < edge:
            return target, np.zeros(3), target[2] <= floor
        if above:
            return np.array([target[0], target[1], max(target[2], top)]), np.zeros(3), target[2] <= top
        return np.array([edge, target[1], target[2]]), push, False

    return world


@pytest.mark.parametrize(("push_share", "rough"), [(3.0, False), (1.5, False), (3.0, True)])
def test_a_swing_foot_pushed_back_by_a_risers_face_steps_onto_it_on_even_ground(robot, push_share, rough):
    """The riser's face meets the foot's side: the touch sensor reads nothing, the joint torques read the face
    pushing the foot back while it holds the foot. On even ground a push of three times the weight per leg fires one
    retry, however long the push lasts while the foot rises along the face, and the foot steps onto the riser. A push
    under the threshold (twice that weight) fires none; nor does one on rough ground, where it is left to the
    touch-down (the arcs there already clear the roughness and aim below the ground)."""
    gait = GaitParameters()
    controller = ReactiveGait(robot, gait, ISOLATED)
    controller.roughness = controller.parameters.rough if rough else 0.0
    home, touchdown = controller.generator.home[RR], controller.generator.touchdown[RR]
    edge, top = (home[0] + touchdown[0]) / 2.0, -gait.body_height + 0.04  # above the 25 mm apex
    push = np.array([-push_share * robot.mass * GRAVITY / 6.0, 0.0, 0.0])
    commands = _drive_in(controller, 2 * gait.transfer_ticks, _riser(RR, edge, top, -gait.body_height, push))
    if rough or push_share < controller.parameters.obstacle_share:
        assert controller.events()["elevator"] == 0
        return
    assert controller.events()["elevator"] == 1
    support = np.array([c.contact[RR] for c in commands])
    landed = int(np.argmax(support[1:])) + 1  # where the transfer that began at tick 0 ends
    foot = commands[landed].feet_body[RR]
    assert foot[0] > edge and foot[2] == pytest.approx(top, abs=2e-3)  # on the riser


def _held_femur(controller, start, ticks, torque, speed, offset=0.2):
    """Step ``controller`` on the flat floor (a foot is loaded where its target is at or below it), every joint at
    the target sent the tick before but RR's femur for ``ticks`` ticks from tick ``start``: ``offset`` rad off its
    target (held there by something), at ``torque`` N·m, turning at ``speed`` rad/s. Stops at the first tick whose step
    ends RR's transfer or retries it, or after the hold; returns that tick and the feet sensed then (6, 3)."""
    height = controller.gait.body_height
    command = controller.stance()
    for tick in range(start + ticks):
        q, omega, tau = command.q.copy(), np.zeros((6, 4)), np.zeros((6, 4))
        if tick >= start:
            q[RR, FEMUR] -= offset
            omega[RR, FEMUR], tau[RR, FEMUR] = speed, torque
        force = np.where(command.feet_body[:, 2] <= -height + 1e-9, LOAD, 0.0)
        observation = Observation(tick, tick / controller.rate, q, omega, tau, force, LEVEL)
        command = controller.step(observation)
        transfer = controller.transfers[RR]
        if transfer is None or transfer.retries:
            return tick, leg_to_body(forward_kinematics(q, controller.geometry), controller.geometry)
    return None, None


@pytest.mark.parametrize("rate", [20.0, 50.0])
@pytest.mark.parametrize(
    ("offset", "torque_share", "speed", "stalls"),
    [
        (0.2, 1.0, 0.0, True),
        (0.2, 1.0, 0.5, True),
        (0.2, 0.9, 0.0, False),
        (0.2, 1.0, 0.7, False),
        (0.08, 1.0, 0.0, False),
    ],
)
def test_a_transfer_whose_joint_stalls_for_the_stall_time_tries_again_from_where_its_foot_is(
    robot, rate, offset, torque_share, speed, stalls
):
    """A joint at its torque limit, off its target and still or creeping toward it (0.2 rad off at 0.5 rad/s:
    ``stall_closing`` 3/s asks for 0.6) is stalled: held so for ``stall_time`` (the same time at any rate), the
    transfer is retried from where its foot is sensed; a tick less, a joint turning at 0.7 rad/s, one under the
    torque share, or one within ``stall_error`` (0.1 rad) of its target, is not. The lag and push triggers are
    switched off: only the stall can fire."""
    gait = GaitParameters(rate=rate)
    parameters = replace(ReactiveParameters(), obstacle_lag=math.inf, obstacle_share=math.inf)
    start = gait.transfer_ticks // 4  # RR's transfer runs from tick 0
    needed = round(parameters.stall_time * rate)
    torque = torque_share * robot.servo.torque_limit
    for ticks in (needed - 1, needed):
        controller = ReactiveGait(robot, gait, ISOLATED, parameters)
        tick, sensed = _held_femur(controller, start, ticks, torque, speed, offset)
        if not stalls or ticks < needed:
            assert tick is None and not any(controller.events().values())
            continue
        assert (tick - start + 1) / rate == pytest.approx(parameters.stall_time)
        assert controller.events()["stalled"] == controller.events()["elevator"] == 1
        np.testing.assert_array_equal(controller.transfers[RR].arc.liftoff, sensed[RR])
        assert controller.mode[RR] == TRANSFER


def test_a_transfer_that_stalls_with_its_retries_spent_touches_down_where_its_foot_is(robot):
    gait = GaitParameters()
    p = replace(ReactiveParameters(), obstacle_lag=math.inf, obstacle_share=math.inf, elevator_retries=0)
    controller = ReactiveGait(robot, gait, ISOLATED, p)
    start, needed = gait.transfer_ticks // 4, round(p.stall_time * gait.rate)
    tick, sensed = _held_femur(controller, start, needed, robot.servo.torque_limit, 0.0)
    assert tick == start + needed - 1 and controller.events()["stalled"] == 1 and controller.events()["elevator"] == 0
    assert controller.mode[RR] == SUPPORT  # long before its transfer's end
    stood = controller.generator.support.step(sensed[RR] - [0.0, 0.0, p.press])  # and the stance moved on a tick
    np.testing.assert_allclose(controller.feet[RR], stood, atol=1e-15)


def test_a_lift_off_waits_while_the_support_left_would_not_hold_the_body(robot):
    gait = GaitParameters()
    controller = ReactiveGait(robot, gait, ISOLATED | {"searching"})
    rm, unloaded = 4, (1, 2)  # LM and LR carry nothing: without RM the body would stand on LF, RF and RR
    modes = []
    watch = lambda c: modes.append(list(c.mode))  # noqa: E731
    drive(controller, 70, flat_but(unloaded, -1.0, gait.body_height), watch)
    assert controller.events()["liftoff_delayed"] >= 1
    scheduled = 19  # the step after which RM is in transfer in the fixed gait
    assert modes[scheduled][rm] == SUPPORT and TRANSFER in [m[rm] for m in modes[scheduled:]]


def test_a_lift_off_waits_for_all_but_one_of_the_supporting_feet_loaded(robot):
    gait = GaitParameters()
    controller = ReactiveGait(robot, gait, ISOLATED | {"searching"})
    rm, unloaded = 4, (0, 2)  # LF and LR carry nothing: without RM, LM, RF and RR hold the body with a wide margin
    feet = controller.generator.home[[1, 3, 5], :2]
    assert stability_margin(np.zeros(2), feet) > 5 * ReactiveParameters().min_margin
    modes = []
    watch = lambda c: modes.append(list(c.mode))  # noqa: E731
    drive(controller, 70, flat_but(unloaded, -1.0, gait.body_height), watch)
    assert controller.min_loaded == 4 and controller.events()["liftoff_delayed"] >= 1
    assert modes[19][rm] == SUPPORT  # in transfer at this step in the fixed gait


def test_a_waiting_lift_off_holds_the_phases_but_the_stance_walks_on(robot):
    gait = GaitParameters()
    controller = ReactiveGait(robot, gait, ISOLATED | {"searching"}, ReactiveParameters(shift_speed=0.0))
    seen = []
    watch = lambda c: seen.append((c.phase.copy(), c.feet.copy(), c.delay, list(c.mode)))  # noqa: E731
    drive(controller, 40, flat_but({1, 2}, -1.0, gait.body_height), watch)
    waited = [k for k in range(1, len(seen)) if seen[k][2] > 0]
    assert len(waited) == round(ReactiveParameters().max_delay * gait.rate)  # then the lift-off goes ahead
    for k in waited:
        np.testing.assert_array_equal(seen[k][0], seen[k - 1][0])  # the schedule holds
        stance = [leg for leg in (0, 3, 4, 5) if seen[k][3][leg] == seen[k - 1][3][leg] == SUPPORT]
        assert len(stance) >= 3
        step = seen[k][1][stance] - seen[k - 1][1][stance]
        np.testing.assert_allclose(step[:, 0], -gait.velocity[0] / gait.rate, atol=1e-12)  # Eq. 15 goes on


def test_load_sharing_is_faster_on_rough_ground_than_on_even_ground(robot):
    gait = GaitParameters()
    rises = []
    for roughness in (0.0, ReactiveParameters().rough):  # what the first tick takes it for: a foot is off the ground
        parameters = ReactiveParameters(start_roughness=roughness)
        controller = ReactiveGait(robot, gait, frozenset(PIECES) - {"load_sharing"}, parameters)
        before = controller.feet.copy()
        q = controller.stance().q
        normal = np.array([20.0, 0.0, 10.0, 10.0, 10.0, 0.0])  # LF overloaded, LM idle, RR in transfer
        zeros = np.zeros((6, 4))
        controller.step(Observation(0, 0.0, q, zeros, zeros, normal, np.array([1.0, 0, 0, 0])))
        rises.append(controller.feet[1, 2] - before[1, 2] - (controller.feet[4, 2] - before[4, 2]))
    p = ReactiveParameters()
    assert rises[0] < 0.0 and rises[1] == pytest.approx(rises[0] * p.load_compliance / p.even_compliance, rel=1e-9)


def _stance_leads(robot, parameters, ticks):
    """How far a robot's stance targets lead its feet when its servos do not follow while posture keeps correcting:
    the joints hold its left feet 60 mm higher than its right, a ground tilted under the body and nearer to it,
    which posture keeps turning and raising the body to match. Returns the largest lead of the legs in support
    before and after each tick, in the body's x–y plane and along its z axis (m), and the workspace-limited count."""
    gait = GaitParameters(velocity=(0.0, 0.0))
    controller = ReactiveGait(robot, gait, frozenset({"searching", "load_sharing", "stability"}), parameters)
    feet = controller.stance().feet_body.copy()
    feet[feet[:, 1] > 0.0, 2] += 0.06
    q = controller.generator.joint_targets(feet, 0.0)
    zeros = np.zeros((6, 4))
    along, vertical = [], []
    for tick in range(ticks):
        before = np.array([m == SUPPORT for m in controller.mode])
        observation = Observation(tick, tick / gait.rate, q, zeros, zeros, np.full(6, LOAD), np.array([1.0, 0, 0, 0]))
        controller.step(observation)
        supporting = before & np.array([m == SUPPORT for m in controller.mode])
        lead = (controller.feet - feet)[supporting]
        along.append(np.linalg.norm(lead[:, :2], axis=1).max())
        vertical.append(np.abs(lead[:, 2]).max())
    return np.array(along), np.array(vertical), controller.events()["workspace_limited"]


def test_stance_targets_never_run_away_from_feet_that_cannot_follow_them(robot):
    p = ReactiveParameters()
    along, vertical, limited = _stance_leads(robot, p, 100)
    assert along.max() <= p.stance_lead + 1e-12 and vertical.max() <= p.stance_lead_z + 1e-12
    assert along[-1] == pytest.approx(p.stance_lead) and vertical[-1] == pytest.approx(p.stance_lead_z)
    free_along, free_vertical, free_limited = _stance_leads(
        robot, replace(p, stance_lead=10.0, stance_lead_z=10.0), 100
    )
    assert free_along.max() > 1.4 * p.stance_lead and free_vertical.max() > 2 * p.stance_lead_z  # what they hold back
    assert free_limited > 10 * max(limited, 1)  # run away, the targets leave the legs' reach


def _jump_after(tick, leg, forward):
    """A ``watch`` for :func:`drive` that moves ``leg``'s foot target ``forward`` m along x after step ``tick`` (a
    stance target jumps, as a re-planned one can)."""
    steps = iter(range(tick + 1))

    def watch(controller):
        if next(steps, None) == tick:
            controller.feet[leg, 0] += forward

    return watch


@pytest.mark.parametrize("rate", [20.0, 50.0])
def test_the_joint_targets_sent_move_no_faster_than_the_servos_can_follow(robot, rate):
    gait, jump_tick, leg = GaitParameters(rate=rate), 5, 0  # LF, in its support phase
    runs = {}
    for speed in (1.0, math.inf):
        controller = ReactiveGait(robot, gait, ISOLATED, replace(ReactiveParameters(), target_speed=speed))
        runs[speed] = drive(controller, 40, flat(gait.body_height), _jump_after(jump_tick, leg, 0.05))
    most = robot.servo.speed_limit / rate
    slowed, free = (np.array([c.q for c in runs[s]]) for s in (1.0, math.inf))
    steps = np.abs(np.diff([controller.stance().q, *slowed], axis=0)).max(axis=2)  # (ticks, legs)
    assert steps.max() <= most + 1e-12
    jump = np.abs(free[jump_tick + 1] - free[jump_tick]).max()
    assert jump > 1.5 * most  # a step the servo cannot follow in one tick
    assert steps[jump_tick + 1, leg] == pytest.approx(most)
    caught_up = next(k for k in range(jump_tick + 1, 40) if np.allclose(slowed[k], free[k], atol=1e-12, rtol=0))
    assert caught_up <= jump_tick + 1 + math.ceil(jump / most)
    np.testing.assert_allclose(slowed[caught_up:], free[caught_up:], atol=1e-12, rtol=0)  # then the same targets
    sent = leg_to_body(forward_kinematics(slowed[jump_tick + 1], controller.geometry), controller.geometry)
    np.testing.assert_allclose(runs[1.0][jump_tick + 1].feet_body, sent, atol=1e-12)  # the feet the joints put


def _feet_after_one_tick(controller, force_body):
    """The foot targets after one tick of ``controller`` standing, whose feet feel ``force_body`` (6, 3) N, body
    frame, through the joint torques that balance it (level body)."""
    q = controller.stance().q
    tau = _balancing_torques(controller, q, force_body)
    zeros = np.zeros((6, 4))
    controller.step(Observation(0, 0.0, q, zeros, tau, force_body[:, 2], np.array([1.0, 0, 0, 0])))
    return controller.feet.copy()


@pytest.mark.parametrize(("step", "rate"), [(5e-5, 20.0), (1.5e-4, 20.0), (5e-5, 50.0)])
def test_stance_feet_give_way_to_the_forces_they_press_into_each_other_and_only_to_those(robot, step, rate):
    """By as much each tick at any rate: the gain per tick is what the loop's one tick of delay keeps stable."""
    gait = GaitParameters(rate=rate)
    off = frozenset(PIECES) - {"load_sharing"}
    force = np.zeros((6, 3))
    force[:, 2] = 10.0
    force[:, 0] = 4.0  # every foot pushed forward as hard: a slope's share, which no foot gives way to
    squeeze = np.array([0.0, 3.0, 0.0])
    force[0] += squeeze  # the ground pushes LF and RF outward as hard: the legs press them against each other
    force[3] -= squeeze
    stiff = _feet_after_one_tick(ReactiveGait(robot, gait, off, ReactiveParameters(tangential_step=0.0)), force)
    parameters = ReactiveParameters(tangential_step=step)
    moved = _feet_after_one_tick(ReactiveGait(robot, gait, off, parameters), force) - stiff
    internal = np.zeros((6, 3))
    internal[0], internal[3] = squeeze, -squeeze  # RR, in transfer at tick 0, feels nothing and gives nothing
    np.testing.assert_allclose(moved, step * internal, atol=1e-12)


def test_a_tripod_stance_gives_way_to_its_internal_forces_and_leaves_its_normal_loads_alone(robot):
    """Three stance feet carry the only normal loads that balance the body, but they press against each other along
    the ground as six do."""
    gait = GaitParameters(pattern=named_pattern("tripod"))
    off = frozenset(PIECES) - {"load_sharing"}
    stance = np.array([m == SUPPORT for m in ReactiveGait(robot, gait, off).mode])
    first, second = np.flatnonzero(stance)[:2]
    force = np.zeros((6, 3))
    force[stance, 2] = [30.0, 10.0, 20.0]  # unequal: with four feet or more the admittance would even them out
    squeeze = np.array([2.0, 3.0, 0.0])
    force[first] += squeeze
    force[second] -= squeeze
    stiff = _feet_after_one_tick(ReactiveGait(robot, gait, off, ReactiveParameters(tangential_step=0.0)), force)
    moved = _feet_after_one_tick(ReactiveGait(robot, gait, off), force) - stiff
    internal = np.zeros((6, 3))
    internal[first], internal[second] = squeeze, -squeeze
    np.testing.assert_allclose(moved, ReactiveParameters().tangential_step * internal, atol=1e-12)
    without = _feet_after_one_tick(ReactiveGait(robot, gait, frozenset(PIECES)), force)  # Eq. 15 alone
    np.testing.assert_array_equal(stiff[stance], without[stance])


def test_the_reflex_counts_start_again_at_reset(robot):
    controller = ReactiveGait(robot, GaitParameters(), ISOLATED)
    drive(controller, 30, flat_but({RR}, -0.0525, 0.0625))
    assert controller.events()["early_touchdown"] == 1
    controller.reset()
    assert not any(controller.events().values())


def test_the_pieces_are_parsed_and_a_wrong_one_named():
    assert parse_disabled(" elevator,searching ") == {"elevator", "searching"}
    assert parse_disabled("none") == frozenset() == parse_disabled("")
    assert disabled_text(frozenset({"stability", "touchdown"})) == "touchdown,stability"
    with pytest.raises(HexgaitError, match=r"reactive piece 'elevate' does not exist; available: touchdown"):
        parse_disabled("elevate")


def test_the_fixed_gait_has_nothing_to_disable_and_the_rate_is_bounded(robot):
    with pytest.raises(HexgaitError, match="no reflexes to switch off"):
        make_controller("fixed", robot, GaitParameters(), frozenset({"elevator"}))
    with pytest.raises(HexgaitError, match=r"rate 200 Hz: the reactive controller runs at up to 100 Hz"):
        ReactiveGait(robot, GaitParameters(rate=200.0))


@given(st.lists(st.floats(0.0, 20.0), min_size=1, max_size=40))
def test_the_contact_changes_only_across_its_thresholds(forces):
    detector = ContactDetector(touchdown=3.0, liftoff=1.0)
    before = detector.contact.copy()
    for force in forces:
        made, broken = detector.update(np.full(6, force))
        assert np.all(made == (~before & (force >= 3.0)))
        assert np.all(broken == (before & (force <= 1.0)))
        if 1.0 < force < 3.0:
            assert np.array_equal(detector.contact, before)  # held in between
        before = detector.contact.copy()


angles = st.floats(-0.6, 0.6)


@given(angles, angles)
def test_roll_and_pitch_are_read_back_from_the_tilt(roll, pitch):
    assert roll_pitch(tilt(roll, pitch)) == pytest.approx((roll, pitch), abs=1e-12)


@given(angles, angles, st.floats(0.03, 0.3))
@settings(max_examples=50)
def test_a_plane_through_points_of_a_tilted_ground_gives_its_tilt_and_distance(roll, pitch, height):
    rotation = tilt(roll, pitch)
    local = np.array([[0.3, 0.1, -height], [-0.2, 0.25, -height], [0.05, -0.3, -height], [-0.3, -0.2, -height]])
    plane = fit_plane(local @ rotation.T)
    assert plane_angles(plane) == pytest.approx((roll, pitch), abs=1e-9)
    assert plane_distance(plane) == pytest.approx(height, abs=1e-9)
    assert plane_tilt(plane) == pytest.approx(math.acos(rotation[2, 2]), abs=1e-7)  # its normal from the vertical


@given(angles, angles, st.floats(-0.05, 0.05))
@settings(max_examples=50)
def test_moving_the_body_keeps_the_feet_where_they_are(roll, pitch, rise):
    feet = np.array([[0.3, 0.1, -0.06], [-0.2, 0.25, -0.07], [0.05, -0.3, -0.05]])
    moved = body_moved(feet, rise, roll, pitch)
    # The body, risen along its z then turned: where the moved targets are in the old body frame.
    back = moved @ tilt(roll, pitch).T + np.array([0.0, 0.0, rise])
    np.testing.assert_allclose(back, feet, atol=1e-12)
