"""Hand-packed CDR equals rclpy's serialisation (the padding rclpy leaves undefined aside)."""

from __future__ import annotations

import math

import pytest
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock

from rlv_common import cdr
from rlv_common.contract import ns_from_stamp, stamp_from_ns
from rlv_common.messages import torque_stamped, vector3_stamped

STAMPS = [0, 5, 10_000_000, 1_234_567_890_123, 2**31 * 1_000_000_000 - 1]
FRAMES = ['rlv/body_frd', 'rlv/flight_path', 'x', '', 'ab', 'abcdefg']


def same_but_padding(ours: bytes, theirs: bytes, padding_ranges) -> bool:
    if len(ours) != len(theirs):
        return False
    mask = bytearray(ours)
    other = bytearray(theirs)
    for start, end in padding_ranges:
        mask[start:end] = other[start:end] = b'\0' * (end - start)
    return mask == other


def padding_of(frame_id: str):
    end = 16 + len(frame_id) + 1
    return [(end, end + (-(end - 4)) % 8)]


@pytest.mark.parametrize('stamp_ns', STAMPS)
@pytest.mark.parametrize('frame_id', FRAMES)
def test_vector3_and_wrench_match_rclpy(stamp_ns, frame_id):
    packer = cdr.StampedPacker(frame_id)
    values = (0.1, -2.5e5, math.pi)
    ours = packer.vector3_stamped(stamp_ns, *values)
    theirs = serialize_message(vector3_stamped(stamp_ns, values, frame_id))
    assert same_but_padding(ours, theirs, padding_of(frame_id))
    decoded = deserialize_message(ours, Vector3Stamped)
    assert ns_from_stamp(decoded.header.stamp) == stamp_ns and decoded.header.frame_id == frame_id
    assert (decoded.vector.x, decoded.vector.y, decoded.vector.z) == values
    assert cdr.unpack_vector3_stamped(theirs) == (stamp_ns, *values)
    wrench = packer.torque_stamped(stamp_ns, *values)
    theirs = serialize_message(torque_stamped(stamp_ns, values, frame_id))
    assert same_but_padding(wrench, theirs, padding_of(frame_id))
    decoded = deserialize_message(wrench, WrenchStamped)
    assert (decoded.wrench.torque.x, decoded.wrench.torque.y, decoded.wrench.torque.z) == values
    assert (decoded.wrench.force.x, decoded.wrench.force.y, decoded.wrench.force.z) == (0, 0, 0)
    assert cdr.unpack_wrench_torque(theirs) == (stamp_ns, *values)


@pytest.mark.parametrize('stamp_ns', STAMPS)
def test_clock_matches_rclpy(stamp_ns):
    ours = cdr.clock(stamp_ns)
    assert ours == serialize_message(Clock(clock=stamp_from_ns(stamp_ns)))
    assert cdr.unpack_stamp_ns(ours) == stamp_ns


def test_every_contract_codec_speaks_its_topic_type():
    """Each topic's codec packs what rclpy reads as that topic's type, and reads it back."""
    from rlv_common import contract
    stamp_ns, values = 1_500_000_123, (1.0, -2.5, 3.25)
    coded = [topic for topic in contract.RECORDED_TOPICS + (contract.RECORDER_ACK,)
             if topic.codec is not None]
    assert {contract.CLOCK, contract.ATTITUDE, contract.TORQUE_COMMAND,
            contract.AIR_DATA} <= set(coded)
    for topic in coded:
        if topic.msg_type is Clock:
            data = topic.codec.encode(stamp_ns)
            assert ns_from_stamp(deserialize_message(data, Clock).clock) == stamp_ns
            assert topic.codec.decode(data) == stamp_ns
            continue
        data = topic.codec.encode(stamp_ns, *values)
        decoded = deserialize_message(data, topic.msg_type)
        assert ns_from_stamp(decoded.header.stamp) == stamp_ns, topic.name
        expected_frame = (contract.FLIGHT_PATH_FRAME_ID if topic in (contract.FLIGHT_PATH,
                                                                     contract.AIR_DATA)
                          else contract.BODY_FRAME_ID)
        assert decoded.header.frame_id == expected_frame, topic.name
        vector = decoded.wrench.torque if topic.msg_type is WrenchStamped else decoded.vector
        assert (vector.x, vector.y, vector.z) == values, topic.name
        assert topic.codec.decode(data) == (stamp_ns, *values), topic.name


def random_status(rng):
    from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

    def text(letters='plant é/'):
        return ''.join(rng.choice(list(letters)) for _ in range(rng.integers(0, 12)))
    return DiagnosticStatus(level=bytes([int(rng.integers(0, 4))]), name=text(),
                            message=text(), hardware_id=text(),
                            values=[KeyValue(key=text(), value=text())
                                    for _ in range(rng.integers(0, 8))])


def random_fix(rng):
    from sensor_msgs.msg import NavSatFix
    fix = NavSatFix()
    fix.header.stamp = stamp_from_ns(int(rng.integers(0, 2**40)))
    fix.header.frame_id = 'rlv/' * int(rng.integers(0, 4))
    fix.status.status, fix.status.service = int(rng.integers(-2, 3)), int(rng.integers(0, 16))
    fix.latitude, fix.longitude, fix.altitude = (float(value) for value in rng.normal(size=3))
    fix.position_covariance = [float(value) for value in rng.normal(size=9)]
    fix.position_covariance_type = int(rng.integers(0, 4))
    return fix


@pytest.mark.parametrize('topic_name, make', [('PLANT_STATUS', random_status),
                                              ('GEODETIC', random_fix)])
def test_the_message_codecs_read_and_write_what_rclpy_does(topic_name, make):
    """The plant status and the geodetic fix without a ROS runtime (bag reading, the direct
    engine's bag): each way against rclpy's serialisation, on 300 random messages."""
    import numpy as np

    from rlv_common import contract
    topic = getattr(contract, topic_name)
    rng = np.random.default_rng(7)
    for _ in range(300):
        msg = make(rng)
        theirs, ours = serialize_message(msg), topic.message_codec.encode(msg)
        assert len(ours) == len(theirs)          # the same layout; rclpy's padding is undefined
        assert deserialize_message(ours, topic.msg_type) == msg
        assert topic.message_codec.decode(theirs) == msg


def test_a_truncated_or_foreign_message_is_a_cdr_error():
    from rlv_common import contract
    data = serialize_message(random_status(__import__('numpy').random.default_rng(1)))
    for broken in (data[:3], b'\x02\x00' + data[2:], data[:-1] if len(data) > 8 else b''):
        with pytest.raises(cdr.CdrError):
            contract.PLANT_STATUS.message_codec.decode(broken)


def test_the_contract_qos_is_what_its_rclpy_profile_offers():
    from rlv_recording.bag_format import contract_qos_map, offered_qos_map

    from rlv_common import contract
    from rlv_common.ros_qos import profile
    for qos in (contract.CONTROL_LOOP_QOS, contract.LATCHED_QOS,
                contract.CONTROLLER_OUTPUT_READER_QOS):
        assert contract_qos_map(qos) == offered_qos_map(profile(qos))
