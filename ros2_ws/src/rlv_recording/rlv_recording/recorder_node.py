"""Recorder node: writes every contract topic of a run to a rosbag2 bag directory, losslessly.

The bag is what ``ros2 bag record -s mcap --use-sim-time`` writes (``rlv_recording.bag_writer``,
docs/design.md §9): log time = simulated time (for a stamped control-loop message its
step's, the header stamp: in lockstep that is the time of receipt, and reading it off the
``/clock`` topic would race it; for the rest the latest ``/clock`` received), publish time =
the DDS source timestamp (the publisher's wall clock), QoS and type hashes as the graph
reports the publishers.

It is a lockstep peer: it announces readiness only when all its subscriptions
are matched, and it acknowledges the applied-torque stamps it has written (the
last message the plant publishes for a step) every ``ack_every_steps`` steps on
``/rlv/recorder/ack``. Announced before step 0 it is in the plant's window (the plant never
runs more than ``recorder_window_steps`` ahead) and records the run completely; started
later it records from where it joined, and the bag's ``custom_data`` says so. When the
plant reports the end of the run (with its per-topic published counts) the recorder waits
until it holds that many messages of each topic, then finalises the bag. Its parameters
are ``rlv_recording.recorder_parameters`` (no rclpy import).
"""

from __future__ import annotations

import datetime
import fnmatch
import os
import signal
import threading
import time

from rclpy.callback_groups import CallbackGroup
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from rlv_common import cdr, contract, status_file
from rlv_common.controller_seat import SEAT_SETTLE_S
from rlv_common.exit_codes import EXIT_FAILED, EXIT_OK
from rlv_common.messages import message_class
from rlv_common.node_runtime import main_for
from rlv_common.params import ConfigurationError, declare_and_read, reject_undeclared
from rlv_common.peer import LockstepPeer
from rlv_common.ros_qos import profile
from rlv_recording.bag_format import offered_qos_map
from rlv_recording.bag_writer import BagWriteError, BagWriter
from rlv_recording.live import LiveError, LiveServer
from rlv_recording.message_definitions import type_description_hash
from rlv_recording.recorder_parameters import PARAMETERS

# A recorder that joined after step 0 cannot know which messages it can still get: it
# finalises once nothing new arrived for this long after the end.
LATE_JOINER_QUIET_S = 1.0
POLL_TAKE_LIMIT = contract.CONTROL_LOOP_DEPTH   # messages of one topic per poll, at most

EXTRA_TOPIC_QOS = QoSProfile(depth=contract.CONTROL_LOOP_DEPTH,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
# Topics the controller under test publishes: any controller node may sit in the seat
# (docs/interface.md), so their readers take the offered QoS, as rosbag2's recorder does.
CONTROLLER_TOPICS = tuple(topic for topic in contract.RECORDED_TOPICS
                          if topic in contract.TOPOLOGY
                          and contract.publisher_role(topic) == contract.CONTROLLER)


def adapted_qos(offered) -> QoSProfile:
    """The reader QoS every offered writer QoS matches, with the highest service: transient
    local if every writer offers it (late samples still arrive), reliable if every one is."""
    transient = all(qos.durability == DurabilityPolicy.TRANSIENT_LOCAL for qos in offered)
    reliable = all(qos.reliability == ReliabilityPolicy.RELIABLE for qos in offered)
    return QoSProfile(
        depth=contract.CONTROL_LOOP_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient
                    else DurabilityPolicy.VOLATILE))


class Unsubscribed:
    """Stands for a controller topic's reader until a writer is discovered."""

    def __init__(self, topic_name: str):
        self.topic_name = topic_name

    def get_publisher_count(self) -> int:
        return 0


class Settling:
    """A volatile reader of a writer we did not make, matched for the gate only once it has
    been matched for SEAT_SETTLE_S: what the writer sends before its own side of the match
    completes is lost (no history), and the writer's side is not visible from here."""

    def __init__(self, subscription):
        self.subscription = subscription
        self.topic_name = subscription.topic_name
        self.matched_since_s = None

    def get_publisher_count(self) -> int:
        count = self.subscription.get_publisher_count()
        if count < 1:
            self.matched_since_s = None
            return 0
        if self.matched_since_s is None:
            self.matched_since_s = time.monotonic()
        return count if time.monotonic() - self.matched_since_s >= SEAT_SETTLE_S else 0



def default_bag_dir() -> str:
    """``rlv_<UTC timestamp>`` in the working directory, as rosbag2's ``rosbag2_<time>``."""
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%dT%H%M%SZ')
    return os.path.abspath(f'rlv_{stamp}')


class PolledCallbackGroup(CallbackGroup):
    """Its subscriptions are never in the executor's wait set: their owner takes the
    messages itself (``RecorderNode.take_pending``)."""

    def can_execute(self, entity) -> bool:
        return False

    def beginning_execution(self, entity) -> bool:
        return False

    def ending_execution(self, entity) -> None:
        pass


class RecorderNode(LockstepPeer, Node):
    EXECUTOR = 'single'     # it honours a callback group's can_execute (PolledCallbackGroup)

    def __init__(self, **node_kwargs):
        super().__init__('recorder', **node_kwargs)
        if threading.current_thread() is threading.main_thread():
            # A file-size limit (ulimit -f) then fails the write (EFBIG) instead of
            # killing the process: the recorder can say why and keep what it wrote.
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        values = declare_and_read(self, PARAMETERS)
        reject_undeclared(self)
        self.values = values
        # The port first: a port in use is refused before the bag directory exists.
        self.live = self.start_live(values) if values['live'] else None
        bag_dir = values['output_dir'] or default_bag_dir()
        try:
            self.bag = BagWriter(bag_dir, self.describe_topic,
                                 os.environ.get('ROS_DISTRO') or 'jazzy',
                                 values['chunk_size_bytes'], values['compression'])
        except FileExistsError:
            raise ConfigurationError(f"parameter 'output_dir': {bag_dir} already exists "
                                     f"(a bag directory must be new)") from None
        except OSError as error:
            raise ConfigurationError(f"parameter 'output_dir': cannot write {bag_dir}: "
                                     f"{error}") from None
        self.sim_now_ns = 0          # the latest /clock received: the log time
        self.first_clock_ns: int | None = None
        self.ack_publisher = self.create_publisher(Clock, contract.RECORDER_ACK.name,
                                                   profile(contract.RECORDER_ACK.qos))
        subscriptions = {}
        self.polled = PolledCallbackGroup()
        self.polled_topics = []
        self.awaiting_writers = {}
        for topic in contract.RECORDED_TOPICS:
            record = self.add_topic(topic.name, topic.type_name)
            if topic in CONTROLLER_TOPICS:
                subscriptions[topic] = Unsubscribed(topic.name)
                self.awaiting_writers[topic] = record
                continue
            subscriptions[topic] = self.subscribe_polled(
                topic.msg_type, topic.name, self.make_callback(topic, record), profile(topic.qos))
        self.create_timer(values['poll_period_s'], self.take_pending,
                          clock=RosClock(clock_type=ClockType.STEADY_TIME))
        self.expected_counts: dict[str, int] | None = None
        self.in_window: bool | None = None      # known from the plant's final status
        self.end_deadline_wall_s = None
        self.last_write_wall_s = time.monotonic()
        # Diagnostics are optional (publish_diagnostics: false): not needed to start. When
        # they exist, the controller's own gate waits until they reach the recorder.
        required = {topic: subscription for topic, subscription in subscriptions.items()
                    if topic not in contract.CONTROLLER_DIAGNOSTICS.values()}
        self.setup_peer(contract.RECORDER, values, {contract.RECORDER_ACK: self.ack_publisher},
                        required)
        self.required_subscriptions = required
        self.adopt_controller_topics()
        self.adoption_timer = self.create_timer(
            0.02, self.adopt_controller_topics, clock=RosClock(clock_type=ClockType.STEADY_TIME))
        self.extra_patterns = [pattern.strip() for pattern in values['extra_topics'].split(',')
                               if pattern.strip()]
        self.extra_subscriptions = {}
        if self.extra_patterns:
            self.discover_extra_topics()
            self.create_timer(1.0, self.discover_extra_topics,
                              clock=RosClock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'recording {len(subscriptions)} topics to {self.bag.path}')

    def start_live(self, values) -> LiveServer:
        try:
            live = LiveServer(values['live_port'], name='rlv_sil recorder', topics=[
                (topic.name, topic.type_name) for topic in contract.RECORDED_TOPICS])
        except LiveError as error:
            raise ConfigurationError(f"parameter 'live_port': {error}") from None
        status_file.update(contract.RECORDER, live_url=live.url)
        self.get_logger().info(f'live view: {live.url} (Foxglove: Open connection, '
                               f'Foxglove WebSocket)')
        return live

    def add_topic(self, name: str, type_name: str):
        """The topic's bag record (and its live channel)."""
        record = self.bag.add_topic(name, type_name)
        if self.live is not None:
            self.live.add_topic(name, type_name)
        return record

    def adopt_controller_topics(self) -> None:
        """Subscribe to each controller topic once its writers are discovered, with the QoS
        they offer (adapted_qos); until then the start-up gate sees it unmatched."""
        for topic, record in list(self.awaiting_writers.items()):
            offered = [info.qos_profile for info in self.get_publishers_info_by_topic(topic.name)]
            if not offered:
                continue
            qos = adapted_qos(offered)
            subscription = self.subscribe_polled(topic.msg_type, topic.name,
                                                 self.make_callback(topic, record), qos)
            del self.awaiting_writers[topic]
            if topic in self.required_subscriptions:
                self.required_subscriptions[topic] = (
                    subscription if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
                    else Settling(subscription))
        if not self.awaiting_writers and getattr(self, 'adoption_timer', None) is not None:
            self.adoption_timer.cancel()

    def describe_topic(self, name: str, type_name: str) -> tuple[list, str]:
        """(offered QoS profiles, type hash) of ``name`` as the graph reports its publishers,
        as rosbag2's recorder takes them; the installed hash where no publisher reports one."""
        infos = self.get_publishers_info_by_topic(name)
        hashes = {str(info.topic_type_hash) for info in infos}
        type_hash = hashes.pop() if len(hashes) == 1 else ''
        return ([offered_qos_map(info.qos_profile) for info in infos],
                type_hash or type_description_hash(type_name))

    def discover_extra_topics(self) -> None:
        """Subscribe (raw) to new topics matching ``extra_topics``."""
        for name, types in self.get_topic_names_and_types():
            if name in self.bag.topics or not any(
                    fnmatch.fnmatchcase(name, pattern) for pattern in self.extra_patterns):
                continue
            type_name = types[0]
            try:
                message_type = message_class(type_name)
                record = self.add_topic(name, type_name)
            except (ImportError, AttributeError, OSError, ValueError) as error:
                self.get_logger().warning(f'cannot record {name} ({type_name}): {error}')
                continue
            # Volatile: compatible with any publisher (a transient-local reader is not).
            self.extra_subscriptions[name] = self.subscribe_polled(
                message_type, name, self.make_callback(None, record), EXTRA_TOPIC_QOS)
            self.get_logger().info(f'recording extra topic {name} ({type_name})')

    def subscribe_polled(self, message_type, name: str, on_message, qos):
        """A raw subscription the executor never waits on; ``take_pending`` reads it."""
        subscription = self.create_subscription(message_type, name, on_message, qos,
                                                raw=True, callback_group=self.polled)
        self.polled_topics.append((subscription, message_type, on_message))
        return subscription

    def take_pending(self) -> None:
        """Every recorded topic's waiting messages, in recording order (the clock first: it
        sets the log time), at most POLL_TAKE_LIMIT a topic, with the executor's own call."""
        for subscription, message_type, on_message in self.polled_topics:
            with subscription.handle:
                for _ in range(POLL_TAKE_LIMIT):
                    taken = subscription.handle.take_message(message_type, True)
                    if taken is None:
                        break
                    on_message(*taken)

    def make_callback(self, topic: contract.Topic | None, record):
        """``topic`` is None for an extra topic (no lockstep role)."""
        is_clock = topic is contract.CLOCK
        is_step_end = topic is contract.APPLIED_TORQUE
        stamped = topic is not None and isinstance(topic.codec, cdr.StampedCodec)
        plant_driven = topic in contract.TOPOLOGY and (
            contract.publisher_role(topic) == contract.PLANT)
        ack_every = self.values['ack_every_steps']
        live = self.live

        def on_message(data: bytes, info: dict) -> None:
            if self.bag.closed:
                return
            if is_clock:
                stamp_ns = contract.CLOCK.codec.decode(data)
                if self.first_clock_ns is None:
                    self.first_clock_ns = stamp_ns
                self.sim_now_ns = max(self.sim_now_ns, stamp_ns)
            log_time_ns = cdr.unpack_stamp_ns(data) if stamped else self.sim_now_ns
            try:
                self.bag.write(record, data, log_time_ns, info['source_timestamp'])
            except BagWriteError as error:
                self.disk_failed(error)
                return
            if live is not None:
                live.log(record.name, data, log_time_ns)
                if is_clock:
                    live.clock(log_time_ns)
            self.last_write_wall_s = time.monotonic()
            if plant_driven:
                self.note_plant_alive()
            if is_step_end and record.count % ack_every == 0:
                self.acknowledge(cdr.unpack_stamp_ns(data))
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
        self.in_window = values.get('recorder_in_window', '1') == '1'
        self.end_deadline_wall_s = time.monotonic() + self.values['finish_timeout_s']
        # Past the last step: "I hold the whole run", which lets the plant exit.
        self.complete_ack_ns = steps * int(values.get('period_ns', 0))
        # Wall-clock timer: simulated time stops with the plant.
        self.create_timer(0.02, self.check_complete,
                          clock=RosClock(clock_type=ClockType.STEADY_TIME))

    def missing_counts(self) -> dict[str, tuple[int, int]]:
        missing = {}
        for topic_name, count in (self.expected_counts or {}).items():
            have = self.bag.topics[topic_name].count if topic_name in self.bag.topics else 0
            if have < count:
                missing[topic_name] = (have, count)
        return missing

    def check_complete(self) -> None:
        if self.finished:
            return
        missing = self.missing_counts()
        now = time.monotonic()
        if not missing:
            if self.in_window:
                self.acknowledge(self.complete_ack_ns)
            self.end_peer(EXIT_OK, f'run recorded completely ({self.total()} messages)')
        elif not self.in_window and now - self.last_write_wall_s > LATE_JOINER_QUIET_S:
            self.end_peer(EXIT_OK, f'recorded from where it joined ({self.total()} messages; '
                                   f'missing {self.missing_text(missing)})')
        elif now > self.end_deadline_wall_s:
            self.end_peer(EXIT_FAILED, f'messages lost: {self.missing_text(missing)}')

    @staticmethod
    def missing_text(missing: dict) -> str:
        return ', '.join(f'{name} {have}/{count}' for name, (have, count) in missing.items())

    def custom_data(self) -> dict[str, str]:
        """What the bag holds, in its metadata (rosbag2's free custom_data map)."""
        data = {'rlv.joined': ('unknown' if self.in_window is None else
                               'before_start' if self.in_window else 'during_run')}
        if self.expected_counts is None:
            data['rlv.recording'] = 'interrupted'
        else:
            missing = self.missing_counts()
            data['rlv.recording'] = 'partial' if missing else 'complete'
            if missing:
                data['rlv.missing'] = self.missing_text(missing)
        if self.first_clock_ns is not None:
            data['rlv.first_clock_ns'] = str(self.first_clock_ns)
        data['rlv.interface_version'] = contract.INTERFACE_VERSION
        return data

    def total(self) -> int:
        return sum(record.count for record in self.bag.topics.values())

    def on_signal(self) -> None:
        """Interrupted: stop, but the runtime drains what already arrived (work_done)."""
        self.finished = True

    def work_done(self) -> int:
        return self.total()

    def disk_failed(self, error: BagWriteError) -> None:
        """Full disk or file-size limit: end with the reason; the plant applies its policy."""
        reason = f'recorder: {error.strerror}'
        if self.finished:           # at close: the run had ended, its file did not
            self.exit_code = EXIT_FAILED
            self.get_logger().error(reason)
            status_file.update(contract.RECORDER, message=reason, failed=True)
        else:
            self.end_peer(EXIT_FAILED, reason)

    def close(self) -> None:
        if self.live is not None:
            self.live.close()
        try:
            self.bag.close(self.custom_data())
        except BagWriteError as error:
            self.disk_failed(error)
            super().close()
            return
        counts = ' '.join(f'{record.name}={record.count}' for record in self.bag.topics.values()
                          if record.count)
        self.get_logger().info(f'finalised {self.bag.bag_dir}: {counts}')
        super().close()


main = main_for(RecorderNode, 'recorder')

if __name__ == '__main__':
    main()
