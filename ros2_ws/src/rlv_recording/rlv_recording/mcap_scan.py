"""The records of an MCAP file parsed with their integrity checked (no rclpy import).

What a record must hold to be read: a chunk's records against its ``uncompressed_crc``, the
summary against the footer's CRC (0: not written, not checked), every length, count and
string against the bytes that hold it, a chunk's time range and its message indexes against
the messages it holds. Whatever does not hold is a ``CorruptRecording``: one line naming the
file, the byte offset and, for a chunk, the topics it held. ``mcap_walk`` walks the data
section with these (and checks its CRC); ``bag_reader`` is the interface, ``recover``
included: what it could not read is a ``Loss``, said, never silent.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field
from typing import NamedTuple

from rlv_recording.run_layout import RunDataError

MAGIC = b'\x89MCAP0\r\n'
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL = 0x01, 0x02, 0x03, 0x04
OP_MESSAGE, OP_CHUNK = 0x05, 0x06
OP_MESSAGE_INDEX, OP_CHUNK_INDEX, OP_ATTACHMENT, OP_STATISTICS = 0x07, 0x08, 0x09, 0x0B
OP_METADATA, OP_DATA_END = 0x0C, 0x0F
OP_ATTACHMENT_INDEX, OP_METADATA_INDEX, OP_SUMMARY_OFFSET = 0x0A, 0x0D, 0x0E
# Records the data section may hold (the spec's; opcodes from 0x80 are user records, skipped).
DATA_SECTION_OPS = {OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_MESSAGE_INDEX,
                    OP_ATTACHMENT, OP_METADATA, OP_DATA_END}
SUMMARY_OPS = {OP_SCHEMA, OP_CHANNEL, OP_CHUNK_INDEX, OP_ATTACHMENT_INDEX, OP_STATISTICS,
               OP_METADATA_INDEX, OP_SUMMARY_OFFSET}
USER_OPCODES = 0x80
RECORD_PREFIX = struct.Struct('<BQ')            # opcode, body length
FOOTER_BODY = struct.Struct('<QQI')             # summary start, summary offset start, CRC
FOOTER_SIZE = RECORD_PREFIX.size + FOOTER_BODY.size
MESSAGE_FIXED = struct.Struct('<HIQQ')          # channel, sequence, log time, publish time
CHUNK_FIXED = struct.Struct('<QQQI')            # start, end, uncompressed size, CRC
DECOMPRESSORS = {'': None, 'zstd': 'zstandard', 'lz4': 'lz4.frame'}
NS_PER_S = 1e9


class CorruptRecording(RunDataError):
    """A bag whose bytes are not what its writer wrote: a CRC mismatch, a record that does
    not decode, a cut inside a record. One line: file, byte offset, what, the topics."""

    def __init__(self, path: str, offset: int, problem: str, topics=()):
        self.path, self.offset, self.problem, self.topics = path, offset, problem, tuple(topics)
        held = f'; it held {", ".join(self.topics)}' if self.topics else ''
        super().__init__(f'{path}: corrupt recording at byte {offset}: {problem}{held}')


class BadField(Exception):
    """A field that does not fit its record (internal: becomes a CorruptRecording)."""

    def __init__(self, problem: str, offset: int):
        super().__init__(problem)
        self.problem, self.offset = problem, offset


class Fields:
    """Reads a record's fields from ``data[start:end]``; every read within those bounds."""

    def __init__(self, data, start: int, end: int, base: int = 0):
        self.data, self.at, self.end, self.base = data, start, end, base

    def take(self, fmt: struct.Struct):
        if self.at + fmt.size > self.end:
            raise BadField(f'a field runs past its record ({fmt.size} bytes wanted, '
                       f'{self.end - self.at} left)', self.base + self.at)
        values = fmt.unpack_from(self.data, self.at)
        self.at += fmt.size
        return values

    def bytes(self, length: int) -> bytes:
        if length > self.end - self.at:
            raise BadField(f'a field of {length} bytes runs past its record '
                       f'({self.end - self.at} left)', self.base + self.at)
        value = bytes(self.data[self.at:self.at + length])
        self.at += length
        return value

    def u16(self) -> int:
        return self.take(_U16)[0]

    def u32(self) -> int:
        return self.take(_U32)[0]

    def u64(self) -> int:
        return self.take(_U64)[0]

    def string(self) -> str:
        at = self.base + self.at
        try:
            return self.bytes(self.u32()).decode('utf-8')
        except UnicodeDecodeError:
            raise BadField('a string is not UTF-8', at) from None

    def blob(self) -> bytes:
        return self.bytes(self.u32())

    def map_end(self) -> int:
        length = self.u32()
        if length > self.end - self.at:
            raise BadField(f'a map of {length} bytes runs past its record', self.base + self.at)
        return self.at + length


_U16, _U32, _U64 = struct.Struct('<H'), struct.Struct('<I'), struct.Struct('<Q')
_MAP_ENTRY_INDEX = struct.Struct('<QQ')           # log time, offset
_CHANNEL_COUNT = struct.Struct('<HQ')


@dataclass(frozen=True)
class ChannelInfo:
    id: int
    topic: str
    message_encoding: str
    schema_name: str            # '' without a schema
    schema_encoding: str
    schema_data: bytes


class RawMessage(NamedTuple):
    channel_id: int
    sequence: int
    log_time: int
    publish_time: int
    data: bytes
    offset: int         # the message record's byte in the file (a compressed chunk's own)


@dataclass
class Loss:
    """What ``recover`` could not read: a damaged chunk, or the rest of a cut file."""
    offset: int
    problem: str
    messages: int | None            # None: not known (the index went with it)
    start_ns: int | None = None
    end_ns: int | None = None
    topics: tuple = ()


@dataclass
class Summary:
    channels: dict = field(default_factory=dict)       # id -> (topic, encoding, schema id)
    schemas: dict = field(default_factory=dict)        # id -> (name, encoding, data)
    chunks: dict = field(default_factory=dict)         # chunk offset -> (start, end, channels)
    channel_counts: dict | None = None                 # the statistics record's, if any


def parse_schema(fields: Fields) -> tuple[int, tuple]:
    return fields.u16(), (fields.string(), fields.string(), fields.blob())


def parse_channel(fields: Fields) -> tuple[int, tuple]:
    channel_id, schema_id = fields.u16(), fields.u16()
    topic, encoding = fields.string(), fields.string()
    end = fields.map_end()
    while fields.at < end:
        fields.string()
        fields.string()
    if fields.at != end:
        raise BadField('channel metadata does not end where its length says', fields.base + end)
    return channel_id, (topic, encoding, schema_id)


def read_footer(stream, size: int):
    """(footer offset, summary start, summary CRC), or None for a file without a footer."""
    if size < 2 * len(MAGIC) + FOOTER_SIZE:
        return None
    stream.seek(size - len(MAGIC) - FOOTER_SIZE)
    tail = stream.read(FOOTER_SIZE + len(MAGIC))
    if tail[-len(MAGIC):] != MAGIC:
        return None
    opcode, length = RECORD_PREFIX.unpack_from(tail)
    if opcode != OP_FOOTER or length != FOOTER_BODY.size:
        return None
    summary_start, _, summary_crc = FOOTER_BODY.unpack_from(tail, RECORD_PREFIX.size)
    return size - len(MAGIC) - FOOTER_SIZE, summary_start, summary_crc


def read_summary(path: str, stream, footer_offset: int, summary_start: int,
                 summary_crc: int) -> Summary:
    """The summary section, CRC checked; CorruptRecording where it does not hold."""
    start = summary_start or footer_offset
    if not len(MAGIC) <= start <= footer_offset:
        raise CorruptRecording(path, footer_offset, f'the footer points its summary at byte '
                                                    f'{summary_start}, outside the file')
    stream.seek(start)
    data = stream.read(footer_offset + RECORD_PREFIX.size + 16 - start)
    if summary_crc and zlib.crc32(data) != summary_crc:
        raise CorruptRecording(path, start, f'the summary section (bytes {start}..'
                                            f'{footer_offset}) fails its CRC')
    summary = Summary()
    at, end = 0, footer_offset - start
    try:
        while at < end:
            opcode, length = _prefix(data, at, end, start)
            fields = Fields(data, at + RECORD_PREFIX.size, at + RECORD_PREFIX.size + length,
                            start)
            if opcode not in SUMMARY_OPS and opcode < USER_OPCODES:
                raise BadField(f'record opcode 0x{opcode:02x} does not belong in a summary',
                           start + at)
            if opcode == OP_SCHEMA:
                schema_id, schema = parse_schema(fields)
                summary.schemas[schema_id] = schema
            elif opcode == OP_CHANNEL:
                channel_id, channel = parse_channel(fields)
                summary.channels[channel_id] = channel
            elif opcode == OP_CHUNK_INDEX:
                chunk_start, chunk_end, chunk_offset = fields.u64(), fields.u64(), fields.u64()
                fields.u64()
                index_end = fields.map_end()
                channels = []
                while fields.at < index_end:
                    channels.append(fields.take(_CHANNEL_COUNT)[0])
                summary.chunks[chunk_offset] = (chunk_start, chunk_end, tuple(channels))
            elif opcode == OP_STATISTICS:
                fields.u64(), fields.u16()
                for _ in range(4):      # channel, attachment, metadata, chunk counts
                    fields.u32()
                fields.u64(), fields.u64()
                counts_end = fields.map_end()
                summary.channel_counts = {}
                while fields.at < counts_end:
                    channel_id, count = fields.take(_CHANNEL_COUNT)
                    summary.channel_counts[channel_id] = count
            at += RECORD_PREFIX.size + length
    except BadField as bad:
        raise CorruptRecording(path, bad.offset, f'summary section: {bad.problem}') from None
    return summary


def _prefix(data, at: int, end: int, base: int) -> tuple[int, int]:
    if at + RECORD_PREFIX.size > end:
        raise BadField(f'a record header runs past the section ({end - at} bytes left)', base + at)
    opcode, length = RECORD_PREFIX.unpack_from(data, at)
    if length > end - at - RECORD_PREFIX.size:
        raise BadField(f'a record (opcode 0x{opcode:02x}) of {length} bytes runs past the '
                   f'section ({end - at - RECORD_PREFIX.size} bytes left)', base + at)
    return opcode, length


@dataclass
class _Chunk:
    offset: int
    start_ns: int
    end_ns: int
    messages: list                  # RawMessage
    channels: list                  # (id, (topic, encoding, schema id))
    schemas: list                   # (id, (name, encoding, data))
    positions: dict                 # record offset in the chunk -> (channel, log time)


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    if compression not in DECOMPRESSORS:
        raise BadField(f'unknown chunk compression {compression!r}', 0)
    if not compression:
        return data
    import importlib
    module = importlib.import_module(DECOMPRESSORS[compression])
    try:
        return (module.decompress(data, size) if compression == 'zstd'
                else module.decompress(data))
    except Exception as error:  # noqa: BLE001 - each codec has its own error types
        raise BadField(f'the {compression} chunk does not decompress ({error})', 0) from None


def parse_chunk(body: bytes, offset: int) -> _Chunk:
    """A chunk record's body (``offset``: the record's byte in the file), its records CRC
    checked; BadField (offset in the file) where anything does not hold."""
    base = offset + RECORD_PREFIX.size
    fields = Fields(body, 0, len(body), base)
    start_ns, end_ns, size, crc = fields.take(CHUNK_FIXED)
    compression = fields.string()
    records_length = fields.u64()
    if records_length != len(body) - fields.at:
        raise BadField(f'the chunk says {records_length} bytes of records, its record holds '
                   f'{len(body) - fields.at}', base + fields.at - 8)
    records_at = fields.at
    try:
        records = _decompress(compression, body[records_at:], size)
    except BadField as bad:
        raise BadField(bad.problem, offset) from None
    if len(records) != size:
        raise BadField(f'the chunk says {size} bytes of records uncompressed, it holds '
                   f'{len(records)}', offset)
    if crc and zlib.crc32(records) != crc:
        raise BadField(f'the chunk fails its CRC (records 0x{zlib.crc32(records):08x}, written '
                   f'0x{crc:08x})', offset)
    # Offsets of a record in the file where the chunk is stored as it is.
    record_base = base + records_at if not compression else None
    chunk = _Chunk(offset, start_ns, end_ns, [], [], [], {})
    at, end = 0, len(records)
    while at < end:
        where = offset if record_base is None else record_base
        opcode, length = _prefix(records, at, end, where)
        body_at = at + RECORD_PREFIX.size
        record_fields = Fields(records, body_at, body_at + length, where)
        if opcode == OP_MESSAGE:
            channel_id, sequence, log_time, publish_time = record_fields.take(MESSAGE_FIXED)
            chunk.messages.append(RawMessage(
                channel_id, sequence, log_time, publish_time,
                bytes(records[record_fields.at:body_at + length]),
                offset if record_base is None else record_base + at))
            chunk.positions[at] = (channel_id, log_time)
        elif opcode == OP_CHANNEL:
            chunk.channels.append(parse_channel(record_fields))
        elif opcode == OP_SCHEMA:
            chunk.schemas.append(parse_schema(record_fields))
        elif opcode < USER_OPCODES:
            raise BadField(f'record opcode 0x{opcode:02x} does not belong in a chunk', where + at)
        at = body_at + length
    if chunk.messages:
        times = [message.log_time for message in chunk.messages]
        if (min(times), max(times)) != (start_ns, end_ns):
            raise BadField(f'the chunk says its messages span {start_ns}..{end_ns} ns, they span '
                       f'{min(times)}..{max(times)}', offset)
    return chunk


def check_message_index(body: bytes, offset: int, chunk: _Chunk) -> int:
    """A message index record after ``chunk``: its channel, once each message it lists is
    the chunk's message at that offset with that log time (BadField otherwise)."""
    fields = Fields(body, 0, len(body), offset + RECORD_PREFIX.size)
    channel_id = fields.u16()
    end = fields.map_end()
    while fields.at < end:
        log_time, position = fields.take(_MAP_ENTRY_INDEX)
        if chunk.positions.get(position) != (channel_id, log_time):
            raise BadField(f'the message index of channel {channel_id} lists a message at byte '
                       f'{position} of the chunk at byte {chunk.offset} that is not there',
                       offset)
    if fields.at != len(body):
        raise BadField('a message index does not end where its length says', offset)
    return channel_id


def index_entries(body: bytes) -> tuple[int, int] | None:
    """(channel, messages listed) of a message index record; None if it does not decode."""
    try:
        fields = Fields(body, 0, len(body))
        channel_id = fields.u16()
        length = fields.u32()
    except BadField:
        return None
    return channel_id, length // _MAP_ENTRY_INDEX.size


