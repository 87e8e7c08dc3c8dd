"""What happens to a message on its way to the plant: the message stages (no ROS, seeded).

docs/design.md §5, "Non-idealities". ``torque_drop``: in lockstep, the awaited torque
message is lost with probability ``torque_drop_probability``, drawn from a generator seeded
with ``torque_drop_seed`` once per awaited message; the step then applies the last command
(``torque_drop_policy`` hold) or zero, and the stepper counts it (``torque_drops``): a lost
message, not a lost peer. Realtime runs have no drops (the deadline decides there).
"""

from __future__ import annotations

import numpy as np

from rlv_common.params import ParameterSpec
from rlv_plant.non_ideal.stage import MESSAGES, Stage

DROP_POLICIES = ('hold', 'zero')


class TorqueDrop:
    def __init__(self, probability: float, policy: str, seed: int):
        if not 0.0 < probability <= 1.0 or policy not in DROP_POLICIES:
            raise ValueError(f'torque drops need a probability in (0, 1] and a policy of '
                             f'{DROP_POLICIES}, got {probability}, {policy!r}')
        self.probability, self.policy = probability, policy
        self.rng = np.random.default_rng(seed)

    def lost(self, held_command_Nm: np.ndarray) -> np.ndarray | None:
        """None: the message arrived; else the torque its step applies instead."""
        if self.rng.random() < self.probability:
            return np.zeros(3) if self.policy == 'zero' else held_command_Nm
        return None


def _torque_drop(values: dict, period_s: float) -> TorqueDrop | None:
    if values['torque_drop_probability'] <= 0.0 or values['mode'] != 'lockstep':
        return None
    return TorqueDrop(values['torque_drop_probability'], values['torque_drop_policy'],
                      values['torque_drop_seed'])


TORQUE_DROP = Stage('torque_drop', MESSAGES, (
    ParameterSpec('torque_drop_probability', 0.0, 'lockstep: probability that a torque '
                  'message is dropped (the step then holds the last applied torque, or zero '
                  'by torque_drop_policy; counted, not a lost peer)', minimum=0.0, maximum=1.0),
    ParameterSpec('torque_drop_policy', 'hold', 'what a dropped torque step applies: the last '
                  'applied torque (hold) or zero', choices=DROP_POLICIES),
    ParameterSpec('torque_drop_seed', 0, 'seed of the torque drops', minimum=0,
                  maximum=2**31 - 1),
), _torque_drop)
