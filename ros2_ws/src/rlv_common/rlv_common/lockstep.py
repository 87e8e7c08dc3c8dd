"""Lockstep handshake shared by every node of the graph.

Protocol (docs/design.md §4, Lockstep protocol): the plant publishes ``/clock`` and the state
stamped t_k; guidance answers with the command stamped t_k; the controller,
once it holds attitude, rate and command stamped t_k, answers with the torque
stamped t_k; the plant integrates to t_{k+1}. Before step 0 every node waits
until its own endpoints are matched (see ``contract.TOPOLOGY``) and announces
its role on the latched ready topic; the plant starts when all required roles
have announced, or fails with a clear error after its start-up timeout. A
recorder that announces before step 0 without being required joins the
recorder window all the same.

Simulation time is exact integer nanoseconds: t_k = k * period_ns.
"""

from __future__ import annotations

from rlv_common import contract


class StartupGate:
    """Tracks whether a node's endpoints are matched as the topology requires.

    ``publishers`` and ``subscriptions`` map contract topics to the rclpy
    publisher / subscription objects the node created for them.
    """

    def __init__(self, role: str, active_roles, publishers: dict, subscriptions: dict,
                 graph_readers=None):
        """``graph_readers(topic_name)``: the node names the graph shows subscribing to
        the topic (rclpy's ``get_subscriptions_info_by_topic``)."""
        self.role = role
        self.graph_readers = graph_readers
        self.active_roles = tuple(active_roles)
        self.publishers = publishers
        self.subscriptions = subscriptions
        # Writers do not wait for the recorder's readers: the recorder announces only once
        # its own readers see every writer, and transient-local history (deeper than the
        # recorder window) hands it what was written before a writer matched it. So an
        # optional recorder never holds the graph back, and a missing one is named alone.
        # But a writer's matched count includes the recorder's reader once it matched: where
        # the graph shows that reader, it is counted in what is needed too, or a recorder
        # matched first would stand in for a peer still unmatched (seen once in CI: the
        # plant's /clock matched the recorder, not yet the guidance, which then heard of
        # step 0 only with the next discovery announcement, after its 2 s timeout).
        self.writer_waits_for = tuple(role for role in self.active_roles
                                      if role != contract.RECORDER)

    def unmatched(self) -> list[str]:
        """Human-readable list of endpoints still waiting for peers."""
        waiting = []
        for topic, publisher in self.publishers.items():
            if topic not in contract.TOPOLOGY:
                continue
            needed = contract.awaited_subscribers(topic, self.writer_waits_for)
            if self.graph_readers is not None and contract.RECORDER in self.graph_readers(
                    publisher.topic_name):
                needed += 1
            have = publisher.get_subscription_count()
            if have < needed:
                waiting.append(f'{publisher.topic_name} has {have}/{needed} subscribers')
        for topic, subscription in self.subscriptions.items():
            if topic not in contract.TOPOLOGY:
                continue
            if contract.publisher_role(topic) not in self.active_roles:
                continue
            if subscription.get_publisher_count() < 1:
                waiting.append(f'{subscription.topic_name} has no publisher '
                               f'({contract.publisher_role(topic)})')
        return waiting


def period_ns_from_rate(rate_hz: float) -> int:
    """Control period in integer ns; the rate must divide 1 s into whole ns."""
    period_ns = round(1e9 / rate_hz)
    if abs(period_ns * rate_hz - 1e9) > 1e-3 * period_ns:
        raise ValueError(f'control rate {rate_hz} Hz does not give a whole-ns period')
    return period_ns
