"""``fixed`` — the paper's fixed gait (its Fig. 7): the gait generator's targets, whatever the ground does."""

from __future__ import annotations

from hexgait.controllers.base import Command, Observation, OpenLoopController, Plan
from hexgait.description import RobotDescription
from hexgait.errors import HexgaitError
from hexgait.gait import GaitGenerator, GaitParameters


class FixedGait(OpenLoopController):
    """The fixed gait of :class:`~hexgait.gait.GaitGenerator`, open loop: it advances every leg by one tick per
    step and ignores the observation."""

    name = "fixed"

    def __init__(self, robot: RobotDescription, gait: GaitParameters, disabled: frozenset[str] = frozenset()) -> None:
        self.check(gait, disabled)
        self.gait = gait
        self.generator = GaitGenerator(robot, gait)

    @classmethod
    def check(cls, gait: GaitParameters, disabled: frozenset[str]) -> None:
        """Refuse, before any walk is built, what the fixed gait cannot run: reflexes to switch off."""
        if disabled:
            raise HexgaitError(
                f"the fixed gait has no reflexes to switch off ({', '.join(sorted(disabled))}); "
                "--reactive-disable goes with --controller reactive"
            )

    def stance(self) -> Command:
        sample = self.generator.standing_stance()
        return Command(sample.q, sample.contact, sample.feet_body)

    def reset(self) -> None:
        self.generator.reset()

    def step(self, observation: Observation) -> Command:
        sample = self.generator.step()
        return Command(sample.q, sample.contact, sample.feet_body)

    def plan(self, ticks: int) -> Plan:
        contact, feet, q = self.generator.ticks(ticks)
        return Plan(q, contact, feet)
