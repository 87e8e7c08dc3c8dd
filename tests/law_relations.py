"""Closed-form relations of the control laws, for the tests (pure numpy, no ROS).

Independent statements of what the laws' finite-time manifolds and command filter
should do (docs/design.md §6): the tests integrate or sample the product's code and
compare it with these.
"""

from __future__ import annotations

import math

import numpy as np


def sig(x: np.ndarray, exponent: float) -> np.ndarray:
    """sig(x)^a = |x|^a sign(x), elementwise."""
    return np.abs(x) ** exponent * np.sign(x)


def terminal_attractor(error: np.ndarray, linear_gain: np.ndarray, terminal_gain: np.ndarray,
                       exponent: float) -> np.ndarray:
    """Right-hand side of the fast terminal manifold: -(l1 e + l2 sig(e)^a)."""
    return -(linear_gain * error + terminal_gain * sig(error, exponent))


def fast_terminal_reaching_time(error0: float, linear_gain: float, terminal_gain: float,
                                q: int, p: int) -> float:
    """Exact time for e' = -l1 e - l2 sig(e)^(q/p) to reach 0 from ``error0`` (s).

    T = p / (l1 (p - q)) * ln((l1 |e0|^((p-q)/p) + l2) / l2).
    """
    ratio = (p - q) / p
    return math.log((linear_gain * abs(error0) ** ratio + terminal_gain) / terminal_gain) / (
        linear_gain * ratio)


def second_order_response(natural_frequency_radps: float, damping_ratio: float,
                          frequency_radps: float) -> complex:
    """Continuous-time transfer x1/input = wf^2 / (s^2 + 2 zeta wf s + wf^2) of the
    command filter (``rlv_controller.laws.filters.SecondOrderFilter``) at s = j w."""
    s = 1j * frequency_radps
    wf, zeta = natural_frequency_radps, damping_ratio
    return wf ** 2 / (s * s + 2.0 * zeta * wf * s + wf ** 2)
