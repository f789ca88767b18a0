"""What a walk is judged by, computed from its recording over the measured window (after settling and warm-up).
Physical quantities only: what the run cost the computer is :class:`~hexgait.physics.simulation.RunStatistics`.

With τ_j, ω_j the torque and speed of motor j over a window of duration T, ∫ a time integral over it:

- ``sum_rms_power_w`` (the paper's metric) = Σ_j sqrt(∫ (τ_j ω_j)² dt / T)
- ``energy_j`` = Σ_j ∫ |τ_j ω_j| dt; ``positive_work_j`` = Σ_j ∫ max(τ_j ω_j, 0) dt
- ``electrical_energy_j`` = Σ_j ∫ max(P_j, 0) dt with P = I² R + Ke I ω, I = τ / Kt (:mod:`hexgait.servos.base`);
  power the servos would regenerate is taken as lost, as in the MX-106's driver

A simulation's integrals take each physics step by the trapezoidal rule, between its start and its end under the
targets it ran with (a servo's torque jumps when the next tick's targets apply: :func:`step_integral`); a
recording without the ticks' end values (hardware, sampled at the control rate) sums its samples times dt.
- ``cost_of_transport`` = energy / (m g d), ``electrical_cost_of_transport`` likewise; null when d ≤ 1 mm
- ``distance_m`` d: displacement of the body along the commanded direction (the body's x axis if V = 0) at the
  start of the window; ``lateral_deviation_m``: its size across it; ``heading_change_deg``: yaw about the
  terrain normal; ``mean_speed_mps`` = d / T
- ``commanded_distance_m`` d_c: the commanded (V, ω_z) displacement over T, along that same direction;
  ``progress`` = d / d_c, null when d_c ≤ 1 mm (turning on the spot); ``heading_error_deg``: the heading change
  less the commanded ω_z T
- ``roll_range_deg``, ``pitch_range_deg``: max − min over the window of the body's roll and pitch relative to the
  terrain's mean surface, sampled at each control tick
- ``peak_torque_nm``; ``torque_saturation_fraction``: share of motor samples at ≥ 99.9 % of the torque limit
- ``min_stability_margin_m``: the smallest static margin of the measured centre of mass over the loaded feet
  (normal force ≥ 3 % of the robot's weight), projected along gravity, sampled at each control tick; null when
  at some tick no foot was loaded (there is no support polygon then), ``unsupported_ticks`` counting those ticks
- ``fell``: the body touched the ground, tilted more than 45° from the terrain normal, or left the ground model
  (``left_ground``: the body beyond the terrain's edge, a slope's 10 m or a heightfield's patch)
- ``slipped``: a loaded foot slid more than 10 mm over one contact (``max_slip_m`` is the largest slide), or the
  whole robot slid: its body ended more than 20 mm + 25 % of the commanded travel away from where the commanded
  (V, ω_z) would have taken it (``body_slide_m`` is that distance, in the terrain plane)
- ``collisions``: self-collisions, counted as the times a contact between two robot parts begins
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from hexgait.description import RobotDescription
from hexgait.gait import GaitParameters, stability_margin
from hexgait.recording import Recording
from hexgait.servos.base import electrical_power

GRAVITY = 9.81  # m/s², as in the MuJoCo model
FALL_TILT = math.radians(45.0)
SLIP_LIMIT = 0.01  # m of sliding in one contact
BODY_SLIDE_LIMIT = 0.02  # m, plus BODY_SLIDE_SHARE of the commanded travel
BODY_SLIDE_SHARE = 0.25
LOAD_SHARE = 0.03  # a foot carrying at least this share of the weight is loaded
_MIN_DISTANCE = 1e-3  # m: below this a cost of transport means nothing


@dataclass(frozen=True)
class Metrics:
    """The metrics of one walk, in SI units (see the module docstring for the formulas)."""

    sum_rms_power_w: float
    energy_j: float
    positive_work_j: float
    electrical_energy_j: float
    cost_of_transport: float | None
    electrical_cost_of_transport: float | None
    distance_m: float
    lateral_deviation_m: float
    heading_change_deg: float
    mean_speed_mps: float
    commanded_distance_m: float
    progress: float | None
    heading_error_deg: float
    roll_range_deg: float
    pitch_range_deg: float
    peak_torque_nm: float
    torque_saturation_fraction: float
    min_stability_margin_m: float | None
    unsupported_ticks: int
    fell: bool
    left_ground: bool
    slipped: bool
    max_slip_m: float
    body_slide_m: float
    collisions: int
    measured_time_s: float

    def as_dict(self) -> dict[str, Any]:
        """The metrics as a plain dict, in field order."""
        return asdict(self)


def compute_metrics(recording: Recording, robot: RobotDescription, gait: GaitParameters) -> Metrics:
    """The metrics of a simulated walk's recording: the robot it walked and the gait it was commanded."""
    body_pos, body_quat = _measured(recording.body_pos, "body_pos"), _measured(recording.body_quat, "body_quat")
    com, foot_pos = _measured(recording.com, "com"), _measured(recording.foot_pos, "foot_pos")
    foot_force = _measured(recording.foot_force, "foot_force")
    self_contacts = _measured(recording.self_contacts, "self_contacts")
    body_ground = _measured(recording.body_ground_contacts, "body_ground_contacts")
    dt = recording.dt
    window = len(recording.t) * dt
    energy = float(step_integral(recording, lambda tau, omega: np.abs(tau * omega)).sum())
    electrical_energy = float(
        step_integral(recording, lambda tau, omega: np.clip(electrical_power(tau, omega, robot.servo), 0.0, None)).sum()
    )
    weight = robot.mass * GRAVITY
    normal = recording.ground_normal

    start = _rotation(body_quat[0])
    velocity = np.array([*gait.velocity, 0.0])
    direction_body = velocity / np.linalg.norm(velocity) if np.any(velocity) else np.array([1.0, 0.0, 0.0])
    direction = start @ direction_body
    across = start @ np.cross([0.0, 0.0, 1.0], direction_body)
    displacement = body_pos[-1] - body_pos[0]
    distance = float(displacement @ direction)
    commanded = start @ _commanded_displacement(gait, window)
    commanded_distance = float(commanded @ direction)
    heading_change = _heading_change(start, _rotation(body_quat[-1]), normal)
    roll, pitch = _attitude(body_quat[recording.steps_per_tick - 1 :: recording.steps_per_tick], normal)
    body_slide = displacement - commanded
    body_slide = float(np.linalg.norm(body_slide - (body_slide @ normal) * normal))
    foot_slide = _max_slip(foot_force, foot_pos, LOAD_SHARE * weight, normal)
    body_slid = body_slide > BODY_SLIDE_LIMIT + BODY_SLIDE_SHARE * float(np.linalg.norm(commanded))

    def per_metre(joules: float) -> float | None:
        return joules / (weight * distance) if distance > _MIN_DISTANCE else None

    limit = robot.servo.torque_limit
    left = _left_ground(body_pos, normal, recording.ground_extent)
    margin, unsupported = _min_stability_margin(
        com, foot_pos, foot_force, recording.steps_per_tick, LOAD_SHARE * weight
    )
    return Metrics(
        sum_rms_power_w=float(np.sqrt(step_integral(recording, lambda tau, omega: (tau * omega) ** 2) / window).sum()),
        energy_j=energy,
        positive_work_j=float(step_integral(recording, lambda tau, omega: np.clip(tau * omega, 0.0, None)).sum()),
        electrical_energy_j=electrical_energy,
        cost_of_transport=per_metre(energy),
        electrical_cost_of_transport=per_metre(electrical_energy),
        distance_m=distance,
        lateral_deviation_m=float(abs(displacement @ across)),
        heading_change_deg=math.degrees(heading_change),
        mean_speed_mps=distance / window,
        commanded_distance_m=commanded_distance,
        progress=distance / commanded_distance if commanded_distance > _MIN_DISTANCE else None,
        heading_error_deg=math.degrees(_wrap(heading_change - gait.yaw_rate * window)),
        roll_range_deg=math.degrees(float(np.ptp(roll))) if len(roll) else 0.0,
        pitch_range_deg=math.degrees(float(np.ptp(pitch))) if len(pitch) else 0.0,
        peak_torque_nm=float(np.abs(recording.tau).max()),
        torque_saturation_fraction=float(np.mean(np.abs(recording.tau) >= 0.999 * limit)),
        min_stability_margin_m=margin,
        unsupported_ticks=unsupported,
        fell=_fell(body_ground, body_quat, normal) or left,
        left_ground=left,
        slipped=foot_slide > SLIP_LIMIT or body_slid,
        max_slip_m=foot_slide,
        body_slide_m=body_slide,
        collisions=int(np.count_nonzero(np.diff((self_contacts > 0).astype(int), prepend=0) == 1)),
        measured_time_s=window,
    )


def step_integral(recording: Recording, of: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
    """∫ of(τ, ω) dt over the window for each motor, (24,): the trapezoidal rule on every physics step, from the
    step's sampled start to its end (the next row's sample, or, at a tick's end, the torque and speed before the next
    targets apply). Without those ends (a hardware log) it is the sum of the samples times dt."""
    start = of(recording.tau, recording.omega)
    if recording.tau_tick_end is None or recording.omega_tick_end is None:
        return start.sum(axis=0) * recording.dt
    return trapezoid(start, of(recording.tau_tick_end, recording.omega_tick_end), recording.dt)


def trapezoid(samples: np.ndarray, tick_ends: np.ndarray, dt: float) -> np.ndarray:
    """The trapezoidal rule over whole control ticks: ``samples`` (ticks × steps, ...) at the steps' starts,
    ``tick_ends`` (ticks, ...) the values at each tick's end under its own targets; the integral over the first
    axis."""
    steps = len(samples) // len(tick_ends)
    end = np.roll(samples, -1, axis=0)
    end[steps - 1 :: steps] = tick_ends
    return 0.5 * (samples + end).sum(axis=0) * dt


def _commanded_displacement(gait: GaitParameters, duration: float) -> np.ndarray:
    """Where the body would be after ``duration`` at body velocity V and yaw rate ω_z, in its start frame, m."""
    w, (vx, vy) = gait.yaw_rate, gait.velocity
    along = duration if w == 0.0 else math.sin(w * duration) / w
    turn = 0.0 if w == 0.0 else (1.0 - math.cos(w * duration)) / w
    return np.array([along * vx - turn * vy, turn * vx + along * vy, 0.0])


def _rotation(quat: np.ndarray) -> np.ndarray:
    """The rotation matrices (..., 3, 3) of quaternions (..., 4), w first, normalised."""
    w, x, y, z = np.moveaxis(quat / np.linalg.norm(quat, axis=-1, keepdims=True), -1, 0)
    rows = (
        (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
    )
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def _heading_change(start: np.ndarray, end: np.ndarray, normal: np.ndarray) -> float:
    """Signed angle about ``normal`` from the start body x axis to the end one, both projected on the terrain."""
    a, b = (r[:, 0] - (r[:, 0] @ normal) * normal for r in (start, end))
    return math.atan2(float(normal @ np.cross(a, b)), float(a @ b))


def _wrap(angle: float) -> float:
    """The angle in (−π, π]."""
    return -((math.pi - angle) % (2.0 * math.pi)) + math.pi


def _attitude(body_quat: np.ndarray, normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Roll and pitch (rad) of each orientation (n, 4) in the frame of the terrain's mean surface (its z axis
    ``normal``, its x axis up the slope)."""
    ground = np.stack([np.array([normal[2], 0.0, -normal[0]]), np.array([0.0, 1.0, 0.0]), normal], axis=1)
    relative = np.einsum("ji,njk->nik", ground, _rotation(body_quat))
    roll = np.arctan2(relative[:, 2, 1], relative[:, 2, 2])
    pitch = np.arcsin(np.clip(-relative[:, 2, 0], -1.0, 1.0))
    return roll, pitch


def _measured(array: np.ndarray | None, name: str) -> np.ndarray:
    """A series the metrics need; a recording without it (a hardware log) cannot be judged by them."""
    if array is None:
        raise ValueError(f"the recording has no {name}: the walk's metrics need the simulated body and feet")
    return array


def _min_stability_margin(
    com: np.ndarray, foot_pos: np.ndarray, foot_force: np.ndarray, steps_per_tick: int, load: float
) -> tuple[float | None, int]:
    """(smallest margin over the control ticks or None, number of ticks with no loaded foot)."""
    ticks = range(steps_per_tick - 1, len(com), steps_per_tick)
    margins = [stability_margin(com[i, :2], foot_pos[i, foot_force[i] >= load, :2]) for i in ticks]
    unsupported = sum(m == -math.inf for m in margins)
    return (None if unsupported or not margins else float(min(margins))), unsupported


def _fell(body_ground_contacts: np.ndarray, body_quat: np.ndarray, normal: np.ndarray) -> bool:
    if np.any(body_ground_contacts > 0):
        return True
    up = _rotation(body_quat[:: max(1, len(body_quat) // 400)])[:, :, 2]
    return bool(np.any(up @ normal < math.cos(FALL_TILT)))


def _left_ground(body_pos: np.ndarray, normal: np.ndarray, extent: np.ndarray) -> bool:
    """Whether the body went beyond the ground's edge, measured along the ground's own x and y axes."""
    along = np.array([normal[2], 0.0, -normal[0]])  # the ground's x axis: up the slope
    return bool(np.any(np.abs(body_pos @ along) > extent[0]) or np.any(np.abs(body_pos[:, 1]) > extent[1]))


def _max_slip(foot_force: np.ndarray, foot_pos: np.ndarray, load: float, normal: np.ndarray) -> float:
    """Largest slide of a loaded foot over one contact, in the terrain plane, m."""
    largest = 0.0
    for leg in range(foot_force.shape[1]):
        loaded = (foot_force[:, leg] >= load).astype(int)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], loaded, [0]])))
        for begin, end in zip(edges[::2], edges[1::2], strict=True):
            slide = foot_pos[end - 1, leg] - foot_pos[begin, leg]
            slide -= (slide @ normal) * normal
            largest = max(largest, float(np.linalg.norm(slide)))
    return largest
