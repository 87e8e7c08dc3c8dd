"""Command filter and robust differentiator used by the laws.

Both hold their input constant over a control period (zero-order hold, as the
controller only sees samples); the linear filter is integrated exactly, the
differentiator with a fixed number of internal sub-steps, so the output
depends only on the input sequence and the period.
"""

from __future__ import annotations

import math

import numpy as np

from rlv_common import small_matrix
from rlv_controller.laws.law_kernel import filter_axis, levant_axis


def matrix_exponential(matrix: np.ndarray) -> np.ndarray:
    """exp(matrix) (``rlv_common.small_matrix.exponential``: the same bits on every machine,
    where numpy's products go to the CPU's BLAS kernel; no scipy import either)."""
    return np.array(small_matrix.exponential(small_matrix.as_rows(matrix)))


def substeps_for(period_s: float, max_substep_s: float) -> int:
    """Fixed number of equal sub-steps no longer than ``max_substep_s``."""
    return max(1, int(math.ceil(period_s / max_substep_s - 1e-9)))


class SecondOrderFilter:
    """Second-order command filter (seed eq. 26), elementwise on a vector.

        x1' = x2
        x2' = -2 zeta wf x2 - wf^2 (x1 - input)

    x1 follows the input with unit DC gain, x2 is its (filtered) derivative;
    used instead of analytic differentiation of a virtual control. ``wf`` in
    rad/s (scalar or per element), ``zeta`` dimensionless. Integrated exactly
    (matrix exponential) with the input held over the period.
    """

    def __init__(self, natural_frequency_radps, damping_ratio, period_s: float, size: int = 3):
        self.wf = np.broadcast_to(np.asarray(natural_frequency_radps, dtype=float), (size,)).copy()
        self.zeta = np.broadcast_to(np.asarray(damping_ratio, dtype=float), (size,)).copy()
        if np.any(self.wf <= 0.0) or np.any(self.zeta <= 0.0):
            raise ValueError('filter natural frequency and damping ratio must be positive')
        self.period_s = float(period_s)
        self.size = size
        self._phi = self._transition()
        self.reset(np.zeros(size))

    def reset(self, x1, x2=None) -> None:
        self.x1 = np.array(x1, dtype=float).reshape(self.size)
        self.x2 = (np.zeros(self.size) if x2 is None
                   else np.array(x2, dtype=float).reshape(self.size))
        self.x1_mean = self.x1.copy()
        self.x2_mean = self.x2.copy()

    def _transition(self) -> np.ndarray:
        """Exact one-period transition of [x1, x2, input, integral of x1] per element.

        The filter is linear and its input is held over the period, so the
        matrix exponential integrates it exactly, in one product per step
        (40 RK4 stages per period before; the result agrees to ~1e-12).
        """
        transitions = np.empty((self.size, 4, 4))
        for index in range(self.size):
            wf, zeta = self.wf[index], self.zeta[index]
            generator = np.array([[0.0, 1.0, 0.0, 0.0],
                                  [-wf * wf, -2.0 * zeta * wf, wf * wf, 0.0],
                                  [0.0, 0.0, 0.0, 0.0],
                                  [1.0, 0.0, 0.0, 0.0]])
            transitions[index] = matrix_exponential(generator * self.period_s)
        return transitions

    def kernel_rows(self) -> list[float]:
        """The transition as ``law_kernel.filter_axis`` takes it: per element, the rows
        (x1, x2, integral of x1) times the columns (x1, x2, input)."""
        return [float(self._phi[index, row, column]) for index in range(self.size)
                for row in (0, 1, 3) for column in (0, 1, 2)]

    def update(self, input_value) -> tuple[np.ndarray, np.ndarray]:
        """Advance one period with ``input_value`` held; return the new (x1, x2).

        Also sets ``x1_mean`` and ``x2_mean``, the averages of x1 and x2 over the
        period just integrated. With a sampled (staircase) input x2 ripples
        within each period, so its end value is biased low for a ramp (to 0.82
        of the slope at wf = 150 rad/s, 10 ms); the period mean
        (x1_end - x1_start) / period is not, and is what a torque held over the
        period should use. The arithmetic is the laws' (``law_kernel.filter_axis``).
        """
        held = np.broadcast_to(np.asarray(input_value, dtype=float), (self.size,))
        rows = self.kernel_rows()
        values = [filter_axis(rows, 9 * index, float(self.x1[index]), float(self.x2[index]),
                              float(held[index]), self.period_s) for index in range(self.size)]
        self.x1, self.x2, self.x1_mean, self.x2_mean = (np.array(column)
                                                        for column in zip(*values))
        return self.x1.copy(), self.x2.copy()


class LevantDifferentiator:
    """First-order robust exact differentiator (Levant) with a saturated sign.

    Seed eq. 53-54, elementwise:

        z0' = -lambda0 L^(1/2) max(|e|, phi)^(1/2) sat(e/phi) + z1,  e = z0 - f
        z1' = -lambda1 L sat(e/phi)

    z0 tracks the signal f, z1 its derivative. ``lipschitz`` L bounds |f''|
    (units of f per s^2), ``boundary_width`` phi (units of f) replaces sign()
    by a saturation to suppress chattering of z1. Outside the layer this is
    Levant's differentiator exactly; inside it the square-root term is
    continued linearly (our choice, ``linear_continuation``; off gives the seed's
    |e|^(1/2) sat(e/phi) there: its damping vanishes at e = 0), so there it is a
    linear observer with wn = sqrt(lambda1 L / phi) and damping
    lambda0 / (2 sqrt(lambda1)) = 0.72.
    Explicit Euler sub-steps of at most ``max_substep_s`` with f held over the
    period.
    """

    def __init__(self, lipschitz, boundary_width, period_s: float, size: int = 3,
                 lambda0: float = 1.5, lambda1: float = 1.1, max_substep_s: float = 1.0e-3,
                 linear_continuation: bool = True):
        self.L = np.broadcast_to(np.asarray(lipschitz, dtype=float), (size,)).copy()
        self.phi = float(boundary_width)
        if np.any(self.L <= 0.0) or self.phi <= 0.0 or lambda0 <= 0.0 or lambda1 <= 0.0:
            raise ValueError('differentiator gains must be positive')
        self.lambda0 = float(lambda0)
        self.lambda1 = float(lambda1)
        self.linear_continuation = bool(linear_continuation)
        self.size = size
        self.period_s = float(period_s)
        self.substeps = substeps_for(self.period_s, max_substep_s)
        self.h = self.period_s / self.substeps
        self.z0 = np.zeros(size)
        self.z1 = np.zeros(size)

    @property
    def natural_frequency_radps(self) -> np.ndarray:
        """Bandwidth inside the boundary layer, sqrt(lambda1 L / phi)."""
        return np.sqrt(self.lambda1 * self.L / self.phi)

    def reset(self, value, derivative=None) -> None:
        self.z0 = np.array(value, dtype=float).reshape(self.size)
        self.z1 = (np.zeros(self.size) if derivative is None
                   else np.array(derivative, dtype=float).reshape(self.size))

    def update(self, sample) -> np.ndarray:
        """Feed the sample of f, integrate one period with it held; return z1 (df/dt)."""
        f = np.broadcast_to(np.asarray(sample, dtype=float), (self.size,))
        values = [levant_axis(float(self.z0[index]), float(self.z1[index]), float(f[index]),
                              float(self.L[index]), self.phi, self.lambda0, self.lambda1,
                              self.substeps, self.h, self.linear_continuation)
                  for index in range(self.size)]
        self.z0, self.z1 = (np.array(column) for column in zip(*values))
        return self.z1.copy()
