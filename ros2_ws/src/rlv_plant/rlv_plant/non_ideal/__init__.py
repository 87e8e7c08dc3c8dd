"""The plant's non-idealities: one pipeline of named stages, in one room (no ROS).

docs/design.md §5, "Non-idealities" (and "Adding a non-ideality"). ``STAGES`` is the
registry: every stage (``stage.Stage``: its name, the plant parameter rows it owns, where
it acts) in the order of operations of a step. ``build`` makes one run's
``NonIdealities`` from the plant's validated parameters: the models of the stages that are
on, which ``rlv_plant.stepper.LockstepStepper`` applies where each acts. Every stage off:
the controller sees the truth and the commanded torque acts on the body, bit for bit.

The disturbance torque and the inertia error are not stages: they act inside the
equations of motion (``rlv_plant.injections``, integrated by ``rlv_plant.plant_model``).
"""

from __future__ import annotations

import numpy as np

from rlv_plant.non_ideal import actuator, excitation, messages, sensors
from rlv_plant.non_ideal.stage import (
    APPLIED_TORQUE,
    COMMANDED_TORQUE,
    MEASURED_STATE,
    MESSAGES,
    PLACES,
    Stage,
)

# Place by place in the order of PLACES, and within a place in the order they act
# (tests/unit/test_non_ideal_pipeline.py holds it).
STAGES: tuple[Stage, ...] = (
    sensors.SENSOR_ERRORS, sensors.MEASUREMENT_DELAY,
    messages.TORQUE_DROP,
    excitation.EXCITATION, actuator.DELAY, actuator.LAG,
    actuator.SATURATION, actuator.SLEW_LIMIT, actuator.QUANTIZATION,
    actuator.EFFECTIVENESS_LOSS, actuator.STUCK_AXIS,
)
# The plant parameter table's rows the stages own (rlv_plant.plant_parameters.PARAMETERS).
PARAMETERS = tuple(row for stage in STAGES for row in stage.parameters)


class NonIdealities:
    """One run's pipeline: the models of the stages that are on, place by place, in order."""

    def __init__(self, active: tuple[tuple[Stage, object], ...] = ()):
        self.active = active
        models = {place: [model for stage, model in active if stage.acts_on == place]
                  for place in PLACES}
        self._measured_state = models[MEASURED_STATE]
        self._messages = models[MESSAGES]
        self._torque = models[COMMANDED_TORQUE] + models[APPLIED_TORQUE]
        self._excitation = next((model for stage, model in active
                                 if stage is excitation.EXCITATION), None)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(stage.name for stage, _ in self.active)

    @property
    def measures(self) -> bool:
        """Whether the controller is sent a measurement rather than the truth (the truth then
        goes out beside it, on /rlv/truth/*)."""
        return bool(self._measured_state)

    @property
    def excites(self) -> bool:
        """Whether a loop-break excitation is added at the plant input (it then goes out on
        /rlv/excitation_torque, in its window)."""
        return self._excitation is not None

    @property
    def excitation_Nm(self) -> np.ndarray | None:
        """The excitation added in the step just applied (None: none, or outside the
        window)."""
        return None if self._excitation is None else self._excitation.last_Nm

    def measurement(self, attitude_rad: np.ndarray, body_rate_radps: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
        """What the state message of this step carries (call once per step, in order)."""
        for model in self._measured_state:
            attitude_rad, body_rate_radps = model.apply(attitude_rad, body_rate_radps)
        return attitude_rad, body_rate_radps

    def lost_torque_message(self, held_command_Nm: np.ndarray) -> np.ndarray | None:
        """None: the awaited torque message arrived; else the torque its step applies
        instead (call once per awaited message)."""
        for model in self._messages:
            replacement = model.lost(held_command_Nm)
            if replacement is not None:
                return replacement
        return None

    def applied_torque(self, commanded_Nm: np.ndarray, time_s: float,
                       period_s: float) -> np.ndarray:
        """What acts on the body over the step that starts at ``time_s`` (once per step)."""
        torque = np.array(commanded_Nm, dtype=float)
        for model in self._torque:
            torque = model.apply(torque, time_s, period_s)
        return torque


def build(values: dict, period_s: float) -> NonIdealities:
    """The pipeline the plant's validated parameters ask for (``period_s``: the control
    period); ValueError for values a stage cannot take."""
    active = []
    for stage in STAGES:
        model = stage.build(values, period_s)
        if model is not None:
            active.append((stage, model))
    return NonIdealities(tuple(active))
