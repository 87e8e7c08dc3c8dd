"""Plant node: owns simulation time; translates messages and timers for the plant's stepping.

``rlv_plant.stepper.LockstepStepper`` steps the pure ``rlv_plant.plant_model.PlantModel``
and applies its non-idealities (protocol: docs/design.md, section 4 "Lockstep protocol");
parameters: ``rlv_plant.plant_parameters``; the messages of a step:
``rlv_plant.plant_messages``; the peers waited for before step 0: ``rlv_plant.startup_wait``.
"""

from __future__ import annotations

import time

from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from std_msgs.msg import String

from rlv_common import cdr, contract, status_file
from rlv_common.controller_seat import SEAT_SETTLE_S, seat_nodes, seat_problems
from rlv_common.lockstep import StartupGate, period_ns_from_rate
from rlv_common.node_runtime import main_for
from rlv_common.params import ConfigurationError, declare_and_read, reject_undeclared
from rlv_common.peer import flush_publishers, reader_nodes
from rlv_common.ros_qos import profile
from rlv_plant import plant_messages
from rlv_plant.plant_parameters import PARAMETERS, node_plant_model, ready_line
from rlv_plant.startup_wait import StartupWait
from rlv_plant.stepper import OK, LockstepStepper, StepperConfig


class PlantNode(Node):
    """Implements ``rlv_plant.stepper.PlantOutput`` on ROS publishers and timers."""

    finished = property(lambda self: self.stepper.released(time.monotonic(),
                                                           self.recorder_connected))
    exit_code = property(lambda self: self.stepper.exit_code)
    end_reason = property(lambda self: self.stepper.end_reason)
    counters = property(lambda self: self.stepper.counters)
    step = property(lambda self: self.stepper.step)
    period_s = property(lambda self: self.stepper.period_s)

    def __init__(self, **node_kwargs):
        super().__init__('plant', **node_kwargs)
        values = declare_and_read(self, PARAMETERS)
        reject_undeclared(self)
        self.model = node_plant_model(values, self.get_logger().warning)
        try:
            period_ns = period_ns_from_rate(values['control_rate_hz'])
        except ValueError as error:
            raise ConfigurationError(str(error)) from None
        status_file.update('plant', **{status_file.EFFECTIVE_PARAMETERS: values})
        active_roles = (contract.PLANT,) + tuple(values['lockstep_peers'])
        self.published = {topic.name: 0 for topic in contract.PLANT_OUTPUTS}
        self.publishers_by_topic = {
            topic: self.create_publisher(topic.msg_type, topic.name, profile(topic.qos))
            for topic in contract.PLANT_OUTPUTS}
        self.status_publisher = self.create_publisher(
            contract.PLANT_STATUS.msg_type, contract.PLANT_STATUS.name,
            profile(contract.PLANT_STATUS.qos))
        # Control-loop messages travel as CDR bytes, packed by the contract's codecs.
        self.torque_subscription = self.subscribe_raw(
            contract.TORQUE_COMMAND, lambda data, now: self.stepper.on_torque_command(
                *contract.TORQUE_COMMAND.codec.decode(data), now,
                frame_ok=cdr.has_frame_id(data, contract.BODY_FRAME_ID)))
        subscriptions = {contract.TORQUE_COMMAND: self.torque_subscription}
        # Always: a recorder that is not required may still join before step 0.
        subscriptions[contract.RECORDER_ACK] = self.subscribe_raw(
            contract.RECORDER_ACK, lambda data, now: self.stepper.on_recorder_ack(
                contract.RECORDER_ACK.codec.decode(data), now))
        if contract.GUIDANCE in active_roles:
            self.subscribe_raw(contract.GUIDANCE_COMMAND, lambda data, _: (
                self.stepper.on_guidance_command(contract.GUIDANCE_COMMAND.codec.decode(data)[0])))
        self.holding_reported = False
        self.create_subscription(String, contract.LOCKSTEP_READY.name, self.on_ready,
                                 profile(contract.LOCKSTEP_READY.qos))
        self.gate = StartupGate(contract.PLANT, active_roles, self.publishers_by_topic,
                                subscriptions,
                                graph_readers=lambda name: reader_nodes(self, name))
        self.wall_clock = RosClock(clock_type=ClockType.STEADY_TIME)
        self.created_wall_s = time.monotonic()
        self.startup = StartupWait(active_roles, self.created_wall_s, SEAT_SETTLE_S)
        self.stepper = LockstepStepper(self.model, self, StepperConfig.from_values(values),
                                       period_ns, self.created_wall_s)
        self.stepper.wait_for_peers(time.monotonic())
        self.notices = status_file.PeerLossNotices(status_file.status_directory())
        self.heartbeat = status_file.Heartbeat('plant')
        self.watchdog = self.create_timer(0.05, self.on_watchdog, clock=self.wall_clock)
        self.get_logger().info(ready_line(values, self.stepper.final_step, self.model))

    def on_ready(self, msg: String) -> None:
        self.startup.announce(msg.data)
        if msg.data == contract.RECORDER:
            self.stepper.on_recorder_ready()

    def subscribe_raw(self, topic, callback):
        """Subscribe to the CDR bytes of ``topic``; ``callback(data, wall_now_s)``. Bytes
        that are not the topic's CDR (a raw publisher outside the bench) are counted."""
        def on_bytes(data):
            try:
                callback(data, time.monotonic())
            except cdr.CdrError:
                self.stepper.on_malformed_message()
        return self.create_subscription(topic.msg_type, topic.name, on_bytes,
                                        profile(topic.subscription_qos), raw=True)

    def recorder_connected(self) -> bool:
        # Only a recorder reads the applied torque (docs/design.md, topic contract).
        return self.publishers_by_topic[contract.APPLIED_TORQUE].get_subscription_count() > 0

    def on_watchdog(self) -> None:
        self.heartbeat.beat(time.monotonic())
        if self.stepper.finished and not self.holding_reported and not self.finished:
            # The end is reported; the process stays until the recorder holds the whole run.
            self.holding_reported = True
            status_file.update('plant', holding_for='the recorder to confirm the whole run')
        self.check_peer_notices()
        self.stepper.watchdog(time.monotonic(), self.pending_peers)

    def pending_peers(self) -> tuple[list, list, list]:
        """``StartupWait.pending`` on what the graph shows now."""
        names = self.get_node_names()
        # Its acknowledgement publisher is ours alone (any tool may read the applied torque).
        recorder_seen = (contract.RECORDER in names
                         or self.count_publishers(contract.RECORDER_ACK.name) > 0)
        state_publishers = {topic: self.publishers_by_topic[topic]
                            for topic in (contract.ATTITUDE, contract.BODY_RATE)}
        return self.startup.pending(
            time.monotonic(), names, recorder_seen,
            lambda: seat_problems(self, state_publishers, self.torque_subscription),
            lambda: bool(seat_nodes(self)), self.gate.unmatched())

    def on_timer(self) -> None:
        self.check_peer_notices()
        self.stepper.on_timer(time.monotonic())

    def check_peer_notices(self) -> None:
        """Peers the runner saw die (rlv_common.status_file.PeerLossNotices)."""
        for role, reason in self.notices.poll():
            self.stepper.peer_died(role, reason, time.monotonic())

    def status_values(self) -> dict:
        return self.stepper.status_values(time.monotonic())

    # ------------------------------------------------------- PlantOutput
    def start_timer(self, period_s: float) -> None:
        self.create_timer(period_s, self.on_timer, clock=self.wall_clock)

    def publish_state(self, time_ns: int, measured, trajectory: bool) -> None:
        self.publish(plant_messages.state_messages(self.model, time_ns, measured, trajectory))

    def publish_step_torques(self, time_ns: int, applied, disturbance) -> None:
        self.publish(plant_messages.step_torque_messages(self.model, time_ns, applied,
                                                         disturbance))

    def publish(self, messages) -> None:
        for topic, message in messages:
            self.publishers_by_topic[topic].publish(message)
            self.published[topic.name] += 1

    def status(self, level: int, message: str, values: dict) -> None:
        self.status_publisher.publish(plant_messages.status_message(level, message, values,
                                                                    hardware_id='sil'))
        status_file.update('plant', message=message, level=level, **values)

    def log(self, level: int, text: str) -> None:
        if level == OK:     # two call sites: an rclpy logger call keeps its severity
            self.get_logger().info(text)
        else:
            self.get_logger().error(text)

    def progress(self, sim_time_s: float, final_time_s: float, stepping_wall_s: float,
                 rtf: float, recorder_lag_steps: int) -> None:
        self.get_logger().info(f'progress t={sim_time_s:.2f}/{final_time_s:.2f} s '
                               f'wall={stepping_wall_s:.2f} s rtf={rtf:.2f}')
        status_file.update('plant', sim_time_s=sim_time_s, final_time_s=final_time_s,
                           stepping_wall_s=stepping_wall_s, rtf=rtf,
                           recorder_lag_steps=recorder_lag_steps)

    # ------------------------------------------------------- the end
    def on_signal(self) -> None:
        self.stepper.interrupt('interrupted by signal', time.monotonic())

    def close(self) -> None:
        self.stepper.interrupt('interrupted', time.monotonic())     # no-op once finished
        # Let the final status and last samples reach the readers before the process exits.
        # A recorder that confirmed the whole run holds them: then only the other readers
        # (the peers, who leave once they have the final status) are waited for.
        recorder_served = self.stepper.recorder_holds_whole_run()
        flush_publishers(self, served=lambda publisher: recorder_served and all(
            reader.node_name == contract.RECORDER
            for reader in self.get_subscriptions_info_by_topic(publisher.topic_name)))


main = main_for(PlantNode, 'plant')

if __name__ == '__main__':
    main()
