"""A controller written from docs/interface.md alone, with deliberate faults for the tests.

It imports nothing of the bench: rclpy and geometry_msgs only, ROS default QoS (reliable,
volatile, keep-last 10). It answers the state stamped t_k with one torque stamped t_k
(a PD law on the attitude error), or breaks the contract as ``--fault`` says:

  future_stamp   stamps each torque one step ahead
  stale_stamp    stamps every torque 0 (stale from step 1 on)
  nonfinite      sends NaN for the torque of step 5
  wrong_frame    stamps every torque in frame 'map'
  silent         publishes the torque topic but never a message
  twice          sends every torque twice
  best_effort    publishes the torque best-effort (an incompatible QoS)
  crash          exits with code 3 after answering step 50
  slow           answers every 5th step 25 ms late (realtime deadline misses)

``--log FILE`` writes one line per torque it publishes: the stamp in ns and the three
torque values as float hex, for a bit-exact comparison with the recording.
"""

import argparse
import math
import sys
import time

import rclpy
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

INERTIA = (554486.0, 1136949.0, 1376852.0)      # our own diagonal model, kg m^2
PERIOD_NS = 10_000_000


class ContractController(Node):
    def __init__(self, fault, log):
        super().__init__('contract_controller')
        self.fault, self.log = fault, log
        qos = 10
        if fault == 'best_effort':
            qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.publisher = self.create_publisher(WrenchStamped, '/rlv/torque_command', qos)
        self.held = {}
        self.answered = 0
        for topic, key in (('/rlv/attitude', 'attitude'), ('/rlv/body_rate', 'rate'),
                           ('/rlv/guidance/command', 'command')):
            self.create_subscription(Vector3Stamped, topic,
                                     lambda msg, key=key: self.on_input(key, msg), 10)

    def on_input(self, key, msg):
        stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        inputs = self.held.setdefault(stamp_ns, {})
        inputs[key] = (msg.vector.x, msg.vector.y, msg.vector.z)
        if len(inputs) == 3:
            del self.held[stamp_ns]
            self.answer(stamp_ns, inputs)

    def answer(self, stamp_ns, inputs):
        if self.fault == 'silent':
            return
        step = stamp_ns // PERIOD_NS
        torque = [INERTIA[i] * (-2.0 * (inputs['attitude'][i] - inputs['command'][i])
                                - 4.0 * inputs['rate'][i]) for i in range(3)]
        if self.fault == 'nonfinite' and step == 5:
            torque = [math.nan, 0.0, 0.0]
        if self.fault == 'slow' and step % 5 == 4:
            time.sleep(0.025)
        stamp = {'future_stamp': stamp_ns + PERIOD_NS, 'stale_stamp': 0}.get(self.fault,
                                                                            stamp_ns)
        out = WrenchStamped()
        out.header.stamp.sec, out.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        out.header.frame_id = 'map' if self.fault == 'wrong_frame' else 'rlv/body_frd'
        out.wrench.torque.x, out.wrench.torque.y, out.wrench.torque.z = torque
        for _ in range(2 if self.fault == 'twice' else 1):
            self.publisher.publish(out)
            if self.log is not None:
                self.log.write(f'{stamp} ' + ' '.join(float(v).hex() for v in torque) + '\n')
                self.log.flush()
        self.answered += 1
        if self.fault == 'crash' and step == 50:
            print('contract_controller: crashing on purpose after step 50', flush=True)
            sys.exit(3)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('--fault', default='none')
    parser.add_argument('--log')
    args, ros_args = parser.parse_known_args()
    rclpy.init(args=[sys.argv[0], *ros_args])
    log = open(args.log, 'w', encoding='utf-8') if args.log else None
    node = ContractController(args.fault, log)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
