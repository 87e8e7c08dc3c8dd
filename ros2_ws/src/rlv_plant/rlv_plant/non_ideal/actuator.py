"""What acts on the body for a commanded torque: the torque stages (no ROS).

docs/design.md §5, "Non-idealities". Per axis, once per control step, in this order:

1. ``actuator_delay``: the command of step k acts at step k + N (``actuator_delay_steps``;
   zero torque in the first N steps);
2. ``actuator_lag``: first-order lag of bandwidth f (``actuator_bandwidth_hz``, 0: ideal),
   its state updated once per period T by the exact discretisation for the input held over
   the period: y_k = a y_{k-1} + (1 - a) u_k with a = exp(-2 pi f T) (y_{-1} = 0), so that
   a fast actuator tends to the ideal one;
3. ``saturation`` (``torque_limit_*``, meaning: ``rlv_common.torque_limit``);
4. ``slew_limit`` (``torque_rate_limit_Nmps``): |y_k - y_{k-1}| <= rate T;
5. ``actuator_quantization`` (``actuator_quantum_Nm``, 0: none);
6. ``effectiveness_loss`` (the torque times ``actuator_effectiveness`` from
   ``actuator_effectiveness_time_s`` on; up to ``MAX_EFFECTIVENESS``, above 1 a stronger
   actuator) and ``stuck_axis`` (from ``actuator_stuck_time_s``
   the axis holds the torque it delivered last).

Delay and lag act on the commanded torque, before the actuator's limits: the lag stands
for the actuator's own dynamics, which the limit bounds. The rest acts on the applied
torque; the output is what ``/rlv/applied_torque`` carries.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from rlv_common import protocol, torque_limit
from rlv_common.params import ParameterSpec
from rlv_common.reference_vehicle import TORQUE_LIMIT_NM
from rlv_plant.non_ideal.stage import (
    APPLIED_TORQUE,
    COMMANDED_TORQUE,
    Stage,
    axes,
    per_axis_row,
    whole_steps,
)


class CommandDelay:
    def __init__(self, delay_steps: int):
        delay_steps = whole_steps(delay_steps, 'actuator delay')
        self.queue: deque = deque(np.zeros(3) for _ in range(delay_steps))

    def apply(self, torque_Nm: np.ndarray, time_s: float, period_s: float) -> np.ndarray:
        self.queue.append(torque_Nm)
        return self.queue.popleft()


class FirstOrderLag:
    def __init__(self, bandwidth_hz):
        self.bandwidth_hz = axes(bandwidth_hz, 'actuator bandwidth', high=1e6)
        self.lag_Nm = np.zeros(3)

    def apply(self, torque_Nm: np.ndarray, time_s: float, period_s: float) -> np.ndarray:
        # math.exp per axis: numpy's vectorised exp may round otherwise on AVX-512.
        a = np.array([math.exp(-2.0 * math.pi * bandwidth * period_s) if bandwidth > 0.0
                      else 0.0 for bandwidth in self.bandwidth_hz.tolist()])
        self.lag_Nm = a * self.lag_Nm + (1.0 - a) * torque_Nm
        return self.lag_Nm


class Saturation:
    """The one ``TorqueLimits`` as arrays, built once for the per-step clip."""

    def __init__(self, limits: torque_limit.TorqueLimits):
        if not limits.limited:
            raise ValueError('saturation needs a limit (mode none: the stage is off)')
        self.limits = limits
        self.lower_Nm = np.array(limits.lower_Nm)
        self.upper_Nm = np.array(limits.upper_Nm)

    def apply(self, torque_Nm: np.ndarray, time_s: float, period_s: float) -> np.ndarray:
        # np.clip's values, without its dispatch cost (this runs every step)
        return np.minimum(np.maximum(torque_Nm, self.lower_Nm), self.upper_Nm)


class SlewLimit:
    """The applied torque moves at most ``rate_Nmps`` per s."""

    def __init__(self, rate_Nmps: float):
        if not math.isfinite(rate_Nmps) or rate_Nmps <= 0.0:
            raise ValueError(f'torque rate limit must be a positive N m/s value, got {rate_Nmps}')
        self.rate_Nmps = rate_Nmps
        self.slewed_Nm = np.zeros(3)         # the limiter's own last output

    def apply(self, torque_Nm: np.ndarray, time_s: float, period_s: float) -> np.ndarray:
        step = self.rate_Nmps * period_s
        self.slewed_Nm = self.slewed_Nm + np.clip(torque_Nm - self.slewed_Nm, -step, step)
        return self.slewed_Nm


class Quantization:
    def __init__(self, quantum_Nm):
        self.quantum_Nm = axes(quantum_Nm, 'actuator quantum', high=1e9)
        self.divisor_Nm = np.where(self.quantum_Nm > 0.0, self.quantum_Nm, 1.0)

    def apply(self, torque_Nm: np.ndarray, time_s: float, period_s: float) -> np.ndarray:
        return np.where(self.quantum_Nm > 0.0,
                        np.round(torque_Nm / self.divisor_Nm) * self.divisor_Nm, torque_Nm)


# The largest factor on the torque: above 1 an actuator stronger than the law's model, so
# the upper gain margin measured at the plant input (docs/margins.md) has a simulated edge
# to stand beside; 10 (+20 dB) is well past the 6 dB requirement.
MAX_EFFECTIVENESS = 10.0


class EffectivenessLoss:
    def __init__(self, effectiveness, time_s):
        self.effectiveness = axes(effectiveness, 'actuator effectiveness', 0.0,
                                  MAX_EFFECTIVENESS)
        self.time_s = axes(time_s, 'effectiveness loss time')

    @property
    def active(self) -> bool:
        """A factor of 1 changes no bit: such an axis needs no stage."""
        return bool(np.any(np.isfinite(self.time_s) & (self.effectiveness != 1.0)))

    def apply(self, torque_Nm: np.ndarray, time_s: float, period_s: float) -> np.ndarray:
        return np.where(time_s >= self.time_s, torque_Nm * self.effectiveness, torque_Nm)


class StuckAxis:
    def __init__(self, time_s):
        self.time_s = axes(time_s, 'stuck time')
        self.last_Nm = np.zeros(3)           # what the axis delivered last

    def apply(self, torque_Nm: np.ndarray, time_s: float, period_s: float) -> np.ndarray:
        self.last_Nm = np.where(time_s >= self.time_s, self.last_Nm, torque_Nm)
        return self.last_Nm


def _saturation(values: dict, period_s: float) -> Saturation | None:
    limits = torque_limit.of_plant(values)
    return Saturation(limits) if limits.limited else None


def _effectiveness_loss(values: dict, period_s: float) -> EffectivenessLoss | None:
    stage = EffectivenessLoss(values['actuator_effectiveness'],
                              values['actuator_effectiveness_time_s'])
    return stage if stage.active else None


def _stuck_axis(values: dict, period_s: float) -> StuckAxis | None:
    stuck = np.array(values['actuator_stuck_time_s'], dtype=float)
    return StuckAxis(np.where(stuck < 0.0, math.inf, stuck)) if np.any(stuck >= 0.0) else None


DELAY = Stage('actuator_delay', COMMANDED_TORQUE, (
    ParameterSpec('actuator_delay_steps', 0, 'the command of step k acts at step k+N (zero '
                  'torque in the first N steps)', minimum=0,
                  maximum=protocol.CONTROL_LOOP_DEPTH // 4),
), lambda values, _: (CommandDelay(values['actuator_delay_steps'])
                      if values['actuator_delay_steps'] else None))

LAG = Stage('actuator_lag', COMMANDED_TORQUE, (
    per_axis_row('actuator_bandwidth_hz', 0.0, 'first-order actuator lag: bandwidth, Hz (0: '
                 'ideal); y_k = a y_(k-1) + (1 - a) u_k, a = exp(-2 pi f T)', 1.0e4),
), lambda values, _: (FirstOrderLag(values['actuator_bandwidth_hz'])
                      if np.any(values['actuator_bandwidth_hz']) else None))

SATURATION = Stage('saturation', APPLIED_TORQUE, (
    ParameterSpec('torque_limit_mode', torque_limit.SYMMETRIC, 'actuator limit: none, '
                  'symmetric (|u_i| <= torque_limit_Nm), asymmetric (lower..upper)',
                  choices=torque_limit.MODES),
    ParameterSpec('torque_limit_Nm', [TORQUE_LIMIT_NM] * 3, 'per-axis upper limit (roll, '
                  'pitch, yaw), N m (one value: every axis)', minimum=0.0, maximum=1.0e9, length=3,
                  broadcast=True),
    ParameterSpec('torque_limit_lower_Nm', [-TORQUE_LIMIT_NM] * 3, 'asymmetric mode: per-axis '
                  'lower limit, N m (one value: every axis)', minimum=-1.0e9, maximum=0.0,
                  length=3, broadcast=True),
), _saturation)

SLEW_LIMIT = Stage('slew_limit', APPLIED_TORQUE, (
    ParameterSpec('torque_rate_limit_Nmps', 0.0, 'actuator slew-rate limit per axis, N m/s '
                  '(0: none)', minimum=0.0, maximum=1.0e12),
), lambda values, _: (SlewLimit(values['torque_rate_limit_Nmps'])
                      if values['torque_rate_limit_Nmps'] > 0.0 else None))

QUANTIZATION = Stage('actuator_quantization', APPLIED_TORQUE, (
    per_axis_row('actuator_quantum_Nm', 0.0, 'actuator torque quantization step, N m (0: '
                 'none)', 1.0e7),
), lambda values, _: (Quantization(values['actuator_quantum_Nm'])
                      if np.any(values['actuator_quantum_Nm']) else None))

EFFECTIVENESS_LOSS = Stage('effectiveness_loss', APPLIED_TORQUE, (
    per_axis_row('actuator_effectiveness', 1.0, 'loss (< 1) or excess (> 1, at most '
                 f'{MAX_EFFECTIVENESS:g}: the upper gain margin\'s edge) of effectiveness: the '
                 'factor on the torque from actuator_effectiveness_time_s on (1: none)',
                 MAX_EFFECTIVENESS),
    per_axis_row('actuator_effectiveness_time_s', 0.0, 'when the loss of effectiveness '
                 'begins, s', 1.0e5),
), _effectiveness_loss)

STUCK_AXIS = Stage('stuck_axis', APPLIED_TORQUE, (
    per_axis_row('actuator_stuck_time_s', -1.0, 'from this time on the axis holds the torque '
                 'it delivered last, s (< 0: never)', 1.0e5, -1.0),
), _stuck_axis)
