"""What the controller sees of the vehicle: the plant's sensor models (no ROS, seeded).

Per axis of the attitude (alpha, beta, sigma) and of the body rate (p, q, r), in this
order: the truth of step j, plus a constant bias, plus a bias random walk (a Wiener
process sampled once per step: its increment over a period T has the standard deviation
``walk * sqrt(T)``), plus white noise, then quantized to a step; the message stamped t_k
carries the measurement of t_{k-N} (``measurement_delay_steps`` N; the first N steps carry
the initial measurement). Every draw comes from one generator seeded with ``sensor_seed``
in step order, so a lockstep run measures the same on every rerun. All off: the
measurement is the truth, bit for bit.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np


def _axes(values) -> np.ndarray:
    array = np.broadcast_to(np.asarray(values, dtype=float), (3,)).copy()
    if not np.all(np.isfinite(array)) or np.any(array < 0.0):
        raise ValueError(f'sensor parameters must be finite and non-negative, got {values}')
    return array


@dataclass
class ChannelErrors:
    """The error model of one 3-axis measurement, in its own unit (rad or rad/s)."""

    noise_std: np.ndarray = field(default_factory=lambda: np.zeros(3))
    bias: np.ndarray = field(default_factory=lambda: np.zeros(3))
    bias_walk_per_sqrt_s: np.ndarray = field(default_factory=lambda: np.zeros(3))
    quantum: np.ndarray = field(default_factory=lambda: np.zeros(3))    # 0: none

    def __post_init__(self):
        self.noise_std = _axes(self.noise_std)
        self.bias = np.broadcast_to(np.asarray(self.bias, dtype=float), (3,)).copy()
        if not np.all(np.isfinite(self.bias)):
            raise ValueError(f'sensor bias must be finite, got {self.bias}')
        self.bias_walk_per_sqrt_s = _axes(self.bias_walk_per_sqrt_s)
        self.quantum = _axes(self.quantum)

    @property
    def active(self) -> bool:
        return bool(np.any(self.noise_std) or np.any(self.bias)
                    or np.any(self.bias_walk_per_sqrt_s) or np.any(self.quantum))


def quantize(values: np.ndarray, quantum: np.ndarray) -> np.ndarray:
    """Round each axis to a multiple of its quantum (0: untouched)."""
    return np.where(quantum > 0.0, np.round(values / np.where(quantum > 0.0, quantum, 1.0))
                    * quantum, values)


class SensorModel:
    """Measured attitude and body rate of each step, from the truth of that step."""

    def __init__(self, attitude: ChannelErrors, body_rate: ChannelErrors, delay_steps: int,
                 period_s: float, seed: int):
        if isinstance(delay_steps, bool) or not isinstance(delay_steps, int) or delay_steps < 0:
            raise ValueError(f'measurement delay must be a whole number of steps, got '
                             f'{delay_steps}')
        self.attitude, self.body_rate = attitude, body_rate
        self.delay_steps = delay_steps
        self.sqrt_period = math.sqrt(period_s)
        self.rng = np.random.default_rng(seed)
        self.walk = {'attitude': np.zeros(3), 'body_rate': np.zeros(3)}
        self.pending: deque = deque()      # measurements not yet published (the delay)
        self.first = None
        self.measured_steps = 0

    @property
    def active(self) -> bool:
        return self.delay_steps > 0 or self.attitude.active or self.body_rate.active

    def _measure(self, name: str, errors: ChannelErrors, truth: np.ndarray) -> np.ndarray:
        if not errors.active:
            return np.array(truth, dtype=float)
        if np.any(errors.bias_walk_per_sqrt_s):
            self.walk[name] = self.walk[name] + errors.bias_walk_per_sqrt_s * (
                self.sqrt_period * self.rng.standard_normal(3))
        noise = errors.noise_std * self.rng.standard_normal(3) if np.any(
            errors.noise_std) else 0.0
        return quantize(truth + errors.bias + self.walk[name] + noise, errors.quantum)

    def measure(self, attitude_rad: np.ndarray, body_rate_radps: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """The measurement to publish for the next step, given that step's truth (call once
        per step, in step order)."""
        measured = (self._measure('attitude', self.attitude, attitude_rad),
                    self._measure('body_rate', self.body_rate, body_rate_radps))
        self.measured_steps += 1
        if self.first is None:
            self.first = measured
        self.pending.append(measured)
        if len(self.pending) > self.delay_steps:
            return self.pending.popleft()
        return self.first
