"""What a run would need, checked before it starts: a request that needs more memory than the machine has free, or
an absurd time, is refused with the estimate, instead of hanging or failing after allocating."""

from __future__ import annotations

import os

from hexgait.errors import HexgaitError

ABSURD_TIME = 365 * 24 * 3600.0  # s: a year of computing for one command is a mistake, not a plan


def available_memory() -> float:
    """Bytes of memory free now (physical pages available); infinite where the system cannot tell."""
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):
        return float("inf")


def check(what: str, memory: float = 0.0, seconds: float = 0.0) -> None:
    """Refuse ``what`` if it needs more than the free ``memory`` (bytes) or more than :data:`ABSURD_TIME` (s)."""
    free = available_memory()
    if memory > free:
        raise HexgaitError(f"{what} would need about {_bytes(memory)} of memory; this machine has {_bytes(free)} free")
    if seconds > ABSURD_TIME:
        raise HexgaitError(f"{what} would take about {_duration(seconds)} of computing; that cannot be meant")


def _bytes(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if n < 1000 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1000
    raise AssertionError("unreachable")


def _duration(seconds: float) -> str:
    years = seconds / (365 * 24 * 3600)
    if years >= 1:
        return f"{years:.3g} years"
    return f"{seconds / 86400:.3g} days"
