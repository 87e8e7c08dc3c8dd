"""The parameters every lockstep peer of the plant declares (guidance, controller,
recorder): the first rows of their tables (no rclpy import; what ``peer.LockstepPeer``
reads, docs/design.md §4).
"""

from __future__ import annotations

from rlv_common import protocol
from rlv_common.params import ParameterSpec

PEER_PARAMETERS = (
    ParameterSpec('graph_roles', list(protocol.REQUIRED_BY_DEFAULT),
                  'roles this node waits for before announcing (add recorder to make '
                  'the plant wait for a recorder too)'),
    ParameterSpec('startup_timeout_s', 30.0, 'wall time to wait for matched peers, s',
                  minimum=0.1, maximum=3600.0),
    ParameterSpec('plant_timeout_s', 15.0, 'wall time of plant silence after which this '
                  'node gives up, s', minimum=0.1, maximum=3600.0),
)
