"""Hand-packed CDR for the control-loop messages (no rclpy import).

rclpy converts every message object to C and back; for the few fixed-layout
types of the lockstep cycle, ``struct`` packs the same little-endian XCDR1
bytes directly (``tests/graph/test_cdr.py`` checks them against rclpy's own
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
_VECTOR3 = struct.Struct('<3d')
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


class CdrError(ValueError):
    """Bytes that are not the CDR of the expected type (truncated, foreign layout)."""


def unpack_stamp_ns(data: bytes) -> int:
    """The leading builtin_interfaces/Time of a Header-first message or a Clock."""
    try:
        sec, nanosec = _TIME.unpack_from(data, 4)
    except struct.error:
        raise CdrError(f'{len(data)} bytes hold no stamp') from None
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
    """(stamp_ns, x, y, z) of a Vector3Stamped; CdrError for bytes too short for one."""
    try:
        x, y, z = _VECTOR3.unpack_from(data, _payload_offset(data))
    except struct.error:
        raise CdrError(f'{len(data)} bytes are no Vector3Stamped') from None
    return unpack_stamp_ns(data), x, y, z


def unpack_wrench_torque(data: bytes) -> tuple[int, float, float, float]:
    """(stamp_ns, torque x, y, z) of a WrenchStamped; CdrError for bytes too short."""
    try:
        x, y, z = _VECTOR3.unpack_from(data, _payload_offset(data) + 24)
    except struct.error:
        raise CdrError(f'{len(data)} bytes are no WrenchStamped') from None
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


# ---- Any-layout messages, field by field: the plant status and the geodetic fix (the few
# recorded types with variable content), so that reading a bag and writing one in the
# direct engine need no ROS runtime. Alignment counts from the byte after the
# encapsulation header; a big-endian stream (encapsulation 00 00) is read too.
_CDR_BIG_ENDIAN, _CDR_LITTLE_ENDIAN = b'\x00\x00', b'\x00\x01'


def _alignment(fmt: str) -> int:
    """A primitive's CDR alignment is its size (``'9d'``: 8)."""
    return struct.calcsize(fmt.lstrip('0123456789')[0])


class CdrWriter:
    def __init__(self):
        self.parts = [_ENCAPSULATION]
        self.size = 0

    def _align(self, alignment: int) -> None:
        padding = -self.size % alignment
        if padding:
            self.parts.append(b'\x00' * padding)
            self.size += padding

    def put(self, fmt: str, *values) -> None:
        item = struct.Struct('<' + fmt)
        self._align(_alignment(fmt))
        self.parts.append(item.pack(*values))
        self.size += item.size

    def string(self, text: str) -> None:
        data = text.encode('utf-8') + b'\x00'
        self.put('I', len(data))
        self.parts.append(data)
        self.size += len(data)

    def getvalue(self) -> bytes:
        return b''.join(self.parts)


class CdrReader:
    def __init__(self, data: bytes):
        if len(data) < 4 or data[:2] not in (_CDR_BIG_ENDIAN, _CDR_LITTLE_ENDIAN):
            raise CdrError('not a plain CDR stream (encapsulation header)')
        self.data = data
        self.order = '<' if data[:2] == _CDR_LITTLE_ENDIAN else '>'
        self.offset = 4

    def get(self, fmt: str):
        self.offset += -(self.offset - 4) % _alignment(fmt)
        try:
            values = struct.unpack_from(self.order + fmt, self.data, self.offset)
        except struct.error:
            raise CdrError(f'truncated at byte {self.offset}') from None
        self.offset += struct.calcsize(fmt)
        return values if len(values) > 1 else values[0]

    def string(self) -> str:
        length = self.get('I')
        end = self.offset + length
        if length < 1 or end > len(self.data) or self.data[end - 1] != 0:
            raise CdrError(f'a string of {length} bytes at byte {self.offset} does not fit')
        text = self.data[self.offset:end - 1]
        self.offset = end
        try:
            return text.decode('utf-8')
        except UnicodeDecodeError:
            raise CdrError(f'a string at byte {self.offset - length} is not UTF-8') from None


def _put_header(writer: CdrWriter, stamp, frame_id: str) -> None:
    writer.put('iI', stamp.sec, stamp.nanosec)
    writer.string(frame_id)


def _get_header(reader: CdrReader, header) -> None:
    header.stamp.sec, header.stamp.nanosec = reader.get('iI')
    header.frame_id = reader.string()


class DiagnosticStatusCodec:
    """diagnostic_msgs/DiagnosticStatus <-> CDR bytes (the message classes are given)."""

    def __init__(self, status_type, key_value_type):
        self.status_type, self.key_value_type = status_type, key_value_type

    def encode(self, msg) -> bytes:
        writer = CdrWriter()
        writer.put('B', msg.level[0] if isinstance(msg.level, bytes) else msg.level)
        for text in (msg.name, msg.message, msg.hardware_id):
            writer.string(text)
        writer.put('I', len(msg.values))
        for item in msg.values:
            writer.string(item.key)
            writer.string(item.value)
        return writer.getvalue()

    def decode(self, data: bytes):
        reader = CdrReader(data)
        msg = self.status_type()
        msg.level = bytes([reader.get('B')])
        msg.name, msg.message, msg.hardware_id = (reader.string() for _ in range(3))
        count = reader.get('I')
        if count > len(data):
            raise CdrError(f'{count} key-value pairs cannot fit in {len(data)} bytes')
        msg.values = [self.key_value_type(key=reader.string(), value=reader.string())
                      for _ in range(count)]
        return msg


class NavSatFixCodec:
    """sensor_msgs/NavSatFix <-> CDR bytes (the message class is given)."""

    def __init__(self, fix_type):
        self.fix_type = fix_type

    def encode(self, msg) -> bytes:
        writer = CdrWriter()
        _put_header(writer, msg.header.stamp, msg.header.frame_id)
        writer.put('b', msg.status.status)
        writer.put('H', msg.status.service)
        writer.put('3d', msg.latitude, msg.longitude, msg.altitude)
        writer.put('9d', *msg.position_covariance)
        writer.put('B', msg.position_covariance_type)
        return writer.getvalue()

    def decode(self, data: bytes):
        reader = CdrReader(data)
        msg = self.fix_type()
        _get_header(reader, msg.header)
        msg.status.status = reader.get('b')
        msg.status.service = reader.get('H')
        msg.latitude, msg.longitude, msg.altitude = reader.get('3d')
        msg.position_covariance = list(reader.get('9d'))
        msg.position_covariance_type = reader.get('B')
        return msg


def unpack_stamped_any(data: bytes, torque: bool) -> tuple[int, float, float, float]:
    """(stamp_ns, x, y, z) of a Vector3Stamped or a WrenchStamped's torque in either byte
    order and with any frame id (the codecs above read the contract's own layout only)."""
    reader = CdrReader(data)
    sec, nanosec = reader.get('iI')
    reader.string()
    values = reader.get('6d' if torque else '3d')
    x, y, z = values[3:] if torque else values
    return sec * NS_PER_S + nanosec, x, y, z
