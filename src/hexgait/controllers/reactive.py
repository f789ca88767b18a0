"""``reactive`` — the fixed gait with feedback: contact, attitude and leg loads sensed every control tick.

The paper's gait runs blind, which is why it "works well on a flat floor but not so much on rough terrains". This
controller keeps the same schedule (each leg's lift-off phase, Eq. 14's durations, Eq. 15's support motion, the
elliptic transfer arc) and reacts, after the field's reactive walkers (OpenSHC, AMOS II, Walknet), with pieces that
can each be switched off (:data:`~hexgait.controllers.reflexes.PIECES`):

- ``touchdown``: a transfer ends where the foot meets the ground (a contact made in its second half), early;
- ``searching``: a foot that reaches its touch-down point without ground keeps lowering, down to a depth limit
  (or as far as the leg reaches); meanwhile no other leg lifts off. At the first tick, so does every stance foot
  that does not feel the ground (the robot was set down with it over a hole);
- ``elevator``: a foot that hits something in the first half of its transfer (a contact, or lagging behind its
  target) or, on even ground, that the joint torques say is pushed back along it (a riser: the foot's touch sensor
  does not see a contact on its side) tries again from where it was stopped, on a higher arc; so does a transfer
  whose joint stalls (held at its torque limit, off its target and turning too slowly to reach it soon, for
  ``stall_time``) at any point of it, and one that stalls once its retries are spent touches down where its foot
  is;
- ``posture``: the body is held at its height above the plane fitted through the stance feet, raised by the
  ground's roughness (how far the last touch-downs were from the ground expected there; until they have measured
  it, a start value where the robot was set down on uneven ground) or lowered on even ground steep enough to near
  the friction limit (the robot stands down before it walks there), and parallel to that plane; transfer
  arcs clear the roughness too, aim that far below the expected ground and, on rough ground, are over their
  touch-down point before they end, coming straight down (at 20 Hz a foot that meets the ground early is otherwise
  dragged along it for the tick before its contact is sensed);
- ``load_sharing``: an admittance on the stance feet drives each foot's load toward its share of the least-squares
  distribution that balances the body (no idle foot beside an overloaded one), a foot whose tangential-to-normal
  force ratio nears slipping taking more (forces estimated from the joint torques); it is three times faster on
  rough ground than on even ground, where the stance targets already fit the ground. Along the ground, each foot
  gives way to the tangential force it bears beyond its share, which stiff servos on an over-constrained stance
  press into the ground, by a step per tick (the loop's one tick of delay bounds its gain per tick, whatever the
  rate). Near the friction limit (even ground tilted beyond ``steep``), a foot leaves the ground from rest, easing
  into its transfer, so that the stance feet take its load over several ticks (a foot that leaves at the arc's
  pace hands its load over within a tick, and the stance feet, at the friction cone's edge, slide);
- ``stability``: a lift-off waits, the body shifting toward the rest of the support polygon, while the static
  margin without that leg would be below a minimum, or fewer feet than all but one of the schedule's supporting
  legs would be left loaded.

While one leg searches, the schedule holds: no leg lifts off, the stance feet stand still, the transfers under way
go on. While a lift-off waits, the phases hold but the body walks on: the stance feet keep Eq. 15's motion, so that
the wait costs no travel. Posture and load sharing move the stance targets by increments; none leads the foot
sensed under it by more than ``stance_lead`` (``stance_lead_z`` along z), so that what the servos cannot follow does
not pile up. Whatever the pieces ask, the joint targets sent move no faster than the servos' speed limit
(``target_speed``): with the paper's servo law, which has no anti-windup, a jump the servo cannot follow (an
elevator retry, a touch-down re-planned) winds up its integral and the joint swings about its target. It uses
only an :class:`~hexgait.controllers.base.Observation` — joint angles and torques, the IMU, the feet's normal
forces, or, without foot sensors, their estimate from the torques (:mod:`hexgait.kinematics.statics`) — so that it
can run on the robot's servo bus too. With every piece switched off it walks the fixed gait's targets (as long as
they move within the servos' speed limit).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from hexgait.controllers.base import Command, Controller, Observation
from hexgait.controllers.contact import ContactDetector
from hexgait.controllers.posture import (
    body_moved,
    fit_plane,
    heading_free,
    plane_angles,
    plane_distance,
    plane_height,
    plane_tilt,
    roll_pitch,
)
from hexgait.controllers.reflexes import EVENTS
from hexgait.description import RobotDescription
from hexgait.errors import HexgaitError, JointLimitError, UnreachableError
from hexgait.gait import GaitGenerator, GaitParameters, stability_margin
from hexgait.gait.trajectory import TransferArc, eased_in
from hexgait.kinematics import (
    body_to_leg,
    center_of_mass,
    forward_kinematics,
    inverse_kinematics,
    leg_to_body,
    leg_vectors_to_body,
)
from hexgait.kinematics.rotation import quaternion_matrix
from hexgait.kinematics.statics import GRAVITY, estimated_foot_forces, gravity_in_legs

MAX_RATE = 100.0  # Hz: the fastest control rate the reactive controller runs at

SUPPORT, TRANSFER, SEARCH = "support", "transfer", "search"
_CLEAR = 0.15  # share of a transfer's time after which its foot is off the ground: contacts then are obstacles


@dataclass(frozen=True)
class ReactiveParameters:
    """The reactive controller's thresholds and gains (SI units).

    =====================  ======  =======  ========================================================================
    parameter              unit    default  meaning
    =====================  ======  =======  ========================================================================
    touchdown_share        —       0.25     normal force that makes a contact, as a share of weight / 6
    liftoff_share          —       0.10     normal force that breaks it, likewise
    press                  m       0.001    how far below where it met the ground a foot joins the support
    touch_tolerance        m       0.005    a foot that meets the ground this near its target stays on its target
    search_speed           m/s     0.08     how fast a searching foot goes down
    search_depth           m       0.10     how far below its planned touch-down a foot searches
    elevator_lift          m       0.03     how much higher each retry of the elevator reflex goes
    elevator_retries       —       3        retries of one transfer
    obstacle_lag           m       0.03     a transfer foot this far behind its target has hit something
    obstacle_share         —       2.0      on even ground (roughness under ``rough``), a transfer foot off the
                                            ground pushed back along its transfer by this share of weight / 6
                                            (estimated from the joint torques) has hit something
    stall_share            —       0.95     a joint whose torque is at least this share of the servo's torque
                                            limit, ...
    stall_error            rad     0.1      ... farther than this from the target sent to it ...
    stall_closing          1/s     3.0      ... and turning slower than this many times that distance a second (a
                                            joint held by an obstacle creeps toward its target; a free one that
                                            far off slews at the servo's speed limit) is stalled
    stall_time             s       0.2      a transfer with a joint stalled this long has hit something (the
                                            paper's servo law, which has no anti-windup, winds up the stalled
                                            joint's integral, and the joint swings when the foot breaks free)
    posture_time           s       0.5      time constant of the body's height and attitude correction
    roughness_footholds    —       6        touch-downs the roughness is estimated over
    start_roughness        m       0.05     the roughness taken where the robot was set down on uneven ground,
                                            until touch-downs replace it
    uneven_share           —       0.5      set down with every foot touching, loads whose RMS difference from
                                            the balanced shares exceeds this share of weight / 6 stand on uneven
                                            ground (0.04 at most on the floor and slopes, 0.3 on a flat height
                                            map, 0.6–3.6 on the rough grids)
    stand_tolerance        m       0.01     a robot set down on uneven ground stands up, the schedule held, until
                                            its body is this near its height above the stance feet's plane
    max_stand              s       2.0      the longest it stands up
    raise_gain             —       1.0      the body is raised by this many times the roughness
    max_raise              m       0.10     the most the body is raised above its height on rough ground
    min_margin             m       0.01     the static margin a lift-off must leave
    shift_speed            m/s     0.02     how fast the body shifts while a lift-off waits
    max_delay              s       0.5      the longest a lift-off waits
    load_compliance        m/N·s   1e-3     how fast a stance foot moves per newton off its share of the load, on
                                            ground at least ``rough`` rough
    even_compliance        m/N·s   3e-4     the same on even ground (roughness 0), linear in between
    rough                  m       0.01     the roughness from which the full ``load_compliance`` and
                                            ``reach_share`` apply
    load_deadband          —       0.5      a foot's load within this share of weight / 6 of its share is left alone
    load_ratio             —       0.25     tangential-to-normal ratio above which a foot takes more load
    tangential_step        m/N     5e-5     how far a stance foot moves along the ground, each tick, per newton of
                                            the tangential force it bears beyond its share (the feet pushing
                                            against each other): a gain per tick, the fastest give-way its one
                                            tick's delay leaves stable at any rate (10⁻³ m/N·s at 20 Hz)
    reach_share            —       0.7      the share of a transfer after which its foot, with posture on, is over
                                            its touch-down point and comes straight down, on ground at least
                                            ``rough`` rough (on even ground the whole transfer, linear in between)
    stance_lead            m       0.05     the farthest a stance foot's target, with posture or load sharing on,
                                            leads the foot sensed there in the body's x–y plane (what the servos
                                            cannot follow is not accumulated)
    stance_lead_z          m       0.10     the same along the body's z axis (a riser's height)
    target_speed           —       1.0      the joint targets sent move by at most this share of the servo's speed
                                            limit over a tick: a target that outruns the servo winds up the
                                            integral of the paper's servo law, and the joint swings about it
    steep                  rad     38°      the tilt of even ground beyond which the body is lowered (the robot
                                            stands down before it walks, as on uneven ground)
    steepest               rad     42°      the tilt from which it is lowered all the way to ``steep_height``
    steep_height           m       0.04     the body's height there (the gait's, if lower): near the friction limit
                                            a lower centre of mass loads the uphill and downhill feet more evenly
    lift_ease              —       0.2      with load sharing on, the share of a transfer (in [0, 1)) over which its
                                            foot starts from rest, on even ground tilted ``steepest`` or more (none
                                            at ``steep`` or less, linear in between): its progress along the arc
                                            uniformly accelerated, then at a constant pace, it arrives when the
                                            transfer ends
    =====================  ======  =======  ========================================================================
    """

    touchdown_share: float = 0.25
    liftoff_share: float = 0.10
    press: float = 0.001
    touch_tolerance: float = 0.005
    search_speed: float = 0.08
    search_depth: float = 0.10
    elevator_lift: float = 0.03
    elevator_retries: int = 3
    obstacle_lag: float = 0.03
    obstacle_share: float = 2.0
    stall_share: float = 0.95
    stall_error: float = 0.1
    stall_closing: float = 3.0
    stall_time: float = 0.2
    posture_time: float = 0.5
    roughness_footholds: int = 6
    start_roughness: float = 0.05
    uneven_share: float = 0.5
    stand_tolerance: float = 0.01
    max_stand: float = 2.0
    raise_gain: float = 1.0
    max_raise: float = 0.1
    min_margin: float = 0.01
    shift_speed: float = 0.02
    max_delay: float = 0.5
    load_compliance: float = 1e-3
    even_compliance: float = 3e-4
    rough: float = 0.01
    load_deadband: float = 0.5
    load_ratio: float = 0.25
    tangential_step: float = 5e-5
    reach_share: float = 0.7
    stance_lead: float = 0.05
    stance_lead_z: float = 0.1
    target_speed: float = 1.0
    steep: float = math.radians(38.0)
    steepest: float = math.radians(42.0)
    steep_height: float = 0.04
    lift_ease: float = 0.2


@dataclass
class _Transfer:
    """A transfer under way: its arc, the ticks since it began and the ticks it lasts, its horizontal direction from
    lift-off to touch-down (body frame; kept through the elevator's retries, whose arcs may start next to the
    touch-down point), the retries of the elevator reflex, whether the foot has left the ground yet, the ticks a
    joint of its leg has been stalled for in a row, and the share of it over which its foot starts from rest
    (:func:`~hexgait.gait.trajectory.eased_in`)."""

    arc: TransferArc
    elapsed: int
    duration: int
    direction: np.ndarray
    retries: int = 0
    lifted: bool = False
    stalled: int = 0
    ease: float = 0.0

    @classmethod
    def begin(cls, arc: TransferArc, duration: int, ease: float = 0.0) -> _Transfer:
        """A transfer along ``arc`` that lasts ``duration`` ticks, its foot starting from rest over ``ease`` of it."""
        return cls(arc, 0, duration, arc.touchdown[:2] - arc.liftoff[:2], ease=ease)


@dataclass(frozen=True, eq=False)
class _Senses:
    """One tick's observation, in the controller's terms. ``tilt`` turns body-frame vectors into the horizontal
    frame (z up, x the body's heading); feet (6, 3) m and forces (6, 3) N are in that frame; normal (6,) N;
    ``stalled`` (6,) whether a joint of each leg is stalled."""

    tilt: np.ndarray
    feet: np.ndarray
    feet_body: np.ndarray
    force: np.ndarray
    normal: np.ndarray
    made: np.ndarray
    broken: np.ndarray
    com: np.ndarray
    stalled: np.ndarray


class ReactiveGait(Controller):
    """The fixed gait's schedule, with the reflexes of the module docstring; ``disabled`` names pieces switched
    off (:data:`~hexgait.controllers.reflexes.PIECES`)."""

    name = "reactive"

    def __init__(
        self,
        robot: RobotDescription,
        gait: GaitParameters,
        disabled: frozenset[str] = frozenset(),
        parameters: ReactiveParameters | None = None,
    ) -> None:
        self.check(gait, disabled)
        self.gait, self.disabled = gait, frozenset(disabled)
        self.parameters = parameters or ReactiveParameters()
        self.generator = GaitGenerator(robot, gait)  # Eq. 15, the home and touch-down points, the IK
        self.geometry, self.masses = self.generator.geometry, self.generator.masses
        leg_weight = robot.mass * GRAVITY / 6.0
        p = self.parameters
        self.detector = ContactDetector(p.touchdown_share * leg_weight, p.liftoff_share * leg_weight)
        self.deadband = p.load_deadband * leg_weight
        self.obstacle_force = p.obstacle_share * leg_weight
        self.uneven_load = p.uneven_share * leg_weight
        # the feet a lift-off must leave loaded: all but one of the schedule's supporting legs, three at least
        self.min_loaded = max(3, round(6 * gait.pattern.duty_factor) - 1)
        self.max_target_step = p.target_speed * robot.servo.speed_limit / gait.rate  # rad a tick
        self.stall_torque = p.stall_share * robot.servo.torque_limit
        self.stall_ticks = max(1, round(p.stall_time * gait.rate))
        self.reset()

    @classmethod
    def check(cls, gait: GaitParameters, disabled: frozenset[str]) -> None:
        """Refuse, before any walk is built, what the controller cannot run: a rate above :data:`MAX_RATE`."""
        if gait.rate > MAX_RATE:
            raise HexgaitError(f"rate {gait.rate:g} Hz: the reactive controller runs at up to {MAX_RATE:g} Hz")

    def on(self, piece: str) -> bool:
        """Whether a piece of the controller is switched on."""
        return piece not in self.disabled

    def stance(self) -> Command:
        sample = self.generator.standing_stance()
        return Command(sample.q, sample.contact, sample.feet_body)

    def reset(self) -> None:
        g = self.gait
        self.phase = np.mod(-g.liftoff_ticks, g.ticks_per_cycle)
        self.feet = self.generator.home.copy()
        self.mode = [SUPPORT] * 6
        self.transfers: list[_Transfer | None] = [None] * 6
        self.roughness = 0.0  # twice the RMS height of the last touch-downs over the expected ground, less a margin
        self.surprises: deque[float] = deque(maxlen=self.parameters.roughness_footholds)
        for leg in map(int, np.flatnonzero(self.phase < g.transfer_ticks)):
            remaining = int(g.transfer_ticks - self.phase[leg])
            self.mode[leg] = TRANSFER
            self.transfers[leg] = _Transfer.begin(self._arc(self.feet[leg], leg, g.step_height), remaining)
        self.searched = np.zeros(6, dtype=int)  # ticks each searching foot has searched
        self.floor = np.full(6, -np.inf)  # how low each searching foot may go, body frame, m
        self.delay = 0  # ticks the lift-off due now has waited
        self.sent_q, self.sent_feet = self.stance().q, self.feet.copy()
        self.counts = dict.fromkeys(EVENTS, 0)
        self.detector.reset()
        self.seated = False  # whether the first tick has looked at the ground the robot was set down on
        self.standing = 0  # ticks the robot has stood up for, set down on uneven ground; 0 once it walks
        self.held: dict[int, int] = {}  # the transfers due at the start that wait for it, and their ticks

    def events(self) -> dict[str, int]:
        return dict(self.counts)

    def step(self, observation: Observation) -> Command:
        senses = self._sense(observation)
        if not self.seated:
            self._set_down(senses)
        self._react(senses)
        if self.on("posture"):
            self._hold_posture(senses)
        if self.on("load_sharing"):
            self._share_load(senses)
        if self.on("posture") or self.on("load_sharing"):
            self._limit_lead(senses)
        command = self._command(observation.t)
        self._advance(senses)
        return command

    # Sensing.

    def _sense(self, observation: Observation) -> _Senses:
        rotation = np.eye(3) if observation.orientation is None else quaternion_matrix(observation.orientation)
        tilt = heading_free(rotation)
        feet_body = leg_to_body(forward_kinematics(observation.q, self.geometry), self.geometry)
        gravity = gravity_in_legs(observation.orientation, self.geometry)
        forces = estimated_foot_forces(observation.q, observation.tau, gravity, self.geometry, self.masses)
        force = leg_vectors_to_body(forces, self.geometry) @ tilt.T
        normal = force[:, 2] if observation.foot_force is None else np.asarray(observation.foot_force, dtype=float)
        made, broken = self.detector.update(normal)
        com = tilt @ center_of_mass(observation.q, self.geometry, self.masses)
        p = self.parameters
        error = np.abs(self.sent_q - observation.q)
        stalled = np.any(
            (np.abs(observation.tau) >= self.stall_torque)
            & (error > p.stall_error)
            & (np.abs(observation.omega) < p.stall_closing * error),
            axis=1,
        )
        return _Senses(tilt, feet_body @ tilt.T, feet_body, force, normal, made, broken, com, stalled)

    def _set_down(self, senses: _Senses) -> None:
        """The first tick. A robot set down on uneven ground (a foot not touching it, or loads far from the shares
        that balance the body: stiff legs on an even stance load their feet evenly) stands on ground whose
        roughness no touch-down has measured yet, and nothing senses the ground under its belly: the roughness is
        taken as ``start_roughness`` (the body rises by it) until the next touch-downs replace that value. With
        posture on, it stands up before it walks: the transfers due at the start wait on the ground, the phases
        held, until the body is at its height (:meth:`_stand_up`); a tripod otherwise lifts half its legs at the
        first tick and sags onto its belly. With searching on, every stance foot that does not feel the ground
        searches for it, as a transfer's foot does (a walk started on the feet that happen to touch rocks sags
        onto its belly); the schedule holds until they find it."""
        self.seated = True
        contact = self.detector.contact
        uneven = not contact.all() or self._loads_uneven(senses)
        if uneven:
            p = self.parameters
            spread = (p.start_roughness + p.touch_tolerance) / 2.0  # the RMS that gives start_roughness
            self.surprises.extend(spread * (-1.0) ** k for k in range(p.roughness_footholds))
            self.roughness = self._measured_roughness()
        plane = self._stance_plane(senses)
        steep = plane is not None and self._steepness(plane) > 0.0
        if self.on("posture") and (uneven or steep):
            for leg in range(6):
                transfer = self.transfers[leg]
                if transfer is not None:
                    self.held[leg] = transfer.duration
                    self.mode[leg], self.transfers[leg] = SUPPORT, None
            self.standing = 1
        if not self.on("searching"):
            return
        for leg in range(6):
            if self.mode[leg] == SUPPORT and not contact[leg]:
                self._search(leg, searched=2)  # it has stood there: no ticks to wait for a contact to be sensed

    def _loads_uneven(self, senses: _Senses) -> bool:
        """Whether the feet's loads differ from the shares that balance the body by more than ``uneven_share`` of
        weight / 6 (RMS)."""
        normal = np.clip(senses.normal, 0.0, None)
        share = _balanced_shares(senses.feet[:, :2] - senses.com[:2], float(normal.sum()))
        return math.sqrt(float(np.mean(np.square(normal - share)))) > self.uneven_load

    # Reflexes.

    def _react(self, senses: _Senses) -> None:
        contact = self.detector.contact
        for leg in range(6):
            mode = self.mode[leg]
            if mode == TRANSFER:
                self._react_in_transfer(leg, senses)
            elif mode == SEARCH and contact[leg]:
                self._touch_down(leg, senses.feet_body[leg])

    def _react_in_transfer(self, leg: int, senses: _Senses) -> None:
        transfer = self.transfers[leg]
        assert transfer is not None  # a leg in transfer has its arc
        contact = self.detector.contact[leg]
        fraction = transfer.elapsed / transfer.duration
        if not contact and fraction >= _CLEAR:
            transfer.lifted = True  # the foot has left the ground (it may bounce on it as it unloads)
        if transfer.lifted and contact and fraction >= 0.5:
            if self.on("touchdown"):
                self.counts["early_touchdown"] += 1
                self._touch_down(leg, senses.feet_body[leg])
            return
        p = self.parameters
        if not self.on("elevator"):
            return
        transfer.stalled = transfer.stalled + 1 if senses.stalled[leg] else 0
        jammed = transfer.stalled >= self.stall_ticks
        if jammed:
            self.counts["stalled"] += 1
        if transfer.retries >= p.elevator_retries:
            if jammed:  # pressing on would wind the stalled servo up further: the foot stays where it is
                self._touch_down(leg, senses.feet_body[leg])
            return
        hit = transfer.lifted and contact and fraction < 0.5
        lagging = _CLEAR <= fraction < 0.5 and self._lag(leg, transfer, senses) > p.obstacle_lag
        # a retry rises along what stopped it over its first half: a push there is the same obstacle
        riser = (
            transfer.lifted and not contact and self.roughness < p.rough and (not transfer.retries or fraction >= 0.5)
        )
        if hit or lagging or jammed or (riser and self._pushed_back(leg, transfer, senses)):
            self._elevate(leg, transfer, senses)

    def _pushed_back(self, leg: int, transfer: _Transfer, senses: _Senses) -> bool:
        """Whether the force on the foot, estimated from the joint torques, pushes it back along its transfer's
        horizontal direction by more than ``obstacle_share`` of weight / 6: a riser in its way. The foot's touch
        sensor, whose zone is its underside, reads nothing there; the face pushes the ankle or the foot's side."""
        direction = senses.tilt @ np.append(transfer.direction, 0.0)
        length = math.hypot(direction[0], direction[1])
        if length < 1e-6:
            return False
        return -float(senses.force[leg, :2] @ direction[:2]) / length > self.obstacle_force

    def _lag(self, leg: int, transfer: _Transfer, senses: _Senses) -> float:
        """How far the foot is behind the target it was sent, along the transfer's horizontal direction, m."""
        direction = transfer.arc.touchdown[:2] - transfer.arc.liftoff[:2]
        length = float(np.linalg.norm(direction))
        if length < 1e-6:
            return 0.0
        return float((self.sent_feet[leg, :2] - senses.feet_body[leg, :2]) @ direction / length)

    def _elevate(self, leg: int, transfer: _Transfer, senses: _Senses) -> None:
        """The elevator reflex: a new arc from where the foot was stopped, its midpoint ``elevator_lift`` above the
        higher of the last arc's midpoint and that point. It starts where the foot is, not a step back and up from
        there: a target that jumps is overshot by the servo (with the paper's law by up to 0.1 m), which reads as
        another obstacle, and the retries ran away. The retry counts a contact again only once its foot has been
        sensed off the ground: the one that fired it is still sensed for a tick or two, and is not a second
        obstacle."""
        arc = transfer.arc
        start = senses.feet_body[leg].copy()
        middle = max(float(arc.at(0.5)[2]), float(start[2])) + self.parameters.elevator_lift
        clearance = middle - max(float(start[2]), float(arc.touchdown[2]))
        remaining = max(transfer.duration - transfer.elapsed, math.ceil(self.gait.transfer_ticks / 2))
        self.transfers[leg] = replace(
            transfer,
            arc=_arc(start, arc.touchdown, clearance),
            elapsed=0,
            duration=remaining,
            retries=transfer.retries + 1,
            lifted=False,
            stalled=0,
            ease=0.0,
        )
        self.feet[leg] = start
        self.counts["elevator"] += 1

    def _touch_down(self, leg: int, met: np.ndarray | None = None) -> None:
        """The leg joins the support phase where its target is or, when its foot was sensed to meet the ground at
        ``met`` (body frame, m) away from it, there: a stance target away from where the foot stands would press it
        in or drag it against the other feet. How far from the expected ground it met it feeds the roughness
        estimate."""
        if met is not None:
            self.surprises.append(float(met[2]) - self._expected_ground(self.feet[leg]))
            self.roughness = self._measured_roughness()
            if np.linalg.norm(met - self.feet[leg]) >= self.parameters.touch_tolerance:
                self.feet[leg] = met - np.array([0.0, 0.0, self.parameters.press])
        self.mode[leg] = SUPPORT
        self.transfers[leg] = None

    def _measured_roughness(self) -> float:
        """Twice the RMS of the last touch-downs' heights over the expected ground, less the few mm that are the
        feet's own give, m."""
        spread = 2.0 * math.sqrt(float(np.mean(np.square(self.surprises))))
        return max(0.0, spread - self.parameters.touch_tolerance)

    # Posture and loads.

    def _support(self) -> np.ndarray:
        """The legs in support with their feet on the ground."""
        return np.array([m == SUPPORT for m in self.mode]) & self.detector.contact

    def _stance_plane(self, senses: _Senses) -> np.ndarray | None:
        """The plane fitted through the stance feet on the ground (horizontal frame), None under three."""
        return fit_plane(senses.feet[self._support()])

    def _target_height(self, plane: np.ndarray) -> float:
        """The body's height to hold above the stance feet's ``plane``: the gait's, raised by the roughness; on even
        ground tilted beyond ``steep``, lowered toward ``steep_height`` (reached at ``steepest``)."""
        p = self.parameters
        raised = self.gait.body_height + min(p.max_raise, p.raise_gain * self.roughness)
        return raised - self._steepness(plane) * max(0.0, self.gait.body_height - p.steep_height)

    def _steepness(self, plane: np.ndarray) -> float:
        """How steep the even ground under the stance ``plane`` is, from 0 (tilted ``steep`` or less, or rough)
        to 1 (tilted ``steepest`` or more)."""
        p = self.parameters
        over = (plane_tilt(plane) - p.steep) / (p.steepest - p.steep)
        return min(1.0, max(0.0, over)) * (1.0 - self._rough_share())

    def _hold_posture(self, senses: _Senses) -> None:
        plane = self._stance_plane(senses)
        if plane is None:
            return
        gain = 1.0 - math.exp(-1.0 / (self.gait.rate * self.parameters.posture_time))
        body_roll, body_pitch = roll_pitch(senses.tilt)
        ground_roll, ground_pitch = plane_angles(plane)
        rise = gain * (self._target_height(plane) - plane_distance(plane))
        self._move_body(rise, -gain * (body_roll - ground_roll), -gain * (body_pitch - ground_pitch))

    def _move_body(self, rise: float, roll: float, pitch: float) -> None:
        """Every foot target follows a body motion (:func:`~hexgait.controllers.posture.body_moved`)."""
        self.feet = body_moved(self.feet, rise, roll, pitch)
        self.floor = self.floor - rise
        for transfer in self.transfers:
            if transfer is not None:
                ends = body_moved(np.stack([transfer.arc.liftoff, transfer.arc.touchdown]), rise, roll, pitch)
                transfer.arc = TransferArc(ends[0], ends[1], transfer.arc.step_height)

    def _share_load(self, senses: _Senses) -> None:
        """Admittance on the stance feet, along the ground's normal and along the ground.

        Along the normal, on four stance feet or more, each foot rises when it carries more than its share of the
        load and goes down when it carries less (three feet carry the only loads that balance the body). The shares
        are the least-squares distribution of the measured load that balances the centre of mass over the feet (no
        idle foot where another could take the load), a foot whose tangential-to-normal ratio exceeds the others'
        taking more.

        Along the ground, on three loaded feet or more (a tripod's stance too), each loaded foot gives way to the
        part of its tangential force that is not its share of the total (the share is in proportion to its normal
        load, so every foot bears the same tangential-to-normal ratio). Stiff position servos on several feet press
        the stance's legs against each other through the ground; those internal forces use up friction that the
        walk needs, on slopes and on the edges of rough cells, and the servos' power. They sum to zero, so giving
        way to them moves no foot relative to the body on average."""
        support = np.array([m == SUPPORT for m in self.mode])  # an unloaded stance foot must take its share too
        feet = senses.feet[support]
        plane = fit_plane(feet)
        if plane is None:
            return
        up = np.array([-plane[0], -plane[1], 1.0]) / math.hypot(plane[0], plane[1], 1.0)  # the ground's normal
        force = senses.force[support]
        along = force @ up
        tangential = force - along[:, None] * up
        p = self.parameters
        if len(feet) >= 4:  # on three feet the only normal loads that balance the body are those they carry
            normal = np.clip(senses.normal[support], 0.0, None)
            share = _balanced_shares(feet[:, :2] - senses.com[:2], float(normal.sum()))
            if np.all(along > 0.0):
                ratio = np.linalg.norm(tangential, axis=1) / along
                excess = np.clip(ratio - p.load_ratio, 0.0, None)
                share = share * (1.0 + excess)
                share *= normal.sum() / max(float(share.sum()), 1e-9)
            error = normal - share
            error -= np.clip(error, -self.deadband, self.deadband)
            compliance = p.even_compliance + (p.load_compliance - p.even_compliance) * self._rough_share()
            self.feet[support] += (compliance / self.gait.rate * error)[:, None] * (senses.tilt.T @ up)
        loaded = along > 0.0
        if np.count_nonzero(loaded) >= 3:
            ratio_vector = tangential[loaded].sum(axis=0) / along[loaded].sum()
            internal = np.where(loaded[:, None], tangential - along[:, None] * ratio_vector, 0.0)
            self.feet[support] += (p.tangential_step * internal) @ senses.tilt

    def _limit_lead(self, senses: _Senses) -> None:
        """Anti-windup: a stance foot on the ground keeps its target within ``stance_lead`` of where the foot is
        sensed in the body's x–y plane, and within ``stance_lead_z`` along z. Posture and load sharing move the
        targets by increments, each tick, toward a body pose or a load; where the servos cannot follow
        (torque-limited on three feet, a foot against a rock), those increments would pile up, the target running
        away from the foot (by 100–300 mm on rough ground, with the tripod, mostly along the ground: the posture's
        rotations swing the targets about the body), and the ground expected from the targets, the roughness
        measured against it and the next lift-off with them. Along z the bound is wider: a body rising onto a
        step presses its stance feet down by about the riser's height."""
        p = self.parameters
        lead = self.feet - senses.feet_body
        along = np.linalg.norm(lead[:, :2], axis=1)
        over = self._support() & ((along > p.stance_lead) | (np.abs(lead[:, 2]) > p.stance_lead_z))
        bounded = lead[over]
        bounded[:, :2] *= (p.stance_lead / np.maximum(along[over], p.stance_lead))[:, None]
        bounded[:, 2] = np.clip(bounded[:, 2], -p.stance_lead_z, p.stance_lead_z)
        self.feet[over] = senses.feet_body[over] + bounded  # the others untouched, to the bit

    # Targets.

    def _command(self, t: float) -> Command:
        """The joint targets of the feet's targets (a leg out of reach holds its last ones), each at most
        ``max_target_step`` from the one sent the tick before."""
        contact = np.array([m == SUPPORT for m in self.mode])
        try:
            q = self.generator.joint_targets(self.feet, t)
        except (UnreachableError, JointLimitError):
            q = self.sent_q.copy()
            for leg in range(6):
                point = body_to_leg(self.feet[leg], self.geometry, np.array(leg))
                try:
                    q[leg] = inverse_kinematics(point, self.geometry, leg, solution=self.gait.solution)
                except (UnreachableError, JointLimitError):
                    self.counts["workspace_limited"] += 1
                    self.feet[leg] = self.sent_feet[leg]
                    if self.mode[leg] == SEARCH:  # as deep as the leg reaches: search no more
                        self._touch_down(leg)
        self.sent_feet = self.feet.copy()
        sent = np.clip(q, self.sent_q - self.max_target_step, self.sent_q + self.max_target_step)
        feet = self.feet.copy()
        slowed = np.any(sent != q, axis=1)
        if slowed.any():  # those legs' feet are sent where their slowed joint targets put them
            feet[slowed] = leg_to_body(forward_kinematics(sent, self.geometry), self.geometry)[slowed]
        self.sent_q = sent
        return Command(sent, contact, feet)

    # The schedule.

    def _advance(self, senses: _Senses) -> None:
        if self.standing:
            self._stand_up(senses)
            return
        g = self.gait
        due = [leg for leg in range(6) if (self.phase[leg] + 1) % g.ticks_per_cycle == 0]
        blocked = self.on("searching") and (
            any(m == SEARCH for m in self.mode)
            or any(m == TRANSFER and self.phase[leg] >= g.transfer_ticks for leg, m in enumerate(self.mode))
            or any(self.mode[leg] != SUPPORT for leg in due)
        )
        waiting = bool(due) and not blocked and self.on("stability") and self._lift_off_waits(due, senses)
        self.delay = self.delay + 1 if waiting else 0
        if self.delay == 1:
            self.counts["liftoff_delayed"] += 1
        arrived = [leg for leg in range(6) if self.mode[leg] == TRANSFER]
        for leg in arrived:
            self._continue_transfer(leg)
        arrived = [leg for leg in arrived if self.mode[leg] != TRANSFER]  # at its touch-down point this tick
        for leg in range(6):
            if self.mode[leg] == SEARCH:
                self._lower(leg)
        if due and blocked:
            return  # a search under way holds everything
        if not waiting:
            self.phase = np.mod(self.phase + 1, g.ticks_per_cycle)
        for leg in range(6):  # a lift-off that waits holds the phases, not the body: the stance goes on
            if self.mode[leg] == TRANSFER or leg in arrived:
                continue
            # Eq. 15; a searching foot keeps pace with the ground it is about to meet.
            self.feet[leg] = self.generator.support.step(self.feet[leg])
            if self.mode[leg] == SUPPORT and self.phase[leg] == 0 and not waiting:
                self._lift_off(leg, senses)

    def _stand_up(self, senses: _Senses) -> None:
        """A tick of standing up (:meth:`_set_down`): the phases hold but, as while a lift-off waits, the body walks
        on (Eq. 15 on every foot on the ground, so that standing up costs no travel), and searching feet go down;
        once none searches and the body is within ``stand_tolerance`` of its height above the stance feet's plane,
        or after ``max_stand``, the transfers held start, each over the ticks it was due to last."""
        self.standing += 1
        for leg in range(6):
            if self.mode[leg] == SEARCH:
                self._lower(leg)
            self.feet[leg] = self.generator.support.step(self.feet[leg])
        p = self.parameters
        plane = self._stance_plane(senses)
        risen = plane is not None and abs(self._target_height(plane) - plane_distance(plane)) < p.stand_tolerance
        if not (risen and SEARCH not in self.mode) and self.standing <= p.max_stand * self.gait.rate:
            return
        self.standing = 0
        for leg, ticks in self.held.items():
            if self.mode[leg] == SUPPORT:  # one still searching at the time limit goes on searching
                self._lift_off(leg, senses, ticks)
        self.held = {}

    def _lift_off_waits(self, due: list[int], senses: _Senses) -> bool:
        """Whether a due lift-off must wait for the static margin (shifting the body meanwhile)."""
        if self.delay >= round(self.parameters.max_delay * self.gait.rate):
            return False
        rest = self._support()
        rest[due] = False  # the legs due lift off together
        feet = senses.feet[rest, :2]
        arriving = [
            t.arc.touchdown for t in self.transfers if t is not None and t.elapsed + 1 >= t.duration
        ]  # a foot that ends its arc this tick meets the ground before a lift-off would take effect
        if arriving:
            feet = np.concatenate([feet, (np.array(arriving) @ senses.tilt.T)[:, :2]])
        enough = len(feet) >= self.min_loaded
        if enough and stability_margin(senses.com[:2], feet) >= self.parameters.min_margin:
            return False
        if len(feet) >= 3:
            self._shift_body(feet.mean(axis=0) - senses.com[:2], senses)
        return True

    def _shift_body(self, toward: np.ndarray, senses: _Senses) -> None:
        """Move the body horizontally toward ``toward`` (horizontal frame, m) at the shift speed."""
        length = float(np.linalg.norm(toward))
        if length < 1e-9:
            return
        step = min(length, self.parameters.shift_speed / self.gait.rate) * toward / length
        shift_body = senses.tilt.T @ np.array([step[0], step[1], 0.0])
        self.feet = self.feet - shift_body
        for transfer in self.transfers:
            if transfer is not None:
                transfer.arc = TransferArc(
                    transfer.arc.liftoff - shift_body, transfer.arc.touchdown - shift_body, transfer.arc.step_height
                )

    def _continue_transfer(self, leg: int) -> None:
        transfer = self.transfers[leg]
        assert transfer is not None
        transfer.elapsed += 1
        fraction = eased_in(min(1.0, transfer.elapsed / transfer.duration), transfer.ease)
        self.feet[leg] = transfer.arc.landing(fraction, self._reach())
        if transfer.elapsed < transfer.duration:
            return
        if self.on("searching") and not self.detector.contact[leg]:
            self._search(leg, searched=0)
            return
        self._touch_down(leg)

    def _reach(self) -> float:
        """The share of a transfer after which its foot is over its touch-down point: ``reach_share`` on ground at
        least ``rough`` rough, where feet meet the ground early, the whole transfer (the paper's arc) on even
        ground, linear in between."""
        if not self.on("posture"):
            return 1.0
        return 1.0 - (1.0 - self.parameters.reach_share) * self._rough_share()

    def _rough_share(self) -> float:
        """How rough the ground is on the scale from even (0) to ``rough`` and beyond (1): where the gains and the
        transfer's reach that differ between even and rough ground stand."""
        return min(1.0, self.roughness / self.parameters.rough)

    def _search(self, leg: int, searched: int) -> None:
        """The leg's foot starts searching down from its target, ``searched`` ticks already counted."""
        self.mode[leg] = SEARCH
        self.transfers[leg] = None
        self.floor[leg] = self.feet[leg, 2] - self.parameters.search_depth
        self.searched[leg] = searched

    def _lower(self, leg: int) -> None:
        """A searching foot goes down. One that has just ended its arc first holds its touch-down point for the two
        ticks until a contact there can be sensed: the target is sent a tick after the arc ends, and what it did is
        observed a tick later."""
        self.searched[leg] += 1
        if self.searched[leg] <= 2:
            return
        if self.searched[leg] == 3:
            self.counts["searching"] += 1
        lowered = self.feet[leg, 2] - self.parameters.search_speed / self.gait.rate
        if lowered > self.floor[leg]:
            self.feet[leg, 2] = lowered
            return
        self.feet[leg, 2] = self.floor[leg]
        self.counts["search_depth_reached"] += 1
        self._touch_down(leg)

    def _lift_off(self, leg: int, senses: _Senses, ticks: int | None = None) -> None:
        """The leg leaves the ground: an arc from here (the PEP) to its touch-down point, over ``ticks`` (the
        transfer's, unless given), its foot starting from rest near the friction limit (``lift_ease``)."""
        clearance = self.gait.step_height + (self.roughness if self.on("posture") else 0.0)
        self.mode[leg] = TRANSFER
        arc = self._arc(self.feet[leg], leg, clearance)
        plane = self._stance_plane(senses)
        steepness = 0.0 if plane is None or not self.on("load_sharing") else self._steepness(plane)
        duration = self.gait.transfer_ticks if ticks is None else ticks
        self.transfers[leg] = _Transfer.begin(arc, duration, self.parameters.lift_ease * steepness)

    def _arc(self, liftoff: np.ndarray, leg: int, clearance: float) -> TransferArc:
        """The transfer arc from ``liftoff`` to the leg's touch-down point: on the nominal ground or, with posture
        on, the roughness below the plane of the stance targets (on rough ground most feet then meet it early)."""
        touchdown = self.generator.touchdown[leg].copy()
        if self.on("posture"):
            touchdown[2] = self._expected_ground(touchdown) - self.roughness
        return _arc(np.array(liftoff, dtype=float), touchdown, clearance)

    def _expected_ground(self, point: np.ndarray) -> float:
        """The ground's height under ``point`` (body frame) expected from the stance targets' plane, m; the nominal
        ground while too few feet are in support."""
        support = np.array([m == SUPPORT for m in self.mode])
        plane = fit_plane(self.feet[support])
        return -self.gait.body_height if plane is None else float(plane_height(plane, point[0], point[1]))


def _balanced_shares(feet: np.ndarray, load: float) -> np.ndarray:
    """The normal forces (k,) N of least squares that sum to ``load`` with no moment about the centre of mass
    (``feet`` (k, 2) m relative to it), none negative."""
    even = np.full(len(feet), load / len(feet))
    balance = np.vstack([np.ones(len(feet)), feet.T])  # Σ F = load, Σ F x = 0, Σ F y = 0
    try:
        shares = balance.T @ np.linalg.solve(balance @ balance.T, np.array([load, 0.0, 0.0]))
    except np.linalg.LinAlgError:  # feet on a line: no balance
        return even
    shares = np.clip(shares, 0.0, None)  # a foot cannot pull: the centre of mass near an edge loads that edge
    return shares * load / shares.sum() if shares.sum() > 0.0 else even


def _arc(liftoff: np.ndarray, touchdown: np.ndarray, clearance: float) -> TransferArc:
    """A transfer arc whose midpoint is ``clearance`` above the higher of its two ends (where they differ in height,
    the half-ellipse peaks a little higher, nearer the higher end)."""
    return TransferArc(liftoff, touchdown, clearance + abs(float(touchdown[2] - liftoff[2])) / 2.0)
