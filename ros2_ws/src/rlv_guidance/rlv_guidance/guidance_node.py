"""Guidance node: replays a command profile, one command per plant step.

On every ``/clock`` tick t_k it publishes ``/rlv/guidance/command`` stamped
t_k with the profile's [alpha_c, beta_c, sigma_c] at t_k (rad).
"""

from __future__ import annotations

from rclpy.node import Node

from rlv_common import contract
from rlv_common.node_runtime import main_for
from rlv_common.params import (ConfigurationError, ParameterSpec, declare_and_read,
                               reject_undeclared)
from rlv_common.peer import PEER_PARAMETERS, LockstepPeer
from rlv_guidance.command_profile import ProfileError, load_profile, resolve_profile_path

PARAMETERS = PEER_PARAMETERS + (
    ParameterSpec('profile_file', 'reference', 'guidance CSV: a path, or the name of a profile '
                  'shipped in share/rlv_guidance/profiles (reference, long_reversals)'),
)


class GuidanceNode(LockstepPeer, Node):
    def __init__(self, **node_kwargs):
        super().__init__('guidance', **node_kwargs)
        values = declare_and_read(self, PARAMETERS)
        reject_undeclared(self)
        try:
            self.profile = load_profile(resolve_profile_path(values['profile_file']))
        except ProfileError as error:
            raise ConfigurationError(str(error)) from None
        self.command_publisher = self.create_publisher(
            contract.GUIDANCE_COMMAND.msg_type, contract.GUIDANCE_COMMAND.name,
            contract.GUIDANCE_COMMAND.qos)
        clock_subscription = self.create_subscription(
            contract.CLOCK.msg_type, contract.CLOCK.name, self.on_clock, contract.CLOCK.qos,
            raw=True)
        self.setup_peer(contract.GUIDANCE, values,
                        {contract.GUIDANCE_COMMAND: self.command_publisher},
                        {contract.CLOCK: clock_subscription})
        self.get_logger().info(f'guidance profile {self.profile.source}: '
                               f'{len(self.profile.time_s)} samples, '
                               f'{self.profile.duration_s:.2f} s')

    def on_clock(self, data: bytes) -> None:
        self.note_plant_alive()
        time_ns = contract.CLOCK.codec.decode(data)
        command = self.profile.command_at(time_ns * 1e-9)
        self.command_publisher.publish(
            contract.GUIDANCE_COMMAND.codec.encode(time_ns, *command.tolist()))


main = main_for(GuidanceNode, 'guidance')

if __name__ == '__main__':
    main()
