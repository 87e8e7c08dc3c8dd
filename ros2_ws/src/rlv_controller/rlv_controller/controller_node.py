"""Controller node: runs one control law per plant step.

Waits until it holds attitude, body rate and guidance command all stamped t_k,
calls the selected law (pure module in ``rlv_controller.laws``) and publishes
the commanded torque stamped t_k plus the law's diagnostics.

The ``controller`` parameter chooses among the laws registered in
``rlv_controller.laws`` when the node is constructed; the law's gains are ROS
parameters whose defaults are the law's own ``PARAMETERS`` table (its tuned
gain set), so the node needs no parameter file. Its own parameters are
``rlv_controller.controller_parameters`` (no rclpy import).
"""

from __future__ import annotations

import numpy as np
from rclpy.node import Node

from rlv_common import contract, status_file
from rlv_common.lockstep import period_ns_from_rate
from rlv_common.node_runtime import main_for
from rlv_common.params import ConfigurationError, declare_and_read, reject_undeclared
from rlv_common.peer import LockstepPeer
from rlv_common.ros_qos import profile
from rlv_controller.controller_parameters import node_parameters
from rlv_controller.laws import law_class, make_law

INPUTS = {'attitude': contract.ATTITUDE, 'body_rate': contract.BODY_RATE,
          'command': contract.GUIDANCE_COMMAND}


class ControllerNode(LockstepPeer, Node):
    def __init__(self, **node_kwargs):
        super().__init__('controller', **node_kwargs)
        values = declare_and_read(self, node_parameters())
        try:
            law = law_class(values['controller'])
        except ValueError as error:          # a registered path that does not import
            raise ConfigurationError(str(error)) from None
        gains = declare_and_read(self, tuple(law.PARAMETERS.values()))
        reject_undeclared(self)
        try:
            period_ns = period_ns_from_rate(values['control_rate_hz'])
            self.law = make_law(values['controller'], gains,
                                np.array(values['nominal_inertia_kgm2']).reshape(3, 3),
                                period_ns * 1e-9)
        except ValueError as error:
            raise ConfigurationError(str(error)) from None
        status_file.update('controller', **{status_file.EFFECTIVE_PARAMETERS: {**values,
                                                                              **gains}})
        self.publish_diagnostics = values['publish_diagnostics']
        self.pending: dict[int, dict[str, np.ndarray]] = {}
        self.last_step_ns = -1
        self.torque_publisher = self.create_publisher(
            contract.TORQUE_COMMAND.msg_type, contract.TORQUE_COMMAND.name,
            profile(contract.TORQUE_COMMAND.qos))
        self.diagnostic_publishers = {}
        if self.publish_diagnostics:
            self.diagnostic_publishers = {
                key: self.create_publisher(topic.msg_type, topic.name, profile(topic.qos))
                for key, topic in contract.CONTROLLER_DIAGNOSTICS.items()}
        # Control-loop messages travel as CDR bytes, packed by each topic's codec.
        subscriptions = {
            topic: self.create_subscription(
                topic.msg_type, topic.name,
                lambda data, kind=kind: self.on_input(kind, data), profile(topic.qos), raw=True)
            for kind, topic in INPUTS.items()}
        publishers = {contract.TORQUE_COMMAND: self.torque_publisher}
        publishers.update({contract.CONTROLLER_DIAGNOSTICS[key]: publisher
                           for key, publisher in self.diagnostic_publishers.items()})
        self.setup_peer(contract.CONTROLLER, values, publishers, subscriptions)
        self.get_logger().info(f'controller law {values["controller"]} at '
                               f'{values["control_rate_hz"]} Hz')

    def on_input(self, kind: str, data: bytes) -> None:
        if kind != 'command':
            self.note_plant_alive()
        stamp_ns, x, y, z = INPUTS[kind].codec.decode(data)
        if stamp_ns <= self.last_step_ns:
            return  # a step already answered: duplicate or stale input
        inputs = self.pending.setdefault(stamp_ns, {})
        inputs[kind] = np.array((x, y, z))
        if len(inputs) == len(INPUTS):
            self.compute(stamp_ns, self.pending.pop(stamp_ns))

    def compute(self, stamp_ns: int, inputs: dict) -> None:
        # Inputs of older steps that never completed are obsolete now.
        for old in [ns for ns in self.pending if ns < stamp_ns]:
            del self.pending[old]
        self.last_step_ns = stamp_ns
        output = self.law.step(inputs['attitude'], inputs['body_rate'], inputs['command'])
        self.torque_publisher.publish(contract.TORQUE_COMMAND.codec.encode(
            stamp_ns, *np.asarray(output.torque_Nm, dtype=float).tolist()))
        for key, publisher in self.diagnostic_publishers.items():
            publisher.publish(contract.CONTROLLER_DIAGNOSTICS[key].codec.encode(
                stamp_ns, *np.asarray(output.diagnostics[key], dtype=float).tolist()))


main = main_for(ControllerNode, 'controller')

if __name__ == '__main__':
    main()
