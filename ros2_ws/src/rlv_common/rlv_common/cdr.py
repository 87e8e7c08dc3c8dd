"""Hand-packed CDR for the control-loop messages (no rclpy import).

rclpy converts every message object to C and back; for the few fixed-layout
types of the lockstep cycle, ``struct`` packs the same little-endian XCDR1
bytes directly (``tests/test_cdr.py`` checks them against rclpy's own
serialisation), and publishers / raw subscriptions carry the bytes.

Each contract topic carries its codec (``contract.ATTITUDE.codec.encode(...)``):
``StampedCodec`` or ``ClockCodec``. Nodes and the recorder use
those and ``unpack_stamp_ns``; nothing else unpacks CDR by hand.

Layout after the 4-byte encapsulation header (00 01 00 00), aligned from
there: Time = int32 sec, uint32 nanosec; string = uint32 length (with the
NUL), chars, NUL; float64 aligned to 8.
"""

from __future__ import annotations

import struct

_ENCAPSULATION = b'\x00\x01\x00\x00'
_TIME = struct.Struct('<iI')
_HEADER_START = struct.Struct('<iII')        # sec, nanosec, frame_id length
NS_PER_S = 1_000_000_000


class StampedPacker:
    """Packs Vector3Stamped / WrenchStamped for one frame id; caches the header layout."""

    def __init__(self, frame_id: str):
        self.frame_id = frame_id
        text = frame_id.encode('utf-8') + b'\x00'
        self._text = text
        self._padding = b'\x00' * ((-(12 + len(text))) % 8)
        self._vector3 = struct.Struct('<3d')
        self._wrench = struct.Struct('<6d')

    def _header(self, stamp_ns: int) -> bytes:
        return (_ENCAPSULATION + _HEADER_START.pack(stamp_ns // NS_PER_S, stamp_ns % NS_PER_S,
                                                    len(self._text))
                + self._text + self._padding)

    def vector3_stamped(self, stamp_ns: int, x: float, y: float, z: float) -> bytes:
        return self._header(stamp_ns) + self._vector3.pack(x, y, z)

    def torque_stamped(self, stamp_ns: int, torque_x: float, torque_y: float,
                       torque_z: float) -> bytes:
        """WrenchStamped with zero force and the given torque (N m)."""
        return self._header(stamp_ns) + self._wrench.pack(0.0, 0.0, 0.0, torque_x, torque_y,
                                                          torque_z)


def clock(stamp_ns: int) -> bytes:
    return _ENCAPSULATION + _TIME.pack(stamp_ns // NS_PER_S, stamp_ns % NS_PER_S)


def unpack_stamp_ns(data: bytes) -> int:
    """The leading builtin_interfaces/Time of a Header-first message or a Clock."""
    sec, nanosec = _TIME.unpack_from(data, 4)
    return sec * NS_PER_S + nanosec


def has_frame_id(data: bytes, frame_id: str) -> bool:
    """Whether a Header-first message carries ``frame_id`` (its CDR string, NUL-ended)."""
    text = frame_id.encode('utf-8') + b'\x00'
    return (len(data) >= 16 + len(text)
            and struct.unpack_from('<I', data, 12)[0] == len(text)
            and data[16:16 + len(text)] == text)


def _payload_offset(data: bytes) -> int:
    length = struct.unpack_from('<I', data, 12)[0]
    end = 16 + length                           # 4 encapsulation + 12 header bytes + string
    return end + (-(end - 4)) % 8


def unpack_vector3_stamped(data: bytes) -> tuple[int, float, float, float]:
    """(stamp_ns, x, y, z) of a Vector3Stamped."""
    x, y, z = struct.unpack_from('<3d', data, _payload_offset(data))
    return unpack_stamp_ns(data), x, y, z


def unpack_wrench_torque(data: bytes) -> tuple[int, float, float, float]:
    """(stamp_ns, torque x, y, z) of a WrenchStamped."""
    x, y, z = struct.unpack_from('<3d', data, _payload_offset(data) + 24)
    return unpack_stamp_ns(data), x, y, z


class StampedCodec:
    """A Header-first topic with a fixed frame id: (stamp_ns, x, y, z) <-> CDR bytes.

    Vector3Stamped, or with ``torque=True`` a WrenchStamped whose force is zero.
    ``encode`` / ``decode`` are the packing functions themselves (no extra call).
    """

    def __init__(self, frame_id: str, torque: bool = False):
        packer = StampedPacker(frame_id)
        self.encode = packer.torque_stamped if torque else packer.vector3_stamped
        self.decode = unpack_wrench_torque if torque else unpack_vector3_stamped


class ClockCodec:
    """rosgraph_msgs/Clock: stamp_ns <-> CDR bytes."""

    encode = staticmethod(clock)
    decode = staticmethod(unpack_stamp_ns)
