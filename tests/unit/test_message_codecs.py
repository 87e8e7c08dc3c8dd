"""The contract's message codecs without a ROS runtime: the plant status and the geodetic
fix round trip, a truncated or foreign stream is a CdrError, and a stamped message is read
in either byte order (tests/graph/test_cdr.py holds them against rclpy's serialisation)."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from sensor_msgs.msg import NavSatFix

from rlv_common import cdr, contract


def statuses(rng, count=200):
    for _ in range(count):
        def text():
            return ''.join(rng.choice(list('plant é/:0')) for _ in range(rng.integers(0, 10)))
        yield DiagnosticStatus(level=bytes([int(rng.integers(0, 4))]), name=text(),
                               message=text(), hardware_id=text(),
                               values=[KeyValue(key=text(), value=text())
                                       for _ in range(rng.integers(0, 6))])


def test_a_plant_status_round_trips_and_every_cut_of_it_is_refused():
    codec = contract.PLANT_STATUS.message_codec
    for msg in statuses(np.random.default_rng(3)):
        data = codec.encode(msg)
        assert codec.decode(data) == msg
        for end in range(len(data)):      # every truncation: an error, never a wrong message
            with pytest.raises(cdr.CdrError):
                codec.decode(data[:end])


def test_a_geodetic_fix_round_trips():
    codec = contract.GEODETIC.message_codec
    rng = np.random.default_rng(5)
    for _ in range(200):
        fix = NavSatFix()
        fix.header.stamp = contract.stamp_from_ns(int(rng.integers(0, 2**40)))
        fix.header.frame_id = 'rlv/' * int(rng.integers(0, 3))
        fix.status.status, fix.status.service = int(rng.integers(-2, 3)), int(
            rng.integers(0, 16))
        fix.latitude, fix.longitude, fix.altitude = (float(v) for v in rng.normal(size=3))
        fix.position_covariance = [float(v) for v in rng.normal(size=9)]
        fix.position_covariance_type = int(rng.integers(0, 4))
        assert codec.decode(codec.encode(fix)) == fix


def test_a_stamped_message_is_read_in_either_byte_order():
    little = contract.ATTITUDE.codec.encode(1_500_000_000, 0.1, -0.2, 0.3)
    assert cdr.unpack_stamped_any(little, torque=False) == (1_500_000_000, 0.1, -0.2, 0.3)
    frame = b'rlv/body_frd\x00'
    big = (b'\x00\x00\x00\x00' + struct.pack('>iII', 1, 500_000_000, len(frame)) + frame
           + b'\x00' * ((-(12 + len(frame))) % 8) + struct.pack('>6d', 0, 0, 0, 4.0, 5.0, 6.0))
    assert cdr.unpack_stamped_any(big, torque=True) == (1_500_000_000, 4.0, 5.0, 6.0)
    with pytest.raises(cdr.CdrError):
        cdr.unpack_stamped_any(b'\x00\x03\x00\x00' + little[4:], torque=False)
