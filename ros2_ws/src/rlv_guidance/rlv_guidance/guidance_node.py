"""Guidance node: replays a command profile, one command per plant step.

On every ``/clock`` tick t_k it publishes ``/rlv/guidance/command`` stamped
t_k with the profile's [alpha_c, beta_c, sigma_c] at t_k (rad). The replay is
open loop, so with ``command_lead_steps`` = L > 0 it publishes the commands up
to t_k + L periods instead: the controller (which keeps commands by stamp) then
holds the command of a step before its state arrives, and the guidance hop
leaves the lockstep cycle's critical path. Each stamp goes out once, none
past the run's last step (``duration_s``); the command of t_k itself is
always sent, whatever the period. Its parameters are
``rlv_guidance.guidance_parameters`` (no rclpy import).
"""

from __future__ import annotations

import time

from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node

from rlv_common import contract
from rlv_common.lockstep import period_ns_from_rate
from rlv_common.node_runtime import main_for
from rlv_common.params import ConfigurationError, declare_and_read, reject_undeclared
from rlv_common.peer import LockstepPeer
from rlv_common.ros_qos import profile
from rlv_guidance.command_profile import (
    ProfileError,
    load_profile,
    resolve_profile_path,
)
from rlv_guidance.guidance_parameters import PARAMETERS

# Past this (wall time from the first clock), the first command goes out anyway.
READER_SETTLE_LIMIT_S = 5.0


class GuidanceNode(LockstepPeer, Node):
    def __init__(self, **node_kwargs):
        super().__init__('guidance', **node_kwargs)
        values = declare_and_read(self, PARAMETERS)
        reject_undeclared(self)
        try:
            self.profile = load_profile(resolve_profile_path(values['profile_file']))
        except ProfileError as error:
            raise ConfigurationError(str(error)) from None
        try:
            self.period_ns = period_ns_from_rate(values['control_rate_hz'])
        except ValueError as error:
            raise ConfigurationError(str(error)) from None
        self.lead_steps = values['command_lead_steps']
        self.last_step_ns = round(values['duration_s'] * 1e9 / self.period_ns) * self.period_ns
        self.sent_ahead_ns: set[int] = set()     # stamps later than the last clock, sent
        self.settled = False                     # every reader of the command matched
        self.first_clock_wall_s = None
        self.deferred_clock = None
        self.deferred_timer = None
        self.command_publisher = self.create_publisher(
            contract.GUIDANCE_COMMAND.msg_type, contract.GUIDANCE_COMMAND.name,
            profile(contract.GUIDANCE_COMMAND.qos))
        clock_subscription = self.create_subscription(
            contract.CLOCK.msg_type, contract.CLOCK.name, self.on_clock,
            profile(contract.CLOCK.qos), raw=True)
        self.setup_peer(contract.GUIDANCE, values,
                        {contract.GUIDANCE_COMMAND: self.command_publisher},
                        {contract.CLOCK: clock_subscription})
        self.get_logger().info(f'guidance profile {self.profile.source}: '
                               f'{len(self.profile.time_s)} samples, '
                               f'{self.profile.duration_s:.2f} s')

    def on_clock(self, data: bytes) -> None:
        self.note_plant_alive()
        if not self.readers_settled():
            self.deferred_clock = data          # published once every reader is matched
            return
        time_ns = contract.CLOCK.codec.decode(data)
        if time_ns not in self.sent_ahead_ns:
            self.publish_command(time_ns)
        self.sent_ahead_ns = {ns for ns in self.sent_ahead_ns if ns > time_ns}
        for lead in range(1, self.lead_steps + 1):
            stamp_ns = time_ns + lead * self.period_ns
            if stamp_ns <= self.last_step_ns and stamp_ns not in self.sent_ahead_ns:
                self.publish_command(stamp_ns)
                self.sent_ahead_ns.add(stamp_ns)

    def readers_settled(self) -> bool:
        """Before the first command: every reader of the run (the plant, the controller,
        a recorder in graph_roles) and every reader the graph shows is matched. Our readers
        get the commands from the writer's history anyway; a controller on ROS default QoS
        (volatile, docs/interface.md) would lose what was written before it matched."""
        if self.settled:
            return True
        needed = max(contract.expected_subscribers(contract.GUIDANCE_COMMAND,
                                                   self.peer_values['graph_roles']),
                     len(self.get_subscriptions_info_by_topic(
                         contract.GUIDANCE_COMMAND.name)))
        waited_s = time.monotonic() - (self.first_clock_wall_s or time.monotonic())
        if self.first_clock_wall_s is None:
            self.first_clock_wall_s = time.monotonic()
        if self.command_publisher.get_subscription_count() >= needed or (
                waited_s > READER_SETTLE_LIMIT_S):
            self.settled = True
            if self.deferred_timer is not None:
                self.deferred_timer.cancel()
            return True
        if self.deferred_timer is None:
            self.deferred_timer = self.create_timer(   # wall time: sim time waits for us
                0.005, self.publish_deferred, clock=RosClock(clock_type=ClockType.STEADY_TIME))
        return False

    def publish_deferred(self) -> None:
        if self.deferred_clock is not None and self.readers_settled():
            data, self.deferred_clock = self.deferred_clock, None
            self.on_clock(data)

    def publish_command(self, stamp_ns: int) -> None:
        command = self.profile.command_at(stamp_ns * 1e-9)
        self.command_publisher.publish(
            contract.GUIDANCE_COMMAND.codec.encode(stamp_ns, *command.tolist()))


main = main_for(GuidanceNode, 'guidance')

if __name__ == '__main__':
    main()
