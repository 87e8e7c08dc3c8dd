"""The data section of an MCAP walked record by record (no rclpy import): ``mcap_scan``'s
records and checks applied in file order, every message handed out with its channel.

Strict (the default): the first record that does not hold raises ``CorruptRecording``.
With ``recover``: a damaged chunk is skipped (its loss reported to ``on_loss`` once the
message indexes after it have said what it held), a framing that breaks is picked up again
at the next chunk the summary's index knows, and a cut file is read up to the cut.
"""

from __future__ import annotations

import zlib
from typing import Callable, Iterator

from rlv_common.one_line import shown
from rlv_recording.mcap_scan import (
    CHUNK_FIXED,
    DATA_SECTION_OPS,
    MAGIC,
    MESSAGE_FIXED,
    NS_PER_S,
    OP_CHANNEL,
    OP_CHUNK,
    OP_DATA_END,
    OP_HEADER,
    OP_MESSAGE,
    OP_MESSAGE_INDEX,
    OP_SCHEMA,
    RECORD_PREFIX,
    USER_OPCODES,
    BadField,
    ChannelInfo,
    CorruptRecording,
    Fields,
    Loss,
    RawMessage,
    Summary,
    check_message_index,
    index_entries,
    parse_channel,
    parse_chunk,
    parse_schema,
)


class _Pending:
    """A damaged chunk whose message indexes (what it held) may still follow."""

    def __init__(self, offset: int, problem: str, start_ns, end_ns):
        self.loss = Loss(offset, problem, None, start_ns, end_ns)
        self.channel_counts: dict[int, int] = {}


class DataSectionWalk:
    def __init__(self, path: str, summary: Summary | None, data_end_limit: int,
                 finalized: bool, recover: bool, on_loss: Callable[[Loss], None]):
        self.path, self.summary, self.limit = path, summary, data_end_limit
        self.finalized, self.recover, self.on_loss = finalized, recover, on_loss
        self.schemas: dict[int, tuple] = {}
        self.channels: dict[int, ChannelInfo] = {}
        self.pending: _Pending | None = None
        self.last_chunk = None              # the chunk its message indexes are checked against
        self.crc_valid = True               # false once the walk skipped or lost bytes
        self.undefined: dict[int, int] = {}   # recover: messages of a channel never defined

    # ------------------------------------------------------------------ failures

    def _fail(self, offset: int, problem: str, topics=()):
        raise CorruptRecording(self.path, offset, problem, topics)

    def _topics(self, channel_ids) -> tuple:
        names = set()
        for channel_id in channel_ids:
            if channel_id in self.channels:
                names.add(shown(self.channels[channel_id].topic))
            elif self.summary is not None and channel_id in self.summary.channels:
                names.add(shown(self.summary.channels[channel_id][0]))
        return tuple(sorted(names))

    def _settle_pending(self) -> None:
        """The damaged chunk's error (strict) or loss (recover), with what it held."""
        pending, self.pending = self.pending, None
        if pending is None:
            return
        loss = pending.loss
        channels = set(pending.channel_counts)
        indexed = self.summary.chunks.get(loss.offset) if self.summary else None
        if indexed is not None:             # the summary's index is CRC-checked: its times
            loss.start_ns, loss.end_ns = indexed[0], indexed[1]
            channels |= set(indexed[2])
        loss.topics = self._topics(channels)
        if pending.channel_counts:
            loss.messages = sum(pending.channel_counts.values())
        if not self.recover:
            span = ('' if loss.start_ns is None else
                    f', its messages from t = {loss.start_ns / NS_PER_S:.3f} to '
                    f'{loss.end_ns / NS_PER_S:.3f} s')
            self._fail(loss.offset, loss.problem + span, loss.topics)
        self.crc_valid = False      # the data-section CRC can only repeat what was said
        self.on_loss(loss)

    def _broken_framing(self, offset: int, problem: str) -> int | None:
        """Where the walk goes on after a record that cannot be framed (None: it stops)."""
        self._settle_pending()
        if not self.recover:
            self._fail(offset, problem)
        self.crc_valid = False
        later = sorted(chunk for chunk in (self.summary.chunks if self.summary else ())
                       if chunk > offset)
        if later:
            self.on_loss(Loss(offset, f'{problem}; read on at the next indexed chunk '
                                      f'(byte {later[0]})', None))
            return later[0]
        self.on_loss(Loss(offset, f'{problem}; the rest of the file cannot be read', None))
        return None

    def _cut(self, stream, offset: int, opcode: int | None) -> None:
        """A file that ends inside the record at ``offset`` (recover only)."""
        self._settle_pending()
        start_ns = end_ns = None
        if opcode == OP_CHUNK:
            stream.seek(offset + RECORD_PREFIX.size)
            head = stream.read(CHUNK_FIXED.size)
            if len(head) == CHUNK_FIXED.size:
                start_ns, end_ns = CHUNK_FIXED.unpack(head)[:2]
        what = 'a chunk' if opcode == OP_CHUNK else 'a record'
        self.on_loss(Loss(offset, f'the file ends inside {what}', None, start_ns, end_ns))

    # ------------------------------------------------------------------ records

    def _channel(self, channel_id: int, channel: tuple, offset: int) -> None:
        topic, encoding, schema_id = channel
        if self.summary is not None and not self.recover:
            listed = self.summary.channels.get(channel_id)
            if listed is not None and listed != channel:
                self._fail(offset, f'channel {channel_id} is {shown(topic)} here and '
                                   f'{shown(listed[0])} in the summary')
        schema = self.schemas.get(schema_id)
        if schema is None and self.summary is not None:
            schema = self.summary.schemas.get(schema_id)
        if schema is None and schema_id != 0:
            if not self.recover:
                self._fail(offset, f'channel {channel_id} ({shown(topic)}) names schema '
                                   f'{schema_id}, '
                                   f'which no schema record defines')
            schema = ('', '', b'')
        name, schema_encoding, data = schema or ('', '', b'')
        self.channels[channel_id] = ChannelInfo(channel_id, topic, encoding, name,
                                                schema_encoding, data)

    def _resolve(self, message: RawMessage) -> ChannelInfo | None:
        channel = self.channels.get(message.channel_id)
        if channel is None and self.summary is not None and \
                message.channel_id in self.summary.channels:
            self._channel(message.channel_id, self.summary.channels[message.channel_id],
                          message.offset)
            channel = self.channels[message.channel_id]
        if channel is None:
            if not self.recover:
                self._fail(message.offset, f'a message of channel {message.channel_id}, '
                                           f'which no channel record defines')
            self.undefined[message.channel_id] = self.undefined.get(message.channel_id, 0) + 1
        return channel

    def _chunk(self, body: bytes, offset: int):
        try:
            chunk = parse_chunk(body, offset)
        except BadField as bad:
            start_ns = end_ns = None
            if len(body) >= CHUNK_FIXED.size:
                start_ns, end_ns = CHUNK_FIXED.unpack_from(body)[:2]
            self.pending = _Pending(offset, bad.problem if bad.offset == offset else
                                    f'{bad.problem} (at byte {bad.offset})', start_ns, end_ns)
            self.last_chunk = None
            return []
        for schema_id, schema in chunk.schemas:
            self.schemas[schema_id] = schema
        for channel_id, channel in chunk.channels:
            self._channel(channel_id, channel, offset)
        self.last_chunk = chunk
        return chunk.messages

    def _message_index(self, body: bytes, offset: int) -> None:
        if self.pending is not None:
            entries = index_entries(body)
            if entries is not None:
                channel_id, count = entries
                self.pending.channel_counts[channel_id] = count
            return
        if self.last_chunk is None:
            return              # an index of an unchunked message, or after a skipped range
        try:
            check_message_index(body, offset, self.last_chunk)
        except BadField as bad:
            if not self.recover:
                self._fail(bad.offset, bad.problem)
            self.on_loss(Loss(bad.offset, f'{bad.problem} (its chunk passed its CRC and was '
                                          f'read)', 0))

    def _data_end(self, body: bytes, offset: int, crc_before: int) -> None:
        try:
            written = Fields(body, 0, len(body), offset).u32()
        except BadField as bad:
            if not self.recover:
                self._fail(bad.offset, f'DataEnd: {bad.problem}')
            self.on_loss(Loss(offset, f'DataEnd: {bad.problem}', 0))
            return
        if written and self.crc_valid and written != crc_before:
            problem = (f'the data section fails its CRC (bytes 0..{offset}: 0x{crc_before:08x}, '
                       f'written 0x{written:08x})')
            if not self.recover:
                self._fail(offset, problem)
            self.on_loss(Loss(offset, f'{problem}; every chunk read passed its own CRC', 0))

    # ------------------------------------------------------------------ the walk

    def messages(self) -> Iterator[tuple[ChannelInfo, RawMessage]]:
        with open(self.path, 'rb') as stream:
            if stream.read(len(MAGIC)) != MAGIC:
                raise CorruptRecording(self.path, 0, 'not an MCAP file (no magic)')
            offset, crc = len(MAGIC), zlib.crc32(MAGIC)
            while True:
                if offset >= self.limit:
                    self._settle_pending()
                    if self.finalized:
                        self._fail(offset, 'the data section ends without its DataEnd record')
                    return                      # a file cut where a record ended
                prefix = stream.read(RECORD_PREFIX.size)
                if len(prefix) < RECORD_PREFIX.size:
                    return self._cut(stream, offset, None)
                opcode, length = RECORD_PREFIX.unpack(prefix)
                problem = None
                if offset == len(MAGIC) and opcode != OP_HEADER:
                    problem = f'the first record is opcode 0x{opcode:02x}, not a header'
                elif offset > len(MAGIC) and opcode not in DATA_SECTION_OPS \
                        and opcode < USER_OPCODES:
                    problem = f'record opcode 0x{opcode:02x} does not belong in the data section'
                elif length > self.limit - offset - RECORD_PREFIX.size:
                    if not self.finalized:
                        return self._cut(stream, offset, opcode)
                    problem = (f'a record (opcode 0x{opcode:02x}) of {length} bytes runs past '
                               f'the data section')
                if problem is not None:
                    resume = self._broken_framing(offset, problem)
                    if resume is None:
                        return
                    offset = resume
                    stream.seek(offset)
                    continue
                body = stream.read(length)
                crc_before = crc
                crc = zlib.crc32(body, zlib.crc32(prefix, crc))
                if opcode != OP_MESSAGE_INDEX:
                    self._settle_pending()
                if opcode == OP_CHUNK:
                    for message in self._chunk(body, offset):
                        channel = self._resolve(message)
                        if channel is not None:
                            yield channel, message
                elif opcode == OP_MESSAGE_INDEX:
                    self._message_index(body, offset)
                elif opcode == OP_MESSAGE:
                    message = self._unchunked_message(body, offset)
                    channel = None if message is None else self._resolve(message)
                    if channel is not None:
                        yield channel, message
                elif opcode in (OP_SCHEMA, OP_CHANNEL):
                    self._definition(opcode, body, offset)
                elif opcode == OP_DATA_END:
                    self._data_end(body, offset, crc_before)
                    break
                offset += RECORD_PREFIX.size + length
        if self.undefined:
            self.on_loss(Loss(offset, 'messages of channels no readable channel record '
                                      f'defines ({", ".join(map(str, sorted(self.undefined)))})',
                              sum(self.undefined.values())))

    def _unchunked_message(self, body: bytes, offset: int) -> RawMessage | None:
        try:
            channel_id, sequence, log_time, publish_time = Fields(
                body, 0, len(body), offset).take(MESSAGE_FIXED)
        except BadField as bad:
            if not self.recover:
                self._fail(bad.offset, f'message: {bad.problem}')
            self.on_loss(Loss(offset, f'message: {bad.problem}', 1))
            return None
        return RawMessage(channel_id, sequence, log_time, publish_time,
                          bytes(body[MESSAGE_FIXED.size:]), offset)

    def _definition(self, opcode: int, body: bytes, offset: int) -> None:
        fields = Fields(body, 0, len(body), offset + RECORD_PREFIX.size)
        try:
            if opcode == OP_SCHEMA:
                schema_id, schema = parse_schema(fields)
                self.schemas[schema_id] = schema
            else:
                channel_id, channel = parse_channel(fields)
                self._channel(channel_id, channel, offset)
        except BadField as bad:
            if not self.recover:
                self._fail(bad.offset, bad.problem)
            self.on_loss(Loss(bad.offset, bad.problem, 0))
