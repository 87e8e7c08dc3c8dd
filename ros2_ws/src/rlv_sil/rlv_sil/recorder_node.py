"""Recorder node: writes every contract topic of a run to MCAP, losslessly.

It is a lockstep peer: it announces readiness only when all its subscriptions
are matched, and it acknowledges the applied-torque stamps it has written (the
last message the plant publishes for a step) every ``ack_every_steps`` steps on
``/rlv/recorder/ack``; the plant never runs more
than its ``recorder_window_steps`` ahead. When the plant reports the end of
the run (with its per-topic published counts) the recorder waits until it
holds that many messages of each topic, then finalises the file.
"""

from __future__ import annotations

import fnmatch
import time

from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from rlv_common import cdr, contract
from rlv_common.messages import message_class
from rlv_common.node_runtime import EXIT_OK, EXIT_RUN_FAILED, main_for
from rlv_common.params import (ConfigurationError, ParameterSpec, declare_and_read,
                               reject_undeclared)
from rlv_common.peer import PEER_PARAMETERS, LockstepPeer
from rlv_sil.bag_writer import BagWriter, qos_metadata_yaml

PARAMETERS = PEER_PARAMETERS + (
    ParameterSpec('output_dir', '', 'run directory to write (created); required'),
    ParameterSpec('bag_name', 'run', 'file name of the .mcap inside output_dir'),
    ParameterSpec('compression', 'zstd', 'chunk compression', choices=('zstd', 'lz4', 'none')),
    ParameterSpec('chunk_size_bytes', 262144, 'MCAP chunk size; a kill -9 loses at most the '
                  'open chunk', 1024, 64 * 1024 * 1024),
    ParameterSpec('ack_every_steps', 10, 'acknowledge progress to the plant every N steps',
                  1, contract.CONTROL_LOOP_DEPTH // 4),
    ParameterSpec('extra_topics', '', 'also record topics matching these comma-separated '
                  "glob patterns (e.g. '/rlv/*,/tf'); found by graph discovery every second"),
    ParameterSpec('finish_timeout_s', 10.0, 'wall time to wait for the last messages after '
                  'the plant reported the end', 0.1, 600.0),
)

EXTRA_TOPIC_QOS = QoSProfile(depth=contract.CONTROL_LOOP_DEPTH,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)

# Messages whose CDR payload starts with a builtin_interfaces/Time (a Header or
# the Clock): their publish time is that stamp, read without deserialising.
_NO_STAMP_TYPES = {'diagnostic_msgs/msg/DiagnosticStatus'}


def _history_name(qos) -> str:
    return qos.history.name.lower()


def qos_yaml_for(topic: contract.Topic) -> str:
    return qos_metadata_yaml(_history_name(topic.qos), topic.qos.depth,
                             topic.qos.reliability.name.lower(), topic.qos.durability.name.lower())


class RecorderNode(LockstepPeer, Node):
    def __init__(self, **node_kwargs):
        super().__init__('recorder', **node_kwargs)
        values = declare_and_read(self, PARAMETERS)
        reject_undeclared(self)
        if not values['output_dir']:
            raise ConfigurationError("parameter 'output_dir' is required (the run directory)")
        self.values = values
        try:
            self.bag = BagWriter(values['output_dir'], values['bag_name'],
                                 values['chunk_size_bytes'], values['compression'])
        except OSError as error:
            raise ConfigurationError(f"parameter 'output_dir': cannot write "
                                     f"{values['output_dir']}: {error}") from None
        self.ack_publisher = self.create_publisher(Clock, contract.RECORDER_ACK.name,
                                                   contract.RECORDER_ACK.qos)
        subscriptions = {}
        for topic in contract.RECORDED_TOPICS:
            channel = self.bag.add_channel(topic.name, topic.type_name, qos_yaml_for(topic))
            subscriptions[topic] = self.create_subscription(
                topic.msg_type, topic.name, self.make_callback(topic, channel), topic.qos,
                raw=True)
        self.step_end_channel = self.bag.channels[contract.APPLIED_TORQUE.name]
        self.expected_counts: dict[str, int] | None = None
        self.end_deadline_wall_s = None
        # Diagnostics are optional (publish_diagnostics: false): not needed to start. When
        # they exist, the controller's own gate waits until they reach the recorder.
        required = {topic: subscription for topic, subscription in subscriptions.items()
                    if topic not in contract.CONTROLLER_DIAGNOSTICS.values()}
        self.setup_peer(contract.RECORDER, values, {contract.RECORDER_ACK: self.ack_publisher},
                        required)
        self.extra_patterns = [pattern.strip() for pattern in values['extra_topics'].split(',')
                               if pattern.strip()]
        self.extra_subscriptions = {}
        if self.extra_patterns:
            self.discover_extra_topics()
            self.create_timer(1.0, self.discover_extra_topics,
                              clock=RosClock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'recording {len(subscriptions)} topics to {self.bag.path}')

    def discover_extra_topics(self) -> None:
        """Subscribe (raw) to new topics matching ``extra_topics``."""
        for name, types in self.get_topic_names_and_types():
            if name in self.bag.channels or not any(
                    fnmatch.fnmatchcase(name, pattern) for pattern in self.extra_patterns):
                continue
            type_name = types[0]
            try:
                message_type = message_class(type_name)
                channel = self.bag.add_channel(name, type_name, qos_metadata_yaml(
                    'keep_last', contract.CONTROL_LOOP_DEPTH, 'reliable', 'volatile'))
            except (ImportError, AttributeError, OSError, ValueError) as error:
                self.get_logger().warning(f'cannot record {name} ({type_name}): {error}')
                continue
            fields = list(message_type.get_fields_and_field_types().items())
            stamped = bool(fields) and fields[0][1] in ('std_msgs/Header',
                                                        'builtin_interfaces/Time')
            # Volatile: compatible with any publisher (a transient-local reader is not).
            self.extra_subscriptions[name] = self.create_subscription(
                message_type, name, self.make_raw_callback(channel, stamped),
                EXTRA_TOPIC_QOS, raw=True)
            self.get_logger().info(f'recording extra topic {name} ({type_name})')

    def make_raw_callback(self, channel, stamped: bool):
        def on_message(data: bytes) -> None:
            if self.bag.closed:
                return
            log_time_ns = time.time_ns()
            publish_time_ns = log_time_ns
            if stamped:
                publish_time_ns = cdr.unpack_stamp_ns(data)
            self.bag.write(channel, data, log_time_ns, publish_time_ns)
        return on_message

    def make_callback(self, topic: contract.Topic, channel):
        stamped = topic.type_name not in _NO_STAMP_TYPES
        is_step_end = topic is contract.APPLIED_TORQUE
        plant_driven = contract.publisher_role(topic) == contract.PLANT if (
            topic in contract.TOPOLOGY) else False
        ack_every = self.values['ack_every_steps']

        def on_message(data: bytes) -> None:
            if self.bag.closed:
                return
            log_time_ns = time.time_ns()
            if stamped:
                publish_time_ns = cdr.unpack_stamp_ns(data)
            else:
                publish_time_ns = log_time_ns
            self.bag.write(channel, data, log_time_ns, publish_time_ns)
            if plant_driven:
                self.note_plant_alive()
            if is_step_end and channel.count % ack_every == 0:
                self.acknowledge(publish_time_ns)
        return on_message

    def acknowledge(self, stamp_ns: int) -> None:
        self.ack_publisher.publish(Clock(clock=contract.stamp_from_ns(stamp_ns)))

    # ----------------------------------------------------------------- the end
    def on_run_end(self, status) -> None:
        values = {item.key: item.value for item in status.values}
        expected = {key.split(':', 1)[1]: int(value) for key, value in values.items()
                    if key.startswith('published:')}
        steps = int(values.get('steps', 0))
        # What the plant received of its peers' topics, the recorder must hold too.
        expected[contract.TORQUE_COMMAND.name] = int(values.get('torque_commands_received', 0))
        expected[contract.GUIDANCE_COMMAND.name] = int(values.get('guidance_commands_received', 0))
        self.expected_counts = expected
        self.end_deadline_wall_s = time.monotonic() + self.values['finish_timeout_s']
        # Unblock a plant that might be waiting on the window while it ends.
        if self.step_end_channel.count:
            self.acknowledge(steps * int(values.get('period_ns', 0)))
        # Wall-clock timer: simulated time stops with the plant.
        self.create_timer(0.02, self.check_complete,
                          clock=RosClock(clock_type=ClockType.STEADY_TIME))

    def missing_counts(self) -> dict[str, tuple[int, int]]:
        missing = {}
        for topic_name, count in (self.expected_counts or {}).items():
            have = self.bag.channels[topic_name].count if topic_name in self.bag.channels else 0
            if have < count:
                missing[topic_name] = (have, count)
        return missing

    def check_complete(self) -> None:
        if self.finished:
            return
        missing = self.missing_counts()
        if not missing:
            self.end_peer(EXIT_OK, f'run recorded completely ({self.total()} messages)')
        elif time.monotonic() > self.end_deadline_wall_s:
            detail = ', '.join(f'{name} {have}/{count}' for name, (have, count) in missing.items())
            self.end_peer(EXIT_RUN_FAILED, f'messages lost: {detail}')

    def total(self) -> int:
        return sum(info.count for info in self.bag.channels.values())

    def on_signal(self) -> None:
        """Interrupted: stop, but the runtime drains what already arrived (work_done)."""
        self.finished = True

    def work_done(self) -> int:
        return self.total()

    def close(self) -> None:
        self.bag.close()
        counts = ' '.join(f'{info.topic}={info.count}' for info in self.bag.channels.values()
                          if info.count)
        self.get_logger().info(f'finalised {self.bag.path}: {counts}')
        super().close()


main = main_for(RecorderNode, 'recorder')

if __name__ == '__main__':
    main()
