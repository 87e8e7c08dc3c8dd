"""What the controller sees of the vehicle: the measured-state stages (no ROS, seeded).

docs/design.md §5, "Non-idealities". Per axis of the attitude (alpha, beta, sigma) and of
the body rate (p, q, r), in this order: the truth of step j, plus a constant bias, plus a
bias random walk (a Wiener process sampled once per step: its increment over a period T has
the standard deviation ``walk * sqrt(T)``), plus white noise, then quantized to a step
(``sensor_errors``); the message stamped t_k carries the measurement of t_{k-N}
(``measurement_delay``, N = ``measurement_delay_steps``; the first N steps carry the initial
measurement). Every draw comes from one generator seeded with ``sensor_seed`` in step order
(attitude, then body rate), so a lockstep run measures the same on every rerun. All off:
the measurement is the truth, bit for bit.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from rlv_common import protocol
from rlv_common.params import ParameterSpec
from rlv_plant.non_ideal.stage import MEASURED_STATE, Stage, per_axis_row, whole_steps


def _non_negative(values) -> np.ndarray:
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
        self.noise_std = _non_negative(self.noise_std)
        self.bias = np.broadcast_to(np.asarray(self.bias, dtype=float), (3,)).copy()
        if not np.all(np.isfinite(self.bias)):
            raise ValueError(f'sensor bias must be finite, got {self.bias}')
        self.bias_walk_per_sqrt_s = _non_negative(self.bias_walk_per_sqrt_s)
        self.quantum = _non_negative(self.quantum)

    @property
    def active(self) -> bool:
        return bool(np.any(self.noise_std) or np.any(self.bias)
                    or np.any(self.bias_walk_per_sqrt_s) or np.any(self.quantum))


def quantize(values: np.ndarray, quantum: np.ndarray) -> np.ndarray:
    """Round each axis to a multiple of its quantum (0: untouched)."""
    return np.where(quantum > 0.0, np.round(values / np.where(quantum > 0.0, quantum, 1.0))
                    * quantum, values)


class SensorErrors:
    """Bias, bias walk, noise and quantization of both channels, from one generator."""

    def __init__(self, attitude: ChannelErrors, body_rate: ChannelErrors, period_s: float,
                 seed: int):
        self.attitude, self.body_rate = attitude, body_rate
        self.sqrt_period = math.sqrt(period_s)
        self.rng = np.random.default_rng(seed)
        self.walk = {'attitude': np.zeros(3), 'body_rate': np.zeros(3)}

    @property
    def active(self) -> bool:
        return self.attitude.active or self.body_rate.active

    def _measure(self, name: str, errors: ChannelErrors, truth: np.ndarray) -> np.ndarray:
        if not errors.active:
            return np.array(truth, dtype=float)
        if np.any(errors.bias_walk_per_sqrt_s):
            self.walk[name] = self.walk[name] + errors.bias_walk_per_sqrt_s * (
                self.sqrt_period * self.rng.standard_normal(3))
        noise = errors.noise_std * self.rng.standard_normal(3) if np.any(
            errors.noise_std) else 0.0
        return quantize(truth + errors.bias + self.walk[name] + noise, errors.quantum)

    def apply(self, attitude_rad: np.ndarray, body_rate_radps: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
        return (self._measure('attitude', self.attitude, attitude_rad),
                self._measure('body_rate', self.body_rate, body_rate_radps))


class MeasurementDelay:
    """The measurement of step k goes out with the state of step k + N."""

    def __init__(self, delay_steps: int):
        self.delay_steps = whole_steps(delay_steps, 'measurement delay')
        self.pending: deque = deque()      # measurements not yet published
        self.first = None

    def apply(self, attitude_rad: np.ndarray, body_rate_radps: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
        measured = (np.array(attitude_rad, dtype=float), np.array(body_rate_radps, dtype=float))
        if self.first is None:
            self.first = measured
        self.pending.append(measured)
        if len(self.pending) > self.delay_steps:
            return self.pending.popleft()
        return self.first


def _sensor_errors(values: dict, period_s: float) -> SensorErrors | None:
    attitude = ChannelErrors(
        noise_std=np.radians(values['attitude_noise_std_deg']),
        bias=np.radians(values['attitude_bias_deg']),
        bias_walk_per_sqrt_s=np.radians(values['attitude_bias_walk_deg_per_sqrt_s']),
        quantum=np.radians(values['attitude_quantum_deg']))
    body_rate = ChannelErrors(
        noise_std=np.radians(values['body_rate_noise_std_degps']),
        bias=np.radians(values['body_rate_bias_degps']),
        bias_walk_per_sqrt_s=np.radians(values['body_rate_bias_walk_degps_per_sqrt_s']),
        quantum=np.radians(values['body_rate_quantum_degps']))
    errors = SensorErrors(attitude, body_rate, period_s, values['sensor_seed'])
    return errors if errors.active else None


def _measurement_delay(values: dict, period_s: float) -> MeasurementDelay | None:
    steps = values['measurement_delay_steps']
    return MeasurementDelay(steps) if steps else None


SENSOR_ERRORS = Stage('sensor_errors', MEASURED_STATE, (
    per_axis_row('attitude_noise_std_deg', 0.0, 'white noise on alpha, beta, sigma: standard '
                 'deviation, deg', 10.0),
    per_axis_row('body_rate_noise_std_degps', 0.0, 'white noise on p, q, r: standard '
                 'deviation, deg/s', 100.0),
    per_axis_row('attitude_bias_deg', 0.0, 'constant attitude bias, deg', 10.0, -10.0),
    per_axis_row('body_rate_bias_degps', 0.0, 'constant body-rate bias, deg/s', 100.0, -100.0),
    per_axis_row('attitude_bias_walk_deg_per_sqrt_s', 0.0, 'attitude bias random walk (a '
                 'Wiener process: its step over T has the standard deviation walk sqrt(T)), '
                 'deg/sqrt(s)', 10.0),
    per_axis_row('body_rate_bias_walk_degps_per_sqrt_s', 0.0, 'body-rate bias random walk, '
                 'deg/s/sqrt(s)', 100.0),
    per_axis_row('attitude_quantum_deg', 0.0, 'attitude quantization step, deg (0: none)',
                 10.0),
    per_axis_row('body_rate_quantum_degps', 0.0, 'body-rate quantization step, deg/s (0: '
                 'none)', 100.0),
    ParameterSpec('sensor_seed', 0, 'seed of every sensor draw (same seed, same '
                  'measurements)', minimum=0, maximum=2**31 - 1),
), _sensor_errors)

MEASUREMENT_DELAY = Stage('measurement_delay', MEASURED_STATE, (
    ParameterSpec('measurement_delay_steps', 0, 'the state message stamped t_k carries the '
                  'measurement of t_(k-N) (the first N steps carry the initial one)',
                  minimum=0, maximum=protocol.CONTROL_LOOP_DEPTH // 4),
), _measurement_delay)
