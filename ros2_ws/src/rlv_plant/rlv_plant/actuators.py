"""What acts on the body for a commanded torque: the plant's actuator chain (no ROS).

Per axis, once per control step, in this order:

1. delay: the command of step k acts at step k + N (``actuator_delay_steps``; zero torque
   in the first N steps);
2. first-order lag of bandwidth f (``actuator_bandwidth_hz``, 0: ideal), its state updated
   once per period T by the exact discretisation for the input held over the period:
   y_k = a y_{k-1} + (1 - a) u_k with a = exp(-2 pi f T) (y_{-1} = 0), so that a fast
   actuator tends to the ideal one;
3. saturation (``torque_limit_*``);
4. slew-rate limit (``torque_rate_limit_Nmps``): |y_k - y_{k-1}| <= rate T;
5. quantization (``actuator_quantum_Nm``, 0: none);
6. loss of effectiveness (the torque times ``actuator_effectiveness`` from
   ``actuator_effectiveness_time_s`` on) and a stuck axis (from ``actuator_stuck_time_s``
   the axis holds the torque it delivered last).

Today's two injections (saturation, then slew) keep their order; the lag comes before the
saturation because it stands for the actuator's own dynamics, which the limit bounds. The
result is what ``/rlv/applied_torque`` carries. Everything off: the chain is saturation and
slew alone, as before.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from rlv_plant.injections import TorqueLimit, TorqueRateLimit


def _axes(values, name: str, low: float = 0.0, high: float = math.inf) -> np.ndarray:
    """Three per-axis values (one is broadcast) in [low, high] (a time may be inf: never)."""
    array = np.broadcast_to(np.asarray(values, dtype=float), (3,)).copy()
    if np.any(np.isnan(array)) or np.any(array < low) or np.any(array > high):
        raise ValueError(f'{name} must be in [{low}, {high}] on every axis, got {values}')
    return array


@dataclass
class ActuatorChain:
    torque_limit: TorqueLimit = field(default_factory=TorqueLimit)
    torque_rate_limit: TorqueRateLimit = field(default_factory=TorqueRateLimit)
    delay_steps: int = 0
    bandwidth_hz: np.ndarray = field(default_factory=lambda: np.zeros(3))    # 0: ideal
    quantum_Nm: np.ndarray = field(default_factory=lambda: np.zeros(3))      # 0: none
    effectiveness: np.ndarray = field(default_factory=lambda: np.ones(3))
    effectiveness_time_s: np.ndarray = field(default_factory=lambda: np.full(3, math.inf))
    stuck_time_s: np.ndarray = field(default_factory=lambda: np.full(3, math.inf))

    def __post_init__(self):
        if isinstance(self.delay_steps, bool) or not isinstance(self.delay_steps, int) or (
                self.delay_steps < 0):
            raise ValueError(f'actuator delay must be a whole number of steps, got '
                             f'{self.delay_steps}')
        self.bandwidth_hz = _axes(self.bandwidth_hz, 'actuator bandwidth', high=1e6)
        self.quantum_Nm = _axes(self.quantum_Nm, 'actuator quantum', high=1e9)
        self.effectiveness = _axes(self.effectiveness, 'actuator effectiveness', 0.0, 1.0)
        self.effectiveness_time_s = _axes(self.effectiveness_time_s,
                                          'effectiveness loss time')
        self.stuck_time_s = _axes(self.stuck_time_s, 'stuck time')
        self.queue: deque = deque(np.zeros(3) for _ in range(self.delay_steps))
        self.lag_Nm = np.zeros(3)
        self.slewed_Nm = np.zeros(3)         # the slew limiter's own output
        self.last_applied_Nm = np.zeros(3)
        # Which stages act at all: a stage that cannot change a value is skipped.
        self._lagged = bool(np.any(self.bandwidth_hz > 0.0))
        self._quantized = bool(np.any(self.quantum_Nm))
        self._degrades = bool(np.any(np.isfinite(self.effectiveness_time_s)))
        self._sticks = bool(np.any(np.isfinite(self.stuck_time_s)))

    def apply(self, commanded_Nm: np.ndarray, time_s: float, period_s: float) -> np.ndarray:
        """The torque acting over the step that starts at ``time_s`` (call once per step)."""
        command = np.asarray(commanded_Nm, dtype=float)
        if self.delay_steps:
            self.queue.append(command)
            command = self.queue.popleft()
        if self._lagged:
            # math.exp per axis: numpy's vectorised exp may round otherwise on AVX-512.
            a = np.array([math.exp(-2.0 * math.pi * bandwidth * period_s) if bandwidth > 0.0
                          else 0.0 for bandwidth in self.bandwidth_hz.tolist()])
            self.lag_Nm = a * self.lag_Nm + (1.0 - a) * command
            command = self.lag_Nm
        target = self.torque_limit.apply(command)
        applied = self.slewed_Nm = self.torque_rate_limit.apply(self.slewed_Nm, target, period_s)
        if self._quantized:
            quantum = np.where(self.quantum_Nm > 0.0, self.quantum_Nm, 1.0)
            applied = np.where(self.quantum_Nm > 0.0, np.round(applied / quantum) * quantum,
                               applied)
        if self._degrades:
            applied = np.where(time_s >= self.effectiveness_time_s,
                               applied * self.effectiveness, applied)
        if self._sticks:
            applied = np.where(time_s >= self.stuck_time_s, self.last_applied_Nm, applied)
        self.last_applied_Nm = applied
        return applied
