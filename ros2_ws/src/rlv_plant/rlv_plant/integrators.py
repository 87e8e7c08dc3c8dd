"""Fixed-step integrators: results depend on the step, never on CPU speed."""

from __future__ import annotations

from typing import Callable

import numpy as np

Derivative = Callable[[float, np.ndarray], np.ndarray]


def rk4_step(derivative: Derivative, time_s: float, state: np.ndarray,
             step_s: float) -> np.ndarray:
    """One classical fourth-order Runge-Kutta step of ``state`` from ``time_s``."""
    half = 0.5 * step_s
    k1 = derivative(time_s, state)
    k2 = derivative(time_s + half, state + half * k1)
    k3 = derivative(time_s + half, state + half * k2)
    k4 = derivative(time_s + step_s, state + step_s * k3)
    return state + (step_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def rk4_integrate(derivative: Derivative, time_s: float, state: np.ndarray,
                  duration_s: float, substeps: int) -> np.ndarray:
    """Integrate over ``duration_s`` with ``substeps`` equal RK4 steps."""
    if substeps < 1:
        raise ValueError(f'substeps must be >= 1, got {substeps}')
    step_s = duration_s / substeps
    for index in range(substeps):
        state = rk4_step(derivative, time_s + index * step_s, state, step_s)
    return state


def rk4_sample_times(time_s: float, duration_s: float, substeps: int) -> list[tuple]:
    """Per step of ``rk4_integrate``: the times (t, t + h/2, t + h) its derivative is called at."""
    step_s = duration_s / substeps
    half = 0.5 * step_s
    return [(start, start + half, start + step_s)
            for start in (time_s + index * step_s for index in range(substeps))]
