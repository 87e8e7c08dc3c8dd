"""Replay a recorded run (MCAP) into a live graph.

Three ways to drive the replay:

- ``original`` (default): republish the selected topics with the recorded
  timing (log time deltas divided by ``--rate``; log time is the simulated
  time of receipt, so ``--rate 1`` is simulated pace, as ``ros2 bag play``), optionally with the
  recording's ``/clock`` (``--clock``) and in a loop (``--loop``).
- ``--follow-clock``: act as a lockstep peer (default role ``guidance``): on
  every ``/clock`` tick of a live plant publish the recorded messages stamped
  with that tick. Replays e.g. the guidance command of an earlier run as the
  guidance source of a new run.
- ``--drive-controller``: stand in for the plant and the guidance in front of
  a controller running alone: step by step publish the recorded ``/clock``,
  attitude, body rate and command of step k, wait for the controller's torque
  of step k, and compare it with the recorded torque (open-loop regression).

Messages are republished as the recorded CDR bytes, unchanged.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict

import numpy as np
import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from std_msgs.msg import String

from rlv_common import contract, ros_environment
from rlv_common.controller_seat import SEAT_SETTLE_S, seat_problems
from rlv_common.exit_codes import EXIT_FAILED, EXIT_OK, EXIT_USAGE
from rlv_common.messages import message_class, torque_array
from rlv_common.node_runtime import make_executor
from rlv_common.peer import LockstepPeer
from rlv_common.ros_qos import profile
from rlv_recording.live import DEFAULT_LIVE_PORT, LiveError, serve_recording
from rlv_recording.playback import NOT_REPLAYED_BY_DEFAULT, Pace, load_recording
from rlv_recording.run_layout import RunDataError

TOPICS_BY_NAME = {topic.name: topic for topic in contract.RECORDED_TOPICS}
TOPICS_BY_NAME.update({topic.name: topic for topic in (contract.LOCKSTEP_READY,
                                                        contract.RECORDER_ACK)})


def qos_for(topic_name: str) -> QoSProfile:
    topic = TOPICS_BY_NAME.get(topic_name)
    if topic is not None:
        return profile(topic.qos)
    return QoSProfile(depth=contract.CONTROL_LOOP_DEPTH, reliability=ReliabilityPolicy.RELIABLE)


class ReplayNode(LockstepPeer, Node):
    """One node; ``mode`` decides how the recording is played."""

    def __init__(self, messages, types, mode: str, rate: float = 1.0, loop: bool = False,
                 role: str = contract.GUIDANCE, graph_roles=contract.ALL_ROLES,
                 timeout_s: float = 30.0, **node_kwargs):
        super().__init__('replay', **node_kwargs)
        self.finished = False
        self.exit_code = EXIT_OK
        self.mode = mode
        self.messages = messages
        self.timeout_s = timeout_s
        self.publishers_by_topic = {
            name: self.create_publisher(message_class(type_name), name, qos_for(name))
            for name, type_name in types.items()}
        self.published = 0
        if mode == 'original':
            self.pace = Pace(messages, rate, loop)
        elif mode == 'follow_clock':
            self.by_stamp = defaultdict(list)
            for message in messages:
                self.by_stamp[message.stamp_ns].append(message)
            clock_subscription = self.create_subscription(
                contract.CLOCK.msg_type, contract.CLOCK.name, self.on_clock,
                profile(contract.CLOCK.qos))
            publishers = {TOPICS_BY_NAME[name]: publisher
                          for name, publisher in self.publishers_by_topic.items()
                          if name in TOPICS_BY_NAME and TOPICS_BY_NAME[name] in contract.TOPOLOGY}
            self.setup_peer(role, {'graph_roles': list(graph_roles),
                                   'startup_timeout_s': timeout_s, 'plant_timeout_s': timeout_s},
                            publishers, {contract.CLOCK: clock_subscription})
        elif mode == 'drive_controller':
            self.setup_controller_drive()
        else:
            raise ValueError(f'unknown replay mode {mode!r}')

    # ------------------------------------------------------------ original timing
    def play_due(self) -> float:
        """Publish what is due; return seconds until the next message (or -1 when done)."""
        due, wait_s = self.pace.due(time.monotonic())
        for message in due:
            self.publishers_by_topic[message.topic].publish(message.data)
            self.published += 1
        self.finished = wait_s < 0
        return wait_s

    # --------------------------------------------------------------- follow clock
    def on_clock(self, msg) -> None:
        self.note_plant_alive()
        for message in self.by_stamp.get(contract.ns_from_stamp(msg.clock), ()):
            self.publishers_by_topic[message.topic].publish(message.data)
            self.published += 1

    # ---------------------------------------------------------- drive a controller
    def setup_controller_drive(self) -> None:
        needed = (contract.CLOCK.name, contract.ATTITUDE.name, contract.BODY_RATE.name,
                  contract.GUIDANCE_COMMAND.name)
        missing = [name for name in needed if name not in self.publishers_by_topic]
        if missing:
            raise RunDataError(f'the recording lacks {", ".join(missing)} to drive a controller')
        # The torque is what the controller answers: recorded for comparison, not replayed.
        self.destroy_publisher(self.publishers_by_topic.pop(contract.TORQUE_COMMAND.name))
        self.steps = defaultdict(list)
        self.recorded_torque = {}
        for message in self.messages:
            if message.topic == contract.TORQUE_COMMAND.name:
                self.recorded_torque[message.stamp_ns] = torque_array(
                    deserialize_message(message.data, contract.TORQUE_COMMAND.msg_type))
            elif message.topic in needed:
                self.steps[message.stamp_ns].append(message)
        self.step_stamps = sorted(stamp for stamp, msgs in self.steps.items()
                                  if len(msgs) == len(needed))
        self.replayed_torque = {}
        self.step_index = -1
        self.controller_ready = False
        self.seat_ready_since_s = None
        self.step_wall = time.monotonic()
        self.torque_subscription = self.create_subscription(
            contract.TORQUE_COMMAND.msg_type, contract.TORQUE_COMMAND.name, self.on_torque,
            profile(contract.TORQUE_COMMAND.subscription_qos))
        self.create_subscription(String, contract.LOCKSTEP_READY.name, self.on_ready,
                                 profile(contract.LOCKSTEP_READY.qos))
        self.create_timer(0.05, self.watch_drive)

    def on_ready(self, msg) -> None:
        if msg.data == contract.CONTROLLER and not self.controller_ready:
            self.controller_ready = True

    def seated(self) -> bool:
        """Our controller announced itself, or a contract-only one is ready in the graph
        (rlv_common.controller_seat) and has been for SEAT_SETTLE_S."""
        if self.controller_ready:
            return True
        state = {topic: self.publishers_by_topic[topic.name]
                 for topic in (contract.ATTITUDE, contract.BODY_RATE)}
        if seat_problems(self, state, self.torque_subscription):
            self.seat_ready_since_s = None
            return False
        if self.seat_ready_since_s is None:
            self.seat_ready_since_s = time.monotonic()
        return time.monotonic() - self.seat_ready_since_s >= SEAT_SETTLE_S

    def watch_drive(self) -> None:
        if self.finished:
            return
        if self.step_index < 0 and self.seated() and all(
                publisher.get_subscription_count() > 0 for name, publisher in
                self.publishers_by_topic.items()):
            self.publish_step(0)
        elif time.monotonic() - self.step_wall > self.timeout_s:
            self.fail(f'no torque from the controller for step {self.step_index} within '
                      f'{self.timeout_s} s' if self.step_index >= 0 else
                      f'controller not ready within {self.timeout_s} s')

    def publish_step(self, index: int) -> None:
        self.step_index = index
        self.step_wall = time.monotonic()
        for message in sorted(self.steps[self.step_stamps[index]],
                              key=lambda m: m.topic != contract.CLOCK.name):
            self.publishers_by_topic[message.topic].publish(message.data)
            self.published += 1

    def on_torque(self, msg) -> None:
        if self.step_index < 0 or self.finished:
            return
        stamp = contract.ns_from_stamp(msg.header.stamp)
        if stamp != self.step_stamps[self.step_index]:
            return
        self.replayed_torque[stamp] = torque_array(msg)
        if self.step_index + 1 < len(self.step_stamps):
            self.publish_step(self.step_index + 1)
        else:
            self.finished = True

    def torque_comparison(self) -> dict:
        common = sorted(set(self.recorded_torque) & set(self.replayed_torque))
        if not common:
            return {'steps': 0, 'max_abs_difference_Nm': None, 'identical': False}
        recorded = np.array([self.recorded_torque[s] for s in common])
        replayed = np.array([self.replayed_torque[s] for s in common])
        return {'steps': len(common),
                'max_abs_difference_Nm': float(np.max(np.abs(recorded - replayed))),
                'identical': recorded.tobytes() == replayed.tobytes()}

    def fail(self, reason: str) -> None:
        self.get_logger().error(f'replay failed: {reason}')
        self.finished = True
        self.exit_code = EXIT_FAILED


def parse_args(argv):
    parser = argparse.ArgumentParser(prog='scripts/replay.sh',
                                     description='Replay a recorded run into a live graph.')
    parser.add_argument('recording', help='run directory or .mcap file')
    parser.add_argument('--rate', type=float, default=1.0, help='playback speed factor')
    parser.add_argument('--topics', help='comma-separated topics to replay (default: all but '
                                         '/clock and the lockstep plumbing)')
    parser.add_argument('--clock', action='store_true', help='also publish the recorded /clock')
    parser.add_argument('--loop', action='store_true', help='start over at the end')
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument('--follow-clock', action='store_true',
                      help='publish on the live /clock as a lockstep peer (see --role)')
    mode.add_argument('--drive-controller', action='store_true',
                      help='drive a controller running alone and compare its torques')
    mode.add_argument('--live', action='store_true',
                      help='no graph: serve the recording to Foxglove over a WebSocket on '
                           '127.0.0.1 (every topic unless --topics; simulated time from the '
                           'log times) at the recorded pace (--rate, --loop)')
    parser.add_argument('--live-port', type=int, default=DEFAULT_LIVE_PORT, metavar='PORT',
                        help='--live: the port (default %(default)s; 0: a free one, printed)')
    parser.add_argument('--role', default=contract.GUIDANCE, choices=contract.ALL_ROLES[1:],
                        help='lockstep role to announce with --follow-clock')
    parser.add_argument('--graph-roles', default=','.join(contract.ALL_ROLES),
                        help='roles present in the live graph (comma-separated)')
    parser.add_argument('--timeout', type=float, default=30.0, help='wall-clock timeout, s')
    parser.add_argument('--recover', action='store_true',
                        help='replay a damaged or unfinalized recording from its intact '
                             'chunks (what is lost is said on stderr)')
    parser.add_argument('--tolerance', type=float, default=0.0,
                        help='--drive-controller: allowed torque difference, N m')
    args = parser.parse_args(argv)
    if not args.rate > 0:
        parser.error('--rate must be positive')
    if not 0 <= args.live_port <= 65535:
        parser.error('--live-port must be in [0, 65535]')
    return args


def serve_live(recording, port: int, rate: float, loop: bool) -> int:
    """``--live``: the recording to Foxglove at its pace, without rclpy (Ctrl-C stops)."""
    try:
        served = serve_recording(recording, port, rate, loop, on_start=lambda url: print(
            f'replay: live view on {url}; the replay starts when a client subscribes '
            f'(Foxglove: Open connection, Foxglove WebSocket)', flush=True))
    except LiveError as error:
        print(f'replay: error: {error}', file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        return EXIT_OK
    print(f'replay: served {served} messages', flush=True)
    return EXIT_OK


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    argv = rclpy.utilities.remove_ros_args(['replay', *argv])[1:]
    args = parse_args(argv)
    topics = None
    if args.topics:
        topics = {name.strip() for name in args.topics.split(',') if name.strip()}
    if args.drive_controller:
        topics = {contract.CLOCK.name, contract.ATTITUDE.name, contract.BODY_RATE.name,
                  contract.GUIDANCE_COMMAND.name, contract.TORQUE_COMMAND.name}
    elif args.clock:
        topics = (topics or {name for name in TOPICS_BY_NAME
                             if name not in NOT_REPLAYED_BY_DEFAULT}) | {contract.CLOCK.name}
    try:
        recording = load_recording(args.recording, topics,
                                   skipped=set() if args.live else NOT_REPLAYED_BY_DEFAULT,
                                   recover=args.recover)
    except RunDataError as error:
        print(f'replay: error: {error}', file=sys.stderr)
        return EXIT_USAGE
    if args.live:
        return serve_live(recording, args.live_port, args.rate, args.loop)
    mode = 'drive_controller' if args.drive_controller else (
        'follow_clock' if args.follow_clock else 'original')
    ros_environment.apply()
    rclpy.init()
    node = None
    exit_code = EXIT_OK
    try:
        node = ReplayNode(recording.messages, recording.types, mode, rate=args.rate,
                          loop=args.loop, role=args.role, graph_roles=args.graph_roles.split(','),
                          timeout_s=args.timeout)
        executor = make_executor()
        executor.add_node(node)
        if mode == 'original':
            # Let the subscribers of every replayed topic match before the first message.
            deadline = time.monotonic() + min(2.0, args.timeout)
            while time.monotonic() < deadline and not all(
                    p.get_subscription_count() for p in node.publishers_by_topic.values()):
                executor.spin_once(timeout_sec=0.05)
            while rclpy.ok() and not node.finished:
                wait = node.play_due()
                if wait >= 0:
                    executor.spin_once(timeout_sec=min(wait, 0.05))
        else:
            while rclpy.ok() and not node.finished:
                executor.spin_once(timeout_sec=0.1)
        exit_code = node.exit_code
        if mode == 'drive_controller' and exit_code == EXIT_OK:
            comparison = node.torque_comparison()
            print(f"replay: {comparison['steps']} steps driven; max |torque - recorded| = "
                  f"{comparison['max_abs_difference_Nm']} N m; identical: "
                  f"{comparison['identical']}", flush=True)
            if comparison['max_abs_difference_Nm'] is None or (
                    comparison['max_abs_difference_Nm'] > args.tolerance):
                exit_code = EXIT_FAILED
        else:
            print(f'replay: published {node.published} messages', flush=True)
    except KeyboardInterrupt:
        pass
    except RunDataError as error:
        print(f'replay: error: {error}', file=sys.stderr)
        exit_code = EXIT_USAGE
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()
    return exit_code


if __name__ == '__main__':
    sys.exit(main())
