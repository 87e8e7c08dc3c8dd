"""The controller node's parameter table (no rclpy import): the node's own rows, then
the selected law's gains (its ``PARAMETERS``, ``rlv_controller.laws``); the node
declares them, the scenario resolves a run with them (docs/design.md §2, §6).
"""

from __future__ import annotations

from rlv_common.params import EXECUTOR, ParameterSpec
from rlv_common.peer_parameters import PEER_PARAMETERS
from rlv_common.reference_vehicle import (
    CONTROL_RATE_HZ,
    MAX_CONTROL_RATE_HZ,
    NOMINAL_INERTIA_KGM2,
)
from rlv_controller.laws import DEFAULT_LAW, law_names


def node_parameters() -> tuple[ParameterSpec, ...]:
    """The node's own parameters; ``controller`` choices are the laws registered now."""
    return PEER_PARAMETERS + (
        EXECUTOR,
        ParameterSpec('controller', DEFAULT_LAW, 'control law', choices=law_names()),
        ParameterSpec('control_rate_hz', CONTROL_RATE_HZ, 'control rate in Hz (must match the '
                      'plant)', minimum=1.0, maximum=MAX_CONTROL_RATE_HZ),
        ParameterSpec('nominal_inertia_kgm2', list(NOMINAL_INERTIA_KGM2),
                      "controller's model inertia J0, row-major 3x3, kg m^2", length=9),
        ParameterSpec('publish_diagnostics', True, 'publish sliding variables, rate command, '
                      'adaptive estimates and saturation degree'),
    )
