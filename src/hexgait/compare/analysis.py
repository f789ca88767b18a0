"""Two runs of the same gait side by side, tick by tick: a simulated walk against a hardware log, or two hardware
logs. What a user calibrating the simulation against the robot needs (docs/hardware.md, Calibration).

Both are sampled the way the hardware walker samples (:func:`tick_samples`): at control tick k, the targets sent at
that tick and the joint state when the walker read it. A hardware log records when each read took place (its
middle: the servos answer one after the other). An open loop reads after the tick's goals have left
(:func:`read_lag` after them, a few milliseconds), and a simulation compared with it is sampled that long into each
tick, when the servos already answer the new goals; a closed loop reads before its goals, and a simulation is
sampled at k / rate. (Sampled at k / rate, the paper's walk with ``mx106`` draws 0.78 W of Σ RMS power at the
control rate; 2.5–5 ms later, 1.22 W.) On those common ticks:

- ``tracking``: joint error q − q_target of each run, RMS and largest, by joint type;
- ``joint_difference``: q_B − q_A, RMS and largest, by joint type; ``zero_offsets_deg``: its mean per joint (a
  zero offset shows as a constant difference);
- ``torque``: τ_B against τ_A by joint type: RMS difference, correlation, and the least-squares gain of B over A
  (a gain or stall-torque error shows as a gain ≠ 1); ``compliance``: the slope of q_target − q against the torque
  (rad per N·m), the inverse of the servo's effective stiffness, which its gains set;
- ``tick_timing``: the period and lateness of each run's ticks (a simulation's are exact);
- ``metrics``: what both can compute from these samples — Σ RMS power, energy and peak torque at the control rate
  (a simulation's ``walk --json`` values, at the physics rate, differ from these); the energy is over the common
  window, ticks without a read counted at the mean power of those with one.

Ticks without a read (``hw walk --read-every N``) are left out of the statistics that need the state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexgait.description import JOINT_NAMES, JOINTS
from hexgait.errors import HexgaitError
from hexgait.recording import Recording
from hexgait.replay import RecordedWalk


@dataclass(frozen=True, eq=False)
class TickSamples:
    """A run sampled at its control ticks: ``tick`` (n,), ``t`` (n,) s the tick's moment as run (a hardware log's
    send time, a simulation's exact k / rate), ``q_target``, ``q``, ``omega``, ``tau`` (n, 24); NaN where the state
    was not read."""

    tick: np.ndarray
    t: np.ndarray
    q_target: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    tau: np.ndarray

    def at(self, ticks: np.ndarray) -> TickSamples:
        """The samples of ``ticks`` (each present)."""
        rows = np.searchsorted(self.tick, ticks)
        return TickSamples(ticks, self.t[rows], self.q_target[rows], self.q[rows], self.omega[rows], self.tau[rows])


def read_lag(recording: Recording) -> float:
    """How long after a tick's goals left a hardware log's state reads took place (their middle), s: the median over
    the ticks read, 0 when the reads came first (a closed loop), for a simulation, and for a log without read
    times."""
    if recording.source != "hardware" or recording.t_read is None:
        return 0.0
    lag = (recording.t_read - recording.t)[np.isfinite(recording.t_read)]
    return max(0.0, float(np.median(lag))) if len(lag) else 0.0


def tick_samples(recording: Recording, lag: float = 0.0) -> TickSamples:
    """The recording at its control ticks, counted from the start of the gait; a simulation's state ``lag`` s into
    each tick (to the nearest physics step, at most the tick's end)."""
    if recording.source == "hardware":
        tick = np.rint(recording.t * recording.rate).astype(int)
        return TickSamples(tick, recording.t, recording.q_target, recording.q, recording.omega, recording.tau)
    steps = recording.steps_per_tick
    into = min(steps, round(lag / recording.dt))  # physics steps into the tick the state is taken at
    step = np.rint(recording.t / recording.dt).astype(int)  # physics steps since the gait started, at each sample
    index = {int(s): i for i, s in enumerate(step)}
    span = range(step[0] // steps, step[-1] // steps + 1)
    ticks = [k for k in span if k * steps in index and (k + 1) * steps in index]
    state = np.array([index[k * steps + into] for k in ticks], dtype=int)
    sent = np.array([index[(k + 1) * steps] for k in ticks], dtype=int)  # the target held through tick k
    tick = np.array(ticks, dtype=int)
    return TickSamples(
        tick,
        tick / recording.rate,
        recording.q_target[sent],
        recording.q[state],
        recording.omega[state],
        recording.tau[state],
    )


def common_samples(a: RecordedWalk, b: RecordedWalk) -> tuple[TickSamples, TickSamples]:
    """Both runs at the control ticks they share; two different gaits, or runs that share fewer than two ticks or
    no tick where both read the joints, are refused."""
    if a.settings.gait != b.settings.gait:
        raise HexgaitError(
            f"{a.path} and {b.path} are not the same gait ({_gait_difference(a, b)}): nothing to compare"
        )
    sa, sb = tick_samples(a.recording, read_lag(b.recording)), tick_samples(b.recording, read_lag(a.recording))
    common = np.intersect1d(sa.tick, sb.tick)
    if len(common) < 2:
        raise HexgaitError(f"{a.path} and {b.path} share {len(common)} control ticks: they need at least 2 in common")
    sa, sb = sa.at(common), sb.at(common)
    if not both_read(sa, sb).any():
        raise HexgaitError(f"{a.path} and {b.path}: no common tick where both read the joints")
    return sa, sb


def both_read(a: TickSamples, b: TickSamples) -> np.ndarray:
    """The ticks at which both runs read every joint, (n,) bool."""
    return np.isfinite(a.q).all(axis=1) & np.isfinite(b.q).all(axis=1)


def compare(a: RecordedWalk, b: RecordedWalk) -> dict[str, Any]:
    """The comparison of two recordings of the same gait (see the module docstring), as a JSON-ready dict."""
    sa, sb = common_samples(a, b)
    common, read, rate = sa.tick, both_read(sa, sb), a.recording.rate
    return {
        "a": _describe(a),
        "b": _describe(b),
        "common_ticks": len(common),
        "read_lag_ms": {"a": read_lag(a.recording) * 1000, "b": read_lag(b.recording) * 1000},
        "ticks_read_by_both": int(read.sum()),
        "window_s": [float(common[0] / rate), float(common[-1] / rate)],
        "targets_max_difference_deg": math.degrees(float(np.max(np.abs(sa.q_target - sb.q_target)))),
        "tracking": {
            joint: {
                **_error_stats("a", sa.q[read] - sa.q_target[read], k),
                **_error_stats("b", sb.q[read] - sb.q_target[read], k),
            }
            for k, joint in enumerate(JOINT_NAMES)
        },
        "joint_difference": {
            joint: _error_stats("", sb.q[read] - sa.q[read], k) for k, joint in enumerate(JOINT_NAMES)
        },
        "zero_offsets_deg": dict(
            zip(JOINTS, np.degrees(np.mean(sb.q[read] - sa.q[read], axis=0)).tolist(), strict=True)
        ),
        "torque": {joint: _torque_stats(sa.tau[read], sb.tau[read], k) for k, joint in enumerate(JOINT_NAMES)},
        "compliance": {
            joint: {
                "a_rad_per_nm": _slope(sa.tau[read], sa.q_target[read] - sa.q[read], k),
                "b_rad_per_nm": _slope(sb.tau[read], sb.q_target[read] - sb.q[read], k),
            }
            for k, joint in enumerate(JOINT_NAMES)
        },
        "tick_timing": {"a": _timing(sa, rate), "b": _timing(sb, rate)},
        "metrics": _metrics(sa, sb, read, rate),
    }


def _describe(walk: RecordedWalk) -> dict[str, Any]:
    rec = walk.recording
    return {"file": str(walk.path), "source": rec.source, "samples": len(rec.t), "rate_hz": rec.rate}


def _gait_difference(a: RecordedWalk, b: RecordedWalk) -> str:
    """The gait parameters the two differ in, by their parameter names."""
    from hexgait.parameters import PARAMETERS

    values = [
        (p.name, p.read(a.settings), p.read(b.settings))
        for p in PARAMETERS.values()
        if p.group == "gait" and p.read is not None
    ]
    return ", ".join(f"{name} {x} against {y}" for name, x, y in values if x != y)


def _by_type(values: np.ndarray, joint: int) -> np.ndarray:
    """The columns of one joint type (coxa, femur, …) over the six legs, flattened."""
    return values.reshape(len(values), 6, 4)[:, :, joint].ravel()


def _error_stats(run: str, error: np.ndarray, joint: int) -> dict[str, float]:
    e = np.degrees(_by_type(error, joint))
    prefix = f"{run}_" if run else ""
    return {f"{prefix}rms_deg": float(np.sqrt(np.mean(e**2))), f"{prefix}max_deg": float(np.max(np.abs(e)))}


def _torque_stats(tau_a: np.ndarray, tau_b: np.ndarray, joint: int) -> dict[str, float | None]:
    x, y = _by_type(tau_a, joint), _by_type(tau_b, joint)
    spread = float(np.std(x) * np.std(y))
    return {
        "rms_difference_nm": float(np.sqrt(np.mean((y - x) ** 2))),
        "correlation": float(np.mean((x - x.mean()) * (y - y.mean())) / spread) if spread > 0 else None,
        "gain_b_over_a": float(x @ y / (x @ x)) if x @ x > 0 else None,
    }


def _slope(tau: np.ndarray, error: np.ndarray, joint: int) -> float | None:
    """Least-squares slope of ``error`` against the torque, rad per N·m (with an intercept)."""
    x, y = _by_type(tau, joint), _by_type(error, joint)
    spread = float(np.sum((x - x.mean()) ** 2))
    return float(np.sum((x - x.mean()) * (y - y.mean())) / spread) if spread > 0 else None


def _timing(samples: TickSamples, rate: float) -> dict[str, float]:
    late = (samples.t - samples.tick / rate) * 1000.0
    period = np.diff(samples.t) * 1000.0
    return {
        "mean_period_ms": float(np.mean(period)),
        "period_std_ms": float(np.std(period)),
        "max_lateness_ms": float(np.max(late)),
        "mean_lateness_ms": float(np.mean(late)),
    }


def _metrics(sa: TickSamples, sb: TickSamples, read: np.ndarray, rate: float) -> dict[str, dict[str, float | None]]:
    def of(samples: TickSamples) -> dict[str, float]:
        power = samples.tau[read] * samples.omega[read]
        return {
            "sum_rms_power_w": float(np.sqrt(np.mean(power**2, axis=0)).sum()),
            "energy_j": float(np.abs(power).sum() / rate * len(samples.tick) / read.sum()),
            "peak_torque_nm": float(np.max(np.abs(samples.tau[read]))),
        }

    ma, mb = of(sa), of(sb)
    return {name: {"a": ma[name], "b": mb[name], "b_over_a": mb[name] / ma[name] if ma[name] else None} for name in ma}
