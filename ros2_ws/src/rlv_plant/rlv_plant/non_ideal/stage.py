"""What a non-ideality declares: its name, its parameters and where it acts (no ROS).

docs/design.md §5, "Non-idealities". A ``Stage`` is a declaration: the plant parameter
table's rows it owns and a ``build`` that makes its per-run model from the validated
values (``None``: the stage is off for this run, so it costs nothing and changes no bit).
What a model must offer depends on where the stage acts:

- ``MEASURED_STATE``: ``apply(attitude_rad, body_rate_radps) -> (attitude, body_rate)``,
  once per published state, in step order;
- ``MESSAGES``: ``lost(held_command_Nm) -> None`` (the torque message arrived) or the torque
  the step applies in its place, once per awaited torque message;
- ``COMMANDED_TORQUE`` (before the actuator's limits) and ``APPLIED_TORQUE`` (the limits and
  what follows them): ``apply(torque_Nm, time_s, period_s) -> torque_Nm``, once per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from rlv_common.params import ParameterSpec

# Where a stage acts, in the order a step meets them: the state stamped t_k goes out, the
# torque message comes back, its command passes the actuator.
MEASURED_STATE = 'measured_state'         # what the controller is sent of the state
MESSAGES = 'messages'                     # the torque message on its way to the plant
COMMANDED_TORQUE = 'commanded_torque'     # the command before the actuator's limits
APPLIED_TORQUE = 'applied_torque'         # the actuator's limits and what follows them
PLACES = (MEASURED_STATE, MESSAGES, COMMANDED_TORQUE, APPLIED_TORQUE)


@dataclass(frozen=True)
class Stage:
    name: str
    acts_on: str                              # one of PLACES
    parameters: tuple[ParameterSpec, ...]     # the rows of the plant's table it owns
    build: Callable[[dict, float], object]    # (values, period_s) -> its model, or None: off

    def __post_init__(self):
        if self.acts_on not in PLACES:
            raise ValueError(f'stage {self.name!r}: acts_on must be one of {PLACES}, got '
                             f'{self.acts_on!r}')


def per_axis_row(name: str, default: float, description: str, maximum: float,
                 minimum: float = 0.0) -> ParameterSpec:
    """A per-axis row of the plant's table (one value stands for every axis)."""
    return ParameterSpec(name, [default] * 3, f'{description} (per axis; one value: every '
                         f'axis)', minimum=minimum, maximum=maximum, length=3, broadcast=True)


def axes(values, name: str, low: float = 0.0, high: float = math.inf) -> np.ndarray:
    """Three per-axis values (one is broadcast) in [low, high] (a time may be inf: never)."""
    array = np.broadcast_to(np.asarray(values, dtype=float), (3,)).copy()
    if np.any(np.isnan(array)) or np.any(array < low) or np.any(array > high):
        raise ValueError(f'{name} must be in [{low}, {high}] on every axis, got {values}')
    return array


def whole_steps(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f'{name} must be a whole number of steps, got {value}')
    return value
