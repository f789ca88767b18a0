"""Saving a walk's time series: a NumPy ``.npz`` archive, documented in docs/physics.md.

Every array of :class:`hexgait.simulation.Recording` is stored under its own name (SI units, one row per physics
step of the measured window), plus ``joints`` (the 24 joint names, column order of the per-joint arrays),
``legs`` (the 6 leg names) and ``meta``, a JSON string with the settings, the metrics and the hexgait version.
"""

from __future__ import annotations

import json
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from hexgait import __version__
from hexgait.description import LEG_NAMES
from hexgait.model import JOINTS
from hexgait.simulation import Recording, WalkResult


def save_recording(result: WalkResult, path: Path, settings: dict[str, Any]) -> None:
    """Write the recording of ``result`` to ``path`` (.npz)."""
    arrays = {f.name: getattr(result.recording, f.name) for f in fields(Recording)}
    meta = {
        "hexgait_version": __version__,
        "timestep_s": result.scene.timestep,
        "settings": settings,
        "metrics": result.metrics.as_dict(),
        "units": {
            "t": "s",
            "q": "rad",
            "omega": "rad/s",
            "tau": "N·m",
            "q_target": "rad",
            "power": "W",
            "body_pos": "m",
            "body_quat": "w, x, y, z",
            "com": "m",
            "foot_force": "N",
            "foot_pos": "m",
        },
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(
        path, joints=np.array(JOINTS), legs=np.array(LEG_NAMES), meta=np.array(json.dumps(meta)), **arrays
    )


def load_recording(path: Path) -> tuple[Recording, dict[str, Any]]:
    """Read a recording written by :func:`save_recording`: the time series and the metadata."""
    with np.load(path) as archive:
        recording = Recording(**{f.name: archive[f.name] for f in fields(Recording)})
        meta = json.loads(str(archive["meta"]))
    return recording, meta
