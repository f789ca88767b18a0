"""Printing results: JSON for machines, aligned text for people."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np


def emit_json(value: Any) -> None:
    """Print ``value`` as one JSON document; NumPy values become plain numbers, non-finite floats null."""
    print(json.dumps(_plain(value), allow_nan=False))


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    return value


def fmt(values: np.ndarray | list[float] | tuple[float, ...], digits: int = 4) -> str:
    """Numbers as "(a, b, c)" with a fixed number of decimals."""
    return "(" + ", ".join(f"{v:.{digits}f}" for v in np.ravel(values)) + ")"
