"""The plant's non-ideal pipeline built for a test, and a symmetric limit (no ROS).

What the tests need of ``rlv_plant.non_ideal`` beyond the product: a pipeline from the
plant table's defaults with a few rows changed (validated as the node validates them),
and the symmetric ``TorqueLimits`` of one value.
"""

from __future__ import annotations

import numpy as np

from rlv_common import torque_limit
from rlv_common.params import validate_values
from rlv_plant import non_ideal
from rlv_plant.plant_parameters import PARAMETERS

PERIOD_S = 0.01


def pipeline(period_s: float = PERIOD_S, **plant) -> non_ideal.NonIdealities:
    """The pipeline of the plant's parameters: the table's defaults, ``plant`` over them."""
    return non_ideal.build(validate_values(PARAMETERS, plant, 'plant'), period_s)


def symmetric_limit(limit_Nm: float) -> torque_limit.TorqueLimits:
    """|u_i| <= ``limit_Nm`` on every axis."""
    return torque_limit.resolve(torque_limit.SYMMETRIC, [limit_Nm] * 3)


def run_torques(chain: non_ideal.NonIdealities, commands, period_s: float = PERIOD_S):
    """The applied torque of each step for ``commands`` (step k starts at k T)."""
    return np.array([chain.applied_torque(u, k * period_s, period_s)
                     for k, u in enumerate(commands)])
