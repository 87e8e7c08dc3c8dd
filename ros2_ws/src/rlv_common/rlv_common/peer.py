"""What every lockstep peer of the plant does (guidance, controller, recorder).

- announces its role on the latched ready topic once its endpoints are matched;
- fails with a clear error if that does not happen within ``startup_timeout_s``;
- ends when the plant reports the run finished or aborted, and, when a recorder is in
  the flow-control window, once it acknowledged holding the whole run (what this node
  published lives only in its DDS writers until then);
- ends with an error if the plant falls silent for ``plant_timeout_s`` (wall
  time) after the run started.

Those parameters are ``rlv_common.peer_parameters.PEER_PARAMETERS`` (no rclpy import).
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.duration import Duration
from rclpy.parameter import Parameter
from std_msgs.msg import String

from rlv_common import contract, status_file
from rlv_common.exit_codes import EXIT_FAILED, EXIT_OK
from rlv_common.lockstep import StartupGate
from rlv_common.params import ConfigurationError
from rlv_common.ros_qos import profile

FLUSH_SLICE_S = 0.02


def flush_publishers(node, timeout_s: float = 1.0, served=lambda publisher: False) -> None:
    """Before exit: wait until each publisher's readers acknowledged all it sent, or left
    the graph, or ``served(publisher)``; ``timeout_s`` in all.

    A live reader may acknowledge only at the writer's next DDS heartbeat (seconds), a
    reader that left never does: so a reader leaving, which a peer does once it has what
    it needs, ends the wait too, and the bound is on the total, not per publisher.
    """
    if not node.context.ok():
        return
    deadline = time.monotonic() + timeout_s
    for publisher in node.publishers:
        try:
            while publisher.get_subscription_count() > 0 and not served(publisher):
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return
                if publisher.wait_for_all_acked(
                        timeout=Duration(seconds=min(FLUSH_SLICE_S, remaining))):
                    break
        except Exception:  # noqa: BLE001 - best effort at shutdown
            return


def reader_nodes(node, topic_name: str) -> set[str]:
    """The names of the nodes the graph shows subscribing to ``topic_name``."""
    return {info.node_name for info in node.get_subscriptions_info_by_topic(topic_name)}


class LockstepPeer:
    """Mixin for an rclpy Node; call ``setup_peer`` at the end of ``__init__``."""

    def setup_peer(self, role: str, values: dict, publishers: dict, subscriptions: dict) -> None:
        unknown = set(values['graph_roles']) - set(contract.ALL_ROLES)
        if unknown:
            raise ConfigurationError(f"parameter 'graph_roles': unknown role(s) {sorted(unknown)}")
        self.finished = False
        self.exit_code = EXIT_OK
        self.role = role
        if 'use_sim_time' not in self._parameter_overrides:
            # Peers follow the plant's /clock unless told otherwise.
            self.set_parameters([Parameter('use_sim_time', Parameter.Type.BOOL, True)])
        self.peer_values = values
        self.gate = StartupGate(role, values['graph_roles'], publishers, subscriptions,
                                graph_readers=lambda name: reader_nodes(self, name))
        self.announced = False
        self.run_started = False
        self.created_wall_s = time.monotonic()
        self.last_plant_message_wall_s = None
        self.plant_final_status = None
        self.ready_publisher = self.create_publisher(
            String, contract.LOCKSTEP_READY.name, profile(contract.LOCKSTEP_READY.qos))
        self.create_subscription(DiagnosticStatus, contract.PLANT_STATUS.name,
                                 self.on_plant_status, profile(contract.PLANT_STATUS.qos))
        self.peer_timer = self.create_timer(
            0.05, self.on_peer_timer, clock=RosClock(clock_type=ClockType.STEADY_TIME))
        self.recorder_ack_ns = -1
        self.end_ack_ns = None          # set at the run's end while a recorder finishes
        if role != contract.RECORDER:
            self.create_subscription(contract.RECORDER_ACK.msg_type, contract.RECORDER_ACK.name,
                                     self.on_recorder_ack, profile(contract.RECORDER_ACK.qos),
                                     raw=True)

    def on_recorder_ack(self, data: bytes) -> None:
        self.recorder_ack_ns = max(self.recorder_ack_ns, contract.RECORDER_ACK.codec.decode(data))
        self.check_recorder_done()

    def note_plant_alive(self) -> None:
        """Call from callbacks of plant-driven topics."""
        self.last_plant_message_wall_s = time.monotonic()

    def on_peer_timer(self) -> None:
        if self.finished:
            return
        if self.end_ack_ns is not None:
            self.check_recorder_done()
            return
        now = time.monotonic()
        if not self.announced:
            unmatched = self.gate.unmatched()
            if not unmatched:
                self.ready_publisher.publish(String(data=self.role))
                self.announced = True
                self.get_logger().info(f'{self.role} matched all peers; announced ready')
            elif now - self.created_wall_s > self.peer_values['startup_timeout_s']:
                self.end_peer(EXIT_FAILED,
                              f'start-up timed out after {self.peer_values["startup_timeout_s"]}'
                              f' s: {"; ".join(unmatched)}')
            return
        if self.run_started and self.last_plant_message_wall_s is not None and (
                now - self.last_plant_message_wall_s > self.peer_values['plant_timeout_s']):
            self.end_peer(EXIT_FAILED,
                          f'plant silent for {self.peer_values["plant_timeout_s"]} s; giving up')

    def on_plant_status(self, msg: DiagnosticStatus) -> None:
        self.note_plant_alive()
        state = contract.status_state(msg)
        if state in (contract.RUN_RUNNING, contract.RUN_DEGRADED):
            self.run_started = True
        elif state in contract.FINAL_RUN_STATES:
            self.plant_final_status = msg
            self.on_run_end(msg)

    def on_run_end(self, status: DiagnosticStatus) -> None:
        """Default: stop when the plant stops, after the recorder in the window acknowledged
        the stamp past the last step (or left, or ``plant_timeout_s`` passed). The recorder
        overrides this."""
        values = {item.key: item.value for item in status.values}
        self.end_message = f'plant reported: {status.message}'
        if values.get('recorder_in_window') != '1':
            self.end_peer(EXIT_OK, self.end_message)
            return
        self.end_ack_ns = int(values.get('steps', 0)) * int(values.get('period_ns', 0))
        self.end_wait_deadline_s = time.monotonic() + self.peer_values['plant_timeout_s']
        self.check_recorder_done()

    def check_recorder_done(self) -> None:
        if self.finished or self.end_ack_ns is None:
            return
        if self.recorder_ack_ns >= self.end_ack_ns:
            self.end_peer(EXIT_OK, self.end_message)
        elif self.count_publishers(contract.RECORDER_ACK.name) == 0:
            self.end_peer(EXIT_OK, f'{self.end_message} (the recorder left before it '
                                   f'confirmed the whole run)')
        elif time.monotonic() > self.end_wait_deadline_s:
            self.end_peer(EXIT_OK, f'{self.end_message} (no confirmation from the recorder '
                                   f'within {self.peer_values["plant_timeout_s"]} s)')

    def end_peer(self, exit_code: int, reason: str) -> None:
        if self.finished:
            return
        self.finished = True
        self.exit_code = exit_code
        log = self.get_logger().info if exit_code == EXIT_OK else self.get_logger().error
        log(f'{self.role} stopping: {reason}')
        status_file.update(self.role, message=reason, failed=exit_code != EXIT_OK)

    def on_signal(self) -> None:
        """SIGINT / SIGTERM: a peer stops cleanly (exit code 0)."""
        self.finished = True

    def close(self) -> None:
        """Called once at process end: let the last samples reach their readers."""
        flush_publishers(self)
