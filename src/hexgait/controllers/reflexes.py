"""The pieces of the reactive controller that can be switched off for an ablation, and the events it counts."""

from __future__ import annotations

from hexgait.errors import HexgaitError

PIECES: dict[str, str] = {
    "touchdown": "an early touch-down ends the transfer where the foot meets the ground",
    "searching": "a late touch-down lowers the foot further, down to a depth limit, while no other leg lifts off",
    "elevator": "a swing foot that hits an obstacle tries again from where it was stopped, higher",
    "posture": "body height above the foothold plane held (raised on rough ground), body parallel to it",
    "load_sharing": "stance feet pressed or relieved so that no foot nears slipping while others idle",
    "stability": "a lift-off waits, the body shifting, while the support left would be too small",
}
"""Each piece's name (``--reactive-disable``) and what it does."""

EVENTS = (
    "early_touchdown",
    "searching",
    "search_depth_reached",
    "elevator",
    "stalled",
    "liftoff_delayed",
    "workspace_limited",
)
"""What the reactive controller counts: ``walk --json`` reports each as ``reflex_NAME``."""


def parse_disabled(text: str) -> frozenset[str]:
    """The pieces named in ``text``, comma-separated (``none`` or empty: none); an unknown name raises."""
    names = [name.strip() for name in text.split(",") if name.strip()]
    if names == ["none"]:
        return frozenset()
    unknown = [name for name in names if name not in PIECES]
    if unknown:
        raise HexgaitError(f"reactive piece {unknown[0]!r} does not exist; available: {', '.join(PIECES)} (or none)")
    return frozenset(names)


def disabled_text(disabled: frozenset[str]) -> str:
    """The canonical spelling of a set of disabled pieces: in :data:`PIECES` order, or ``none``."""
    return ",".join(name for name in PIECES if name in disabled) or "none"
