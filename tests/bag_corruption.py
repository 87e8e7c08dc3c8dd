"""Damaged copies of a recorded run, for the fuzz tests and tests/clients/corrupted_runs.py.

The MCAP's regions are found here by walking its record framing with ``struct`` alone (no
reader of the product), so a test's idea of "a bit in a chunk's records" or "a byte of the
statistics" does not depend on the code under test. A damaged copy is a copy of the run
directory whose bag (or settings.json, summary.json, metadata.yaml) has been changed.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import struct
from dataclasses import dataclass

MAGIC = b'\x89MCAP0\r\n'
OPCODES = {0x01: 'header', 0x02: 'footer', 0x03: 'schema', 0x04: 'channel', 0x05: 'message',
           0x06: 'chunk', 0x07: 'message_index', 0x08: 'chunk_index', 0x09: 'attachment',
           0x0A: 'attachment_index', 0x0B: 'statistics', 0x0C: 'metadata',
           0x0D: 'metadata_index', 0x0E: 'summary_offset', 0x0F: 'data_end'}
# A chunk's fields before its records: start and end time, uncompressed size and CRC.
_CHUNK_FIXED = struct.Struct('<QQQI')


@dataclass(frozen=True)
class Region:
    kind: str           # an OPCODES name, 'chunk_records' (what a chunk CRC covers) or 'magic'
    start: int
    end: int            # exclusive
    in_summary: bool    # after the DataEnd record


def mcap_regions(data: bytes) -> list[Region]:
    """Every record of an intact MCAP as a region; a chunk as its fields ('chunk') and its
    records ('chunk_records')."""
    regions = [Region('magic', 0, len(MAGIC), False)]
    offset, in_summary = len(MAGIC), False
    while offset + 9 <= len(data) - len(MAGIC):
        opcode, length = struct.unpack_from('<BQ', data, offset)
        kind = OPCODES[opcode]
        body = offset + 9
        end = body + length
        if kind == 'chunk':
            compression_length = struct.unpack_from('<I', data, body + _CHUNK_FIXED.size)[0]
            records = body + _CHUNK_FIXED.size + 4 + compression_length + 8
            regions += [Region('chunk', offset, records, False),
                        Region('chunk_records', records, end, False)]
        else:
            regions.append(Region(kind, offset, end, in_summary))
        if kind == 'data_end':
            in_summary = True
        offset = end
        if kind == 'footer':
            break
    regions.append(Region('magic', len(data) - len(MAGIC), len(data), True))
    return regions


def data_section_end(regions: list[Region]) -> int:
    """Where the DataEnd record starts: the data section is every byte before it."""
    return next(region.start for region in regions if region.kind == 'data_end')


def flip_bits(data: bytes, bit_positions) -> bytes:
    damaged = bytearray(data)
    for position in bit_positions:
        damaged[position // 8] ^= 1 << (position % 8)
    return bytes(damaged)


def copy_run(run_dir: str, destination: str) -> str:
    """The run's inputs (bag, settings.json, summary.json) copied to ``destination``; its
    outputs (report, figures) are left behind so that a test sees what a command writes."""
    os.makedirs(destination)
    shutil.copytree(os.path.join(run_dir, 'bag'), os.path.join(destination, 'bag'))
    for name in ('settings.json', 'summary.json'):
        source = os.path.join(run_dir, name)
        if os.path.exists(source):
            shutil.copy2(source, os.path.join(destination, name))
    return destination


def bag_file(run_dir: str) -> str:
    return os.path.join(run_dir, 'bag', 'bag_0.mcap')


def tree_digest(root: str) -> dict[str, str]:
    """Relative path -> SHA-256 of every file under ``root`` (a tree before and after)."""
    digests = {}
    for directory, _, files in os.walk(root):
        for name in files:
            path = os.path.join(directory, name)
            with open(path, 'rb') as handle:
                digests[os.path.relpath(path, root)] = hashlib.sha256(handle.read()).hexdigest()
    return digests


def rewrite_bag(source: str, destination: str, schema_names=None, encodings=None,
                foreign=(), crcs: bool = True) -> None:
    """The MCAP ``source`` written anew with the python mcap library (not the bench's
    writer): ``schema_names`` / ``encodings`` (topic -> value) relabel a topic's schema or
    message encoding; ``foreign`` adds channels ``(topic, schema name, encoding, payloads)``
    whose messages go in after the first message of the file; ``crcs=False`` writes no CRC
    at all (as rosbag2 does)."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer
    schema_names, encodings = schema_names or {}, encodings or {}
    with open(source, 'rb') as stream, open(destination, 'wb') as out:
        writer = Writer(out, chunk_size=64 * 1024, compression=CompressionType.NONE,
                        enable_crcs=crcs, enable_data_crcs=False)
        writer.start(profile='ros2', library='tests/bag_corruption.py')
        channels = {}
        first = True
        for schema, channel, message in make_reader(stream).iter_messages(
                log_time_order=False):
            if channel.id not in channels:
                name = schema_names.get(channel.topic, schema.name)
                schema_id = writer.register_schema(name, 'ros2msg', schema.data)
                channels[channel.id] = writer.register_channel(
                    channel.topic, encodings.get(channel.topic, channel.message_encoding),
                    schema_id, channel.metadata)
            writer.add_message(channels[channel.id], message.log_time, message.data,
                               message.publish_time, message.sequence)
            if first:
                first = False
                for topic, type_name, encoding, payloads in foreign:
                    schema_id = writer.register_schema(type_name, 'ros2msg', b'')
                    channel_id = writer.register_channel(topic, encoding, schema_id, {})
                    for payload in payloads:
                        writer.add_message(channel_id, message.log_time, payload,
                                           message.publish_time)
        writer.finish()
