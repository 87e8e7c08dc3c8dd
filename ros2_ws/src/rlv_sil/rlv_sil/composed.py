"""Run the graph's node objects in one process under one executor.

``run_graph``: used by the tests (and by anyone who wants a quick closed loop
without processes): the same node classes as the executables, the same lockstep
protocol, an own rclpy Context and ROS_DOMAIN_ID. ``composed_main``: the
``composed`` executable behind ``sil.sh --composed`` - plant, guidance,
controller and recorder in one process, parameters from the usual
``--ros-args --params-file`` files (keyed by node name), as a component
container would run them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from rlv_common import contract, ros_environment
from rlv_common.messages import torque_array, vector3_array
from rlv_common.ros_qos import profile


@dataclass
class Recorded:
    """What a probe saw, per topic: stamp (ns) -> 3-vector."""

    attitude: dict = field(default_factory=dict)
    body_rate: dict = field(default_factory=dict)
    command: dict = field(default_factory=dict)
    torque_command: dict = field(default_factory=dict)
    applied_torque: dict = field(default_factory=dict)

    def aligned(self):
        """(time_s, attitude, command, torque, applied) on the stamps present everywhere."""
        stamps = sorted(set(self.attitude) & set(self.command) & set(self.torque_command)
                        & set(self.applied_torque))
        def stack(series):
            return np.array([series[s] for s in stamps])
        return (np.array(stamps) * 1e-9, stack(self.attitude), stack(self.command),
                stack(self.torque_command), stack(self.applied_torque))


class ProbeNode(Node):
    """Subscribes to the control-loop topics and keeps every sample."""

    def __init__(self, **kwargs):
        super().__init__('probe', **kwargs)
        self.finished = True          # never holds a run open
        self.data = Recorded()
        for topic, store, extract in (
                (contract.ATTITUDE, self.data.attitude, vector3_array),
                (contract.BODY_RATE, self.data.body_rate, vector3_array),
                (contract.GUIDANCE_COMMAND, self.data.command, vector3_array),
                (contract.TORQUE_COMMAND, self.data.torque_command, torque_array),
                (contract.APPLIED_TORQUE, self.data.applied_torque, torque_array)):
            self.create_subscription(topic.msg_type, topic.name, self._store(store, extract),
                                     profile(topic.qos))

    @staticmethod
    def _store(store, extract):
        def callback(msg):
            store[contract.ns_from_stamp(msg.header.stamp)] = extract(msg)
        return callback


def overrides(values: dict) -> list[Parameter]:
    return [Parameter(name, value=value) for name, value in values.items()]


def graph_node_classes() -> list[tuple[str, type]]:
    """(role, node class) of the four-node graph, in the runner's start order."""
    # Imported here so importing this module does not need every package.
    from rlv_recording.recorder_node import RecorderNode

    from rlv_controller.controller_node import ControllerNode
    from rlv_guidance.guidance_node import GuidanceNode
    from rlv_plant.plant_node import PlantNode
    return [('plant', PlantNode), ('recorder', RecorderNode), ('controller', ControllerNode),
            ('guidance', GuidanceNode)]


def composed_main(args=None):
    """Console script ``composed [--roles plant,guidance]``: the whole graph (or those of
    its nodes) in this process."""
    import sys

    from rlv_common.node_runtime import hard_exit, run_composed
    argv = sys.argv if args is None else args
    roles = None
    if '--roles' in argv[:argv.index('--ros-args') if '--ros-args' in argv else len(argv)]:
        roles = argv[argv.index('--roles') + 1].split(',')
    hard_exit(run_composed([(role, node_class) for role, node_class in graph_node_classes()
                            if roles is None or role in roles], args=args))


def run_graph(domain_id: int, plant: dict | None = None, guidance: dict | None = None,
              controller: dict | None = None, recorder: dict | None = None,
              executor_factory=SingleThreadedExecutor, wall_timeout_s: float = 300.0):
    """Run plant + guidance + controller (+ recorder when ``recorder`` is given).

    Returns ``(plant_node, probe_data)``; the nodes are destroyed and the
    context shut down before returning, whatever happens.
    """
    # Imported here so importing this module does not need every package.
    from rlv_controller.controller_node import ControllerNode
    from rlv_guidance.guidance_node import GuidanceNode
    from rlv_plant.plant_node import PlantNode

    roles = ['plant', 'guidance', 'controller'] + (['recorder'] if recorder is not None else [])
    ros_environment.apply()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    nodes = []
    try:
        probe = ProbeNode(context=context)
        nodes.append(probe)
        plant_node = PlantNode(context=context, parameter_overrides=overrides(
            {'lockstep_peers': roles[1:], **(plant or {})}))
        nodes.append(plant_node)
        nodes.append(GuidanceNode(context=context, parameter_overrides=overrides(
            {'graph_roles': roles, **(guidance or {})})))
        nodes.append(ControllerNode(context=context, parameter_overrides=overrides(
            {'graph_roles': roles, **(controller or {})})))
        if recorder is not None:
            from rlv_recording.recorder_node import RecorderNode
            nodes.append(RecorderNode(context=context, parameter_overrides=overrides(
                {'graph_roles': roles, **recorder})))
        executor = executor_factory(context=context)
        for node in nodes:
            executor.add_node(node)
        deadline = time.monotonic() + wall_timeout_s
        while not all(node.finished for node in nodes):
            if time.monotonic() > deadline:
                raise TimeoutError(f'in-process graph did not finish within {wall_timeout_s} s')
            executor.spin_once(timeout_sec=0.1)
        # Deliver what is still in flight to the probe.
        for _ in range(50):
            executor.spin_once(timeout_sec=0.01)
        return plant_node, probe.data
    finally:
        destroy_nodes(nodes, context)


def destroy_nodes(nodes, context) -> None:
    """Close (files, status) and destroy ``nodes`` in reverse order, then shut ``context``."""
    for node in reversed(nodes):
        close = getattr(node, 'close', None)
        if close is not None:
            close()
        node.destroy_node()
    rclpy.try_shutdown(context=context)
