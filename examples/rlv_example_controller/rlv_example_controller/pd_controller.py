"""A PD attitude controller that knows only the bench's interface (docs/interface.md).

Cascaded: the attitude error asks for a body rate, ``w_d = R^-1 (-kp (Omega - Omega_c))``
(limited to ``max_rate_radps`` per axis), and the rate error for a torque,
``u = J (-kd (w - w_d)) + w x J w``. It answers the state stamped t_k with one torque
stamped t_k, on ROS default QoS (reliable, volatile, keep-last 10).
"""

import math

import rclpy
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

FRAME_ID = 'rlv/body_frd'
# Our own model of the vehicle: the inertia (kg m^2, row-major, body FRD) the law scales by.
INERTIA_KGM2 = [554486.0, 0.0, -23002.0, 0.0, 1136949.0, 0.0, -23002.0, 0.0, 1376852.0]


def rate_from_attitude_rates(alpha, beta, rates):
    """Body rates [p, q, r] for attitude rates [alpha', beta', sigma'] (|beta| < 90 deg)."""
    sa, ca, sb, cb = math.sin(alpha), math.cos(alpha), math.sin(beta), math.cos(beta)
    a, b, s = rates
    return [sa * b + ca * cb * s, a + sb * s, -ca * b + sa * cb * s]


class PDController(Node):
    def __init__(self):
        super().__init__('pd_controller')
        self.kp = self.declare_parameter('kp', 1.5).value
        self.kd = self.declare_parameter('kd', 6.0).value
        self.max_rate = self.declare_parameter('max_rate_radps', 0.2).value
        inertia = self.declare_parameter('inertia_kgm2', INERTIA_KGM2).value
        self.inertia = [list(inertia[0:3]), list(inertia[3:6]), list(inertia[6:9])]
        self.torque = self.create_publisher(WrenchStamped, '/rlv/torque_command', 10)
        self.inputs = {}            # stamp -> {'attitude': v, 'rate': v, 'command': v}
        self.answered = set()
        for topic, key in (('/rlv/attitude', 'attitude'), ('/rlv/body_rate', 'rate'),
                           ('/rlv/guidance/command', 'command')):
            self.create_subscription(Vector3Stamped, topic,
                                     lambda msg, key=key: self.on_input(key, msg), 10)

    def on_input(self, key, msg):
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if stamp in self.answered:
            return
        held = self.inputs.setdefault(stamp, {})
        held[key] = [msg.vector.x, msg.vector.y, msg.vector.z]
        if len(held) == 3:
            self.answer(msg.header.stamp, self.inputs.pop(stamp))
            self.answered.add(stamp)
            for old in [s for s in self.inputs if s < stamp and 'attitude' in self.inputs[s]]:
                del self.inputs[old]

    def answer(self, stamp, held):
        attitude, rate, command = held['attitude'], held['rate'], held['command']
        error = [attitude[i] - command[i] for i in range(3)]
        wanted = rate_from_attitude_rates(attitude[0], attitude[1],
                                          [-self.kp * e for e in error])
        wanted = [max(-self.max_rate, min(self.max_rate, w)) for w in wanted]
        acceleration = [-self.kd * (rate[i] - wanted[i]) for i in range(3)]
        j = self.inertia
        jw = [sum(j[i][k] * rate[k] for k in range(3)) for i in range(3)]
        gyro = [rate[1] * jw[2] - rate[2] * jw[1], rate[2] * jw[0] - rate[0] * jw[2],
                rate[0] * jw[1] - rate[1] * jw[0]]
        torque = [sum(j[i][k] * acceleration[k] for k in range(3)) + gyro[i] for i in range(3)]
        out = WrenchStamped()
        out.header.stamp = stamp
        out.header.frame_id = FRAME_ID
        out.wrench.torque.x, out.wrench.torque.y, out.wrench.torque.z = torque
        self.torque.publish(out)


def main(args=None):
    rclpy.init(args=args)
    node = PDController()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
