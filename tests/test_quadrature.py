"""The metrics' time integrals: each physics step by the trapezoidal rule, up to the torque a tick's targets still
give at its end (a servo's torque jumps when the next targets apply, and a step's sample is read at its start)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexgait.gait import GaitParameters
from hexgait.metrics import step_integral
from hexgait.recording import Recording
from hexgait.settings import WalkSettings
from hexgait.walk import simulate_walk

RATE, STEPS = 20.0, 25  # a control tick of 25 physics steps of 2 ms


def _recording(tau: np.ndarray, tau_tick_end: np.ndarray | None) -> Recording:
    n = len(tau)
    zeros = np.zeros_like(tau)
    return Recording(
        source="simulation",
        dt=1.0 / (RATE * STEPS),
        rate=RATE,
        t=np.arange(n) / (RATE * STEPS),
        q_target=zeros,
        contact_planned=np.ones((n, 6), bool),
        q=zeros,
        omega=zeros,
        tau=tau,
        power=zeros,
        tau_tick_end=tau_tick_end,
        omega_tick_end=None if tau_tick_end is None else np.zeros_like(tau_tick_end),
    )


@settings(max_examples=50, deadline=None)
@given(st.integers(1, 6), st.integers(0, 2**32 - 1))
def test_a_signal_linear_within_each_tick_and_jumping_between_them_is_integrated_exactly(ticks, seed):
    rng = np.random.default_rng(seed)
    start, slope = rng.normal(size=(ticks, 24)), rng.normal(size=(ticks, 24)) * 50.0  # N·m, N·m/s
    period = 1.0 / RATE
    within = np.arange(STEPS) / (RATE * STEPS)  # the steps' start times within a tick
    tau = (start[:, None, :] + slope[:, None, :] * within[None, :, None]).reshape(-1, 24)
    exact = (start * period + slope * period**2 / 2).sum(axis=0)
    trapezoid = step_integral(_recording(tau, start + slope * period), lambda torque, speed: torque)
    np.testing.assert_allclose(trapezoid, exact, rtol=1e-9, atol=1e-12)
    # Without the ticks' ends (a hardware log) it is the samples' sum: the left Riemann sum, off by the slopes.
    left = step_integral(_recording(tau, None), lambda torque, speed: torque)
    np.testing.assert_allclose(exact - left, (slope * period / STEPS * period / 2).sum(axis=0), rtol=1e-9, atol=1e-12)


def test_under_constant_targets_a_ticks_end_is_the_next_rows_sample(robot):
    """Standing still the targets never change, so the torque at a tick's end under its targets is exactly what the
    next step's sensors read."""
    standing = simulate_walk(robot, WalkSettings(gait=GaitParameters(velocity=(0.0, 0.0), step_height=0.0)))
    rec = standing.recording
    assert np.array_equal(rec.q_target[0], rec.q_target[-1])
    steps = rec.steps_per_tick
    assert rec.tau_tick_end is not None and rec.omega_tick_end is not None
    assert len(rec.tau_tick_end) * steps == len(rec.tau)
    np.testing.assert_array_equal(rec.tau_tick_end[:-1], rec.tau[steps::steps])
    np.testing.assert_array_equal(rec.omega_tick_end[:-1], rec.omega[steps::steps])


def test_walking_the_torque_jumps_at_the_ticks_and_the_ends_see_it(robot):
    """Walking, the next targets apply at each tick: the tick's end under its own targets is not the next row."""
    rec = simulate_walk(robot, WalkSettings()).recording
    steps = rec.steps_per_tick
    jump = np.abs(rec.tau[steps::steps] - rec.tau_tick_end[:-1]).max(axis=1)
    assert np.median(jump) > 0.01  # N·m
    assert rec.tau_tick_end[-1] == pytest.approx(rec.tau[-1], abs=1.0)  # one step from the last sample
