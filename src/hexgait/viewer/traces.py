"""The joint torque and power traces beside the 3-D view, by joint type as in ``hexgait walk --plot``, with a
cursor at the time the 3-D view shows: the series of the live viewer's uPlot charts, and the data of the
shared page's chart."""

from __future__ import annotations

from typing import Any

import numpy as np

from hexgait.description import JOINT_NAMES
from hexgait.viewer.frames import Frames

COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728")  # coxa, femur, tibia, tarsus: matplotlib's first four
UPLOT_SCALES: dict[str, Any] = {"x": {"time": False}}  # seconds, not dates
TRACES = {
    "torque": "largest |τ| over the legs (N·m)",
    "power": "|τ ω| summed over the legs (W)",
}


def trace(frames: Frames, name: str) -> np.ndarray:
    """The trace ``name`` ("torque" or "power"), (m, 4), by joint type."""
    return frames.torque if name == "torque" else frames.power


def uplot_data(frames: Frames, name: str, k: int) -> tuple[np.ndarray, ...]:
    """The uPlot data of trace ``name`` with the cursor at frame ``k``: time, the four joints, the cursor.

    The time of frame ``k`` is given three times (the joints' values too), so that the cursor rises straight up from
    zero to the chart's top at the middle copy and falls back; elsewhere it lies at zero, the chart's bottom.
    uPlot's ranges break on a NaN (the client receives no nulls), so a value not measured holds the last one."""
    values = _held(trace(frames, name))
    t = np.insert(frames.t, [k, k], frames.t[k])
    joints = np.insert(values, [k, k], values[k], axis=0)
    line = np.zeros(len(t))
    line[k + 1] = float(values.max()) if values.size else 1.0
    return (t, *joints.T, line)


def _held(values: np.ndarray) -> np.ndarray:
    """``values`` (m, 4) with each NaN replaced by the last value before it (0 before the first)."""
    finite = np.isfinite(values)
    last = np.maximum.accumulate(np.where(finite, np.arange(len(values))[:, None], 0), axis=0)
    held = np.take_along_axis(values, last, axis=0)
    return np.where(np.isfinite(held), held, 0.0)


def uplot_series() -> tuple[Any, ...]:
    """The uPlot series: time, one line per joint type, the cursor."""
    joints = tuple(
        {"label": joint, "stroke": colour, "width": 1.25} for joint, colour in zip(JOINT_NAMES, COLOURS, strict=True)
    )
    return ({"label": "t (s)"}, *joints, {"label": "now", "stroke": "#000000", "width": 1.5})


def page_data(frames: Frames) -> dict[str, Any]:
    """The shared page's chart data: times, both traces (NaN as null) and their labels."""

    def plain(values: np.ndarray) -> list[list[float | None]]:
        return [[None if not np.isfinite(v) else round(float(v), 5) for v in column] for column in values.T]

    return {
        "t": [round(float(t), 5) for t in frames.t],
        "joints": list(JOINT_NAMES),
        "colours": list(COLOURS),
        "traces": {name: {"label": label, "values": plain(trace(frames, name))} for name, label in TRACES.items()},
    }
