"""Two recordings of the same gait side by side (`hexgait compare`): the analysis (:mod:`.analysis`) and its figure
(:mod:`.figure`)."""

from hexgait.compare.analysis import TickSamples, common_samples, compare, tick_samples

__all__ = ["TickSamples", "common_samples", "compare", "tick_samples"]
