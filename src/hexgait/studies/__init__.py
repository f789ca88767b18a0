"""Parameter studies: grids of walk scenarios run in parallel into a resumable results store, and the paper's
studies built on them."""

from hexgait.studies.grid import grid_points, load_study_file, parse_param
from hexgait.studies.runner import run_sweep
from hexgait.studies.store import ResultsStore, load_results

__all__ = ["ResultsStore", "grid_points", "load_results", "load_study_file", "parse_param", "run_sweep"]
