"""The controller seat read from the ROS graph (docs/interface.md, "Start-up").

Our controller announces itself on ``/rlv/lockstep/ready``; a controller that knows only
the topic contract does not. Its readiness is then read from the graph by whoever drives
it (the plant, or the replay standing in for it): a node publishes
``/rlv/torque_command`` with a QoS our reader accepts and is matched to it, and the same
node subscribes to the state and command topics with compatible QoS, its readers of our
state matched. ``seat_problems`` names what is missing, one phrase each, with the offered
and requested QoS where they are incompatible.
"""

from __future__ import annotations

from rclpy.qos import QoSCompatibility, qos_check_compatible

from rlv_common import contract
from rlv_common.ros_qos import profile

INPUT_TOPICS = (contract.ATTITUDE, contract.BODY_RATE, contract.GUIDANCE_COMMAND)
# A contract-only controller is seated once the graph has shown it ready for this long: its
# own writer's match of our torque reader completes beside ours.
SEAT_SETTLE_S = 0.5


def describe_qos(qos) -> str:
    """The policies a QoS mismatch is made of, as ``ros2 topic info -v`` spells them (the
    graph does not carry a remote endpoint's history)."""
    text = (f'reliability {qos.reliability.name.lower()}, durability '
            f'{qos.durability.name.lower()}')
    if qos.history.name in ('KEEP_LAST', 'KEEP_ALL'):
        text += f', history {qos.history.name.lower().replace("keep_", "keep-")}'
        text += f' {qos.depth}' if qos.history.name == 'KEEP_LAST' else ''
    return text


def _name(info) -> str:
    namespace = info.node_namespace.rstrip('/')
    return f'{namespace}/{info.node_name}'


def _as_the_graph_reports(node, topic_name: str, local_qos, publisher: bool):
    """Our own endpoint's QoS as discovery reports it (deadline and liveliness spelled the
    way the remote endpoints' are, so the two compare), else the profile we created."""
    infos = (node.get_publishers_info_by_topic(topic_name) if publisher
             else node.get_subscriptions_info_by_topic(topic_name))
    ours = f'{node.get_namespace().rstrip("/")}/{node.get_name()}'
    return next((info.qos_profile for info in infos if _name(info) == ours), local_qos)


def seat_nodes(node) -> list[str]:
    """The nodes that publish the torque command (whatever their QoS)."""
    return sorted({_name(info) for info in
                   node.get_publishers_info_by_topic(contract.TORQUE_COMMAND.name)})


def seat_problems(node, state_publishers: dict, torque_subscription) -> list[str]:
    """What keeps a contract-only controller from the seat ([] when it is ready).

    ``state_publishers``: topic -> our publisher of the state it must read;
    ``torque_subscription``: our reader of its torque.
    """
    writers = node.get_publishers_info_by_topic(contract.TORQUE_COMMAND.name)
    if not writers:
        return [f'no node publishes {contract.TORQUE_COMMAND.name}']
    requested = _as_the_graph_reports(node, contract.TORQUE_COMMAND.name,
                                      profile(contract.TORQUE_COMMAND.subscription_qos),
                                      publisher=False)
    problems, seats = [], set()
    for info in writers:
        compatibility, reason = qos_check_compatible(info.qos_profile, requested)
        if compatibility == QoSCompatibility.ERROR:
            problems.append(f'{_name(info)} publishes {contract.TORQUE_COMMAND.name} with an '
                            f'incompatible QoS: offered {describe_qos(info.qos_profile)}; '
                            f'requested {describe_qos(requested)} ({reason.strip()})')
        else:
            seats.add(_name(info))
    if not seats:
        return problems
    if torque_subscription.get_publisher_count() < 1:
        problems.append(f'{contract.TORQUE_COMMAND.name} of {", ".join(sorted(seats))} not '
                        f'matched yet')
    for topic in INPUT_TOPICS:
        readers = [info for info in node.get_subscriptions_info_by_topic(topic.name)
                   if _name(info) in seats]
        if not readers:
            problems.append(f'{", ".join(sorted(seats))} does not subscribe to {topic.name}')
        writers = node.get_publishers_info_by_topic(topic.name)
        offered = writers[0].qos_profile if writers else profile(topic.qos)
        for info in readers:
            compatibility, reason = qos_check_compatible(offered, info.qos_profile)
            if compatibility == QoSCompatibility.ERROR:
                problems.append(f'{_name(info)} subscribes to {topic.name} with an '
                                f'incompatible QoS: requested {describe_qos(info.qos_profile)};'
                                f' offered {describe_qos(offered)} ({reason.strip()})')
    for topic, publisher in state_publishers.items():
        offered = _as_the_graph_reports(node, topic.name, profile(topic.qos), publisher=True)
        compatible = [info for info in node.get_subscriptions_info_by_topic(topic.name)
                      if qos_check_compatible(offered, info.qos_profile)[0]
                      != QoSCompatibility.ERROR]
        if publisher.get_subscription_count() < len(compatible):
            problems.append(f'{topic.name}: {publisher.get_subscription_count()} of '
                            f'{len(compatible)} readers matched yet')
    return problems
