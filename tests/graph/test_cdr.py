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
