"""The guidance node's parameter table (no rclpy import): what the node declares and
what the scenario resolves a run with (docs/design.md §2).
"""

from __future__ import annotations

from rlv_common import protocol
from rlv_common.params import EXECUTOR, ParameterSpec
from rlv_common.peer_parameters import PEER_PARAMETERS
from rlv_common.reference_vehicle import (
    CONTROL_RATE_HZ,
    DURATION_S,
    MAX_CONTROL_RATE_HZ,
    MAX_DURATION_S,
)

PARAMETERS = PEER_PARAMETERS + (
    EXECUTOR,
    ParameterSpec('profile_file', 'reference', 'guidance CSV: a path, or the name of a profile '
                  'shipped in share/rlv_guidance/profiles (reference, long_reversals)'),
    ParameterSpec('command_lead_steps', 2, 'publish the commands of this many later steps '
                  'ahead of the state (open-loop replay; 0: answer each step)', minimum=0,
                  maximum=protocol.CONTROL_LOOP_DEPTH // 4),
    ParameterSpec('control_rate_hz', CONTROL_RATE_HZ, 'control rate in Hz (the plant\'s): the '
                  'stamps of the commands sent ahead', minimum=1.0, maximum=MAX_CONTROL_RATE_HZ),
    ParameterSpec('duration_s', DURATION_S, 'run length in s (the plant\'s): no command is sent '
                  'ahead past the last step', minimum=0.0, maximum=MAX_DURATION_S),
)
