"""The topic contract of the RLV SIL graph: names, types, QoS, frame, time.

This is the only place that names a topic or states a QoS; nodes, recorder, replay and
tests all import from here. Names can still be remapped per node with ``--ros-args -r
old:=new``. It imports no rclpy (the message types are plain rosidl classes): a node makes
the rclpy profile of a ``Qos`` with ``rlv_common.ros_qos.profile``, and the data at rest
(bag reading, analysis, the direct engine) needs no ROS runtime.
"""

from __future__ import annotations

from dataclasses import dataclass

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import NavSatFix
from std_msgs.msg import String

from rlv_common import cdr

# Roles and run states (the 'state' value of /rlv/plant/status) live in protocol.
from rlv_common.protocol import (  # noqa: F401
    ALL_ROLES,
    CONTROL_LOOP_DEPTH,
    CONTROLLER,
    FINAL_RUN_STATES,
    GUIDANCE,
    INTERFACE_VERSION,
    PLANT,
    RECORDER,
    REQUIRED_BY_DEFAULT,
    RUN_ABORTED,
    RUN_DEGRADED,
    RUN_FINISHED,
    RUN_INTERRUPTED,
    RUN_RUNNING,
    RUN_WAITING,
)

BODY_FRAME_ID = 'rlv/body_frd'
FLIGHT_PATH_FRAME_ID = 'rlv/flight_path'


RELIABLE, BEST_EFFORT = 'reliable', 'best_effort'
TRANSIENT_LOCAL, VOLATILE = 'transient_local', 'volatile'
KEEP_LAST = 'keep_last'


@dataclass(frozen=True)
class Qos:
    """A topic's QoS as the contract states it, in rosbag2's spelling; every other policy
    (deadline, lifespan, liveliness) is the rmw default."""

    depth: int
    reliability: str = RELIABLE
    durability: str = VOLATILE
    history: str = KEEP_LAST


# TRANSIENT_LOCAL: a reader that matches a writer a moment late (discovery is
# asynchronous, and a writer's matched count can be met by another reader
# first) still gets the samples it missed from the writer's history, so the
# first steps of a run are never lost. Volatile readers (tools) stay compatible.
CONTROL_LOOP_QOS = Qos(CONTROL_LOOP_DEPTH, RELIABLE, TRANSIENT_LOCAL)

# What the bench's readers ask of a topic the controller under test publishes: reliable,
# volatile (a controller on ROS defaults - reliable, volatile, keep-last 10 - is matched;
# a transient-local request would refuse it). History as the loop's.
CONTROLLER_OUTPUT_READER_QOS = Qos(CONTROL_LOOP_DEPTH, RELIABLE, VOLATILE)

# Latched: a node that joins late still sees the last status / readiness.
LATCHED_QOS = Qos(10, RELIABLE, TRANSIENT_LOCAL)


@dataclass(frozen=True, eq=False)   # identity hash: topics are singletons
class Topic:
    name: str
    msg_type: type
    qos: Qos
    description: str
    codec: object = None      # rlv_common.cdr codec for raw (bytes) publish / subscribe
    reader_qos: Qos | None = None    # what the bench's readers ask, where not qos
    # message object <-> CDR bytes without a ROS runtime (bag reading, the direct engine's
    # bag) for the topics whose layout is not fixed: encode(msg), decode(data)
    message_codec: object = None

    @property
    def subscription_qos(self) -> Qos:
        """The QoS the bench's own subscriptions of this topic request."""
        return self.reader_qos or self.qos

    @property
    def type_name(self) -> str:
        """``pkg/msg/Type`` as rosbag2 and MCAP name it."""
        module = self.msg_type.__module__.split('.')[0]
        return f'{module}/msg/{self.msg_type.__name__}'


# One codec object per layout; the frame id is part of the packed header.
_CLOCK_CODEC = cdr.ClockCodec()
_BODY_VECTOR = cdr.StampedCodec(BODY_FRAME_ID)
_PATH_VECTOR = cdr.StampedCodec(FLIGHT_PATH_FRAME_ID)
_BODY_TORQUE = cdr.StampedCodec(BODY_FRAME_ID, torque=True)

CLOCK = Topic('/clock', Clock, CONTROL_LOOP_QOS, 'simulation time, once per control step',
              codec=_CLOCK_CODEC)
ATTITUDE = Topic('/rlv/attitude', Vector3Stamped, CONTROL_LOOP_QOS,
                 'x=alpha, y=beta, z=sigma (rad)', codec=_BODY_VECTOR)
BODY_RATE = Topic('/rlv/body_rate', Vector3Stamped, CONTROL_LOOP_QOS,
                  'x=p, y=q, z=r (rad/s), body FRD', codec=_BODY_VECTOR)
# With a sensor model on, /rlv/attitude and /rlv/body_rate carry the measurement and these
# the truth of the same step (same types and stamps); for the recording and the analysis
# only: a controller under test must not read them (docs/interface.md).
TRUTH_ATTITUDE = Topic('/rlv/truth/attitude', Vector3Stamped, CONTROL_LOOP_QOS,
                       'true x=alpha, y=beta, z=sigma (rad)', codec=_BODY_VECTOR)
TRUTH_BODY_RATE = Topic('/rlv/truth/body_rate', Vector3Stamped, CONTROL_LOOP_QOS,
                        'true x=p, y=q, z=r (rad/s), body FRD', codec=_BODY_VECTOR)
GUIDANCE_COMMAND = Topic('/rlv/guidance/command', Vector3Stamped, CONTROL_LOOP_QOS,
                         'x=alpha_c, y=beta_c, z=sigma_c (rad)', codec=_BODY_VECTOR)
TORQUE_COMMAND = Topic('/rlv/torque_command', WrenchStamped, CONTROL_LOOP_QOS,
                       'commanded torque (L, M, N) in N m before saturation', codec=_BODY_TORQUE,
                       reader_qos=CONTROLLER_OUTPUT_READER_QOS)
APPLIED_TORQUE = Topic('/rlv/applied_torque', WrenchStamped, CONTROL_LOOP_QOS,
                       'torque after saturation (N m)', codec=_BODY_TORQUE)
DISTURBANCE_TORQUE = Topic('/rlv/disturbance_torque', WrenchStamped, CONTROL_LOOP_QOS,
                           'injected external disturbance torque (N m)', codec=_BODY_TORQUE)
# The loop-break excitation d_k added to the commanded torque at the plant input (u = c + d,
# before the actuator chain), in its window only; nothing without an excitation (the
# plant's excitation_* rows). For the recording and the analysis (rlv_analysis.margins).
EXCITATION_TORQUE = Topic('/rlv/excitation_torque', WrenchStamped, CONTROL_LOOP_QOS,
                          'loop-break excitation added at the plant input (N m)',
                          codec=_BODY_TORQUE)
GEODETIC = Topic('/rlv/geodetic', NavSatFix, CONTROL_LOOP_QOS,
                 'latitude, longitude (deg), altitude (m)',
                 message_codec=cdr.NavSatFixCodec(NavSatFix))
FLIGHT_PATH = Topic('/rlv/flight_path', Vector3Stamped, CONTROL_LOOP_QOS,
                    'x=V (m/s), y=gamma (rad), z=chi (rad)', codec=_PATH_VECTOR)
AIR_DATA = Topic('/rlv/air_data', Vector3Stamped, CONTROL_LOOP_QOS,
                 'x=Mach, y=dynamic pressure (Pa), z=density (kg/m^3)', codec=_PATH_VECTOR)
CONTROLLER_SLIDING_OUTER = Topic('/rlv/controller/s1', Vector3Stamped, CONTROL_LOOP_QOS,
                                 'outer-loop sliding variable s1', codec=_BODY_VECTOR)
CONTROLLER_SLIDING_INNER = Topic('/rlv/controller/s2', Vector3Stamped, CONTROL_LOOP_QOS,
                                 'inner-loop sliding variable s2', codec=_BODY_VECTOR)
CONTROLLER_RATE_COMMAND = Topic('/rlv/controller/rate_command', Vector3Stamped,
                                CONTROL_LOOP_QOS, 'virtual rate command omega_c (rad/s)',
                                codec=_BODY_VECTOR)
CONTROLLER_ADAPTIVE = Topic('/rlv/controller/adaptive_estimates', Vector3Stamped,
                            CONTROL_LOOP_QOS, 'adaptive bound estimates (law-specific)',
                            codec=_BODY_VECTOR)
CONTROLLER_SATURATION = Topic('/rlv/controller/saturation_degree', Vector3Stamped,
                              CONTROL_LOOP_QOS, 'saturation degree estimate per axis',
                              codec=_BODY_VECTOR)
PLANT_STATUS = Topic('/rlv/plant/status', DiagnosticStatus, LATCHED_QOS,
                     'run state: running / finished / aborted, with reason and counters',
                     message_codec=cdr.DiagnosticStatusCodec(DiagnosticStatus, KeyValue))
LOCKSTEP_READY = Topic('/rlv/lockstep/ready', String, LATCHED_QOS,
                       'a lockstep peer announces its role once its endpoints are matched')
RECORDER_ACK = Topic('/rlv/recorder/ack', Clock, CONTROL_LOOP_QOS,
                     'stamp of the last step the recorder holds completely', codec=_CLOCK_CODEC)

CONTROLLER_DIAGNOSTICS = {
    's1': CONTROLLER_SLIDING_OUTER,
    's2': CONTROLLER_SLIDING_INNER,
    'rate_command': CONTROLLER_RATE_COMMAND,
    'adaptive_estimates': CONTROLLER_ADAPTIVE,
    'saturation_degree': CONTROLLER_SATURATION,
}

PLANT_OUTPUTS = (CLOCK, ATTITUDE, BODY_RATE, APPLIED_TORQUE, DISTURBANCE_TORQUE,
                 GEODETIC, FLIGHT_PATH, AIR_DATA, TRUTH_ATTITUDE, TRUTH_BODY_RATE,
                 EXCITATION_TORQUE)

# Everything the recorder writes by default.
RECORDED_TOPICS = (PLANT_OUTPUTS + (GUIDANCE_COMMAND, TORQUE_COMMAND)
                   + tuple(CONTROLLER_DIAGNOSTICS.values()) + (PLANT_STATUS,))




def status_state(status) -> str:
    """The 'state' value of a plant status message ('' if absent)."""
    for item in status.values:
        if item.key == 'state':
            return item.value
    return ''


def stamp_from_ns(time_ns: int) -> Time:
    return Time(sec=time_ns // 1_000_000_000, nanosec=time_ns % 1_000_000_000)


def ns_from_stamp(stamp: Time) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec

# Roles of the lockstep graph and who publishes / subscribes what. Start-up
# uses this to know how many matched endpoints each node must see before the
# first step, so no message of step 0 is lost to discovery.

TOPOLOGY: dict[Topic, tuple[str, tuple[str, ...]]] = {
    CLOCK: (PLANT, (GUIDANCE, RECORDER)),
    ATTITUDE: (PLANT, (CONTROLLER, RECORDER)),
    BODY_RATE: (PLANT, (CONTROLLER, RECORDER)),
    APPLIED_TORQUE: (PLANT, (RECORDER,)),
    DISTURBANCE_TORQUE: (PLANT, (RECORDER,)),
    GEODETIC: (PLANT, (RECORDER,)),
    FLIGHT_PATH: (PLANT, (RECORDER,)),
    AIR_DATA: (PLANT, (RECORDER,)),
    TRUTH_ATTITUDE: (PLANT, (RECORDER,)),
    TRUTH_BODY_RATE: (PLANT, (RECORDER,)),
    EXCITATION_TORQUE: (PLANT, (RECORDER,)),
    GUIDANCE_COMMAND: (GUIDANCE, (CONTROLLER, RECORDER, PLANT)),
    TORQUE_COMMAND: (CONTROLLER, (PLANT, RECORDER)),
    RECORDER_ACK: (RECORDER, (PLANT, GUIDANCE, CONTROLLER)),   # peers: to end after it
    **{topic: (CONTROLLER, (RECORDER,)) for topic in CONTROLLER_DIAGNOSTICS.values()},
}


# Readers a writer does not wait for at start-up: our controller reads the recorder's
# acknowledgement to end after it, a controller under test need not (docs/interface.md).
OPTIONAL_READERS = {RECORDER_ACK: (CONTROLLER,)}


def expected_subscribers(topic: Topic, active_roles) -> int:
    """How many of the active roles subscribe to ``topic``."""
    _, subscribers = TOPOLOGY[topic]
    return sum(1 for role in subscribers if role in active_roles)


def awaited_subscribers(topic: Topic, active_roles) -> int:
    """How many readers of ``topic`` a writer waits for before it announces itself."""
    optional = OPTIONAL_READERS.get(topic, ())
    return sum(1 for role in TOPOLOGY[topic][1] if role in active_roles
               and role not in optional)


def publisher_role(topic: Topic) -> str:
    return TOPOLOGY[topic][0]
