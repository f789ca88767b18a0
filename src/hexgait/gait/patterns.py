"""Gait patterns: the duty factor β and the phase at which each leg lifts off (the paper's Fig. 4).

A leg's cycle of duration T starts at its lift-off (PEP): it spends (1 − β) T in transfer, then β T in support.
Leg i lifts off at times (φ_i + k) T, with φ_i its lift-off phase in [0, 1).
"""

from __future__ import annotations

from dataclasses import dataclass

from hexgait.description import LEG_NAMES
from hexgait.errors import GaitError

GAIT_NAMES: tuple[str, ...] = ("wave", "ripple", "tetrapod", "tripod")


@dataclass(frozen=True)
class GaitPattern:
    """A named or custom gait: duty factor β = s / T and the lift-off phase of each leg (LEG_NAMES order)."""

    name: str
    duty_factor: float
    liftoff_phase: tuple[float, ...]

    def __post_init__(self) -> None:
        if not 0.0 < self.duty_factor < 1.0:
            raise GaitError(f"duty factor {self.duty_factor}: must be strictly between 0 and 1")
        if len(self.liftoff_phase) != len(LEG_NAMES):
            raise GaitError(f"need one lift-off phase per leg ({len(LEG_NAMES)}), got {len(self.liftoff_phase)}")
        for leg, phase in zip(LEG_NAMES, self.liftoff_phase, strict=True):
            if not 0.0 <= phase < 1.0:
                raise GaitError(f"lift-off phase of leg {leg} = {phase}: must be in [0, 1)")


# Lift-off phases in LEG_NAMES order (LF, LM, LR, RF, RM, RR) and each gait's own duty factor.
_NAMED: dict[str, tuple[float, tuple[float, ...]]] = {
    # One leg at a time, rear to front on the right side, then on the left.
    "wave": (5 / 6, (5 / 6, 4 / 6, 3 / 6, 2 / 6, 1 / 6, 0.0)),
    # Each side a rear-to-front wave of three legs, the two sides half a cycle apart: two legs in the air.
    "ripple": (2 / 3, (1 / 6, 5 / 6, 1 / 2, 2 / 3, 1 / 3, 0.0)),
    # Three diagonal pairs in turn: {RR, LM}, {RM, LF}, {RF, LR}; four legs on the ground.
    "tetrapod": (2 / 3, (1 / 3, 0.0, 2 / 3, 2 / 3, 1 / 3, 0.0)),
    # Two alternating tripods: {LF, RM, LR} against {RF, LM, RR}.
    "tripod": (1 / 2, (0.0, 1 / 2, 0.0, 1 / 2, 0.0, 1 / 2)),
}


def named_pattern(name: str, duty_factor: float | None = None) -> GaitPattern:
    """A named gait (wave, ripple, tetrapod, tripod), with its own duty factor unless one is given."""
    if name not in _NAMED:
        raise GaitError(f"gait {name!r} does not exist; available gaits: {', '.join(GAIT_NAMES)}")
    own_duty, phases = _NAMED[name]
    return GaitPattern(name=name, duty_factor=own_duty if duty_factor is None else duty_factor, liftoff_phase=phases)


def custom_pattern(liftoff_phase: dict[str, float], duty_factor: float) -> GaitPattern:
    """A gait from explicit lift-off phases, one per leg name."""
    unknown = sorted(set(liftoff_phase) - set(LEG_NAMES))
    if unknown:
        raise GaitError(f"leg {unknown[0]!r} does not exist; available legs: {', '.join(LEG_NAMES)}")
    missing = [leg for leg in LEG_NAMES if leg not in liftoff_phase]
    if missing:
        raise GaitError(f"custom gait needs a lift-off phase for every leg; missing {', '.join(missing)}")
    return GaitPattern(
        name="custom",
        duty_factor=duty_factor,
        liftoff_phase=tuple(liftoff_phase[leg] for leg in LEG_NAMES),
    )
