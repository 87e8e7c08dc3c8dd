"""Writes a rosbag2 (Jazzy, storage mcap) bag directory (no rclpy import).

``<bag_dir>/<basename>_0.mcap`` and ``<bag_dir>/metadata.yaml``, laid out as
``ros2 bag record -s mcap --use-sim-time`` lays them out (docs/design.md §9): profile ``ros2``,
``ros2msg`` schemas in rosbag2's text layout, ``cdr`` messages with sequence 0, channel
metadata ``offered_qos_profiles`` and ``topic_type_hash``, the ``rosbag2`` metadata
record (``serialized_metadata``) at open and at close, schema and channel records written
just before their channel's first message, ``metadata.yaml`` version 9 at close.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Callable

from mcap.writer import CompressionType, IndexType, Writer

from rlv_recording import bag_format
from rlv_recording.message_definitions import ros2msg_schema

COMPRESSIONS = {'none': CompressionType.NONE, 'zstd': CompressionType.ZSTD,
                'lz4': CompressionType.LZ4}
DEFAULT_CHUNK_SIZE_BYTES = 768 * 1024        # rosbag2's mcap default (libmcap chunkSize)
LIBRARY = 'rlv_sil bag_writer (python mcap)'

# describe(topic, type) -> (offered QoS profile maps, RIHS01 type hash or '').
Describe = Callable[[str, str], tuple[list, str]]


class BagWriteError(OSError):
    """The disk refused the bag (full, a file-size limit): one line naming the file."""


@dataclass
class TopicRecord:
    name: str
    type_name: str
    count: int = 0
    channel_id: int | None = None          # registered at its first message
    offered_qos_profiles: list = field(default_factory=list)
    type_description_hash: str = ''


def bag_file_name(bag_dir: str) -> str:
    """``<basename>_0.mcap``, the name rosbag2 gives the first file (reindex needs it)."""
    return f'{os.path.basename(os.path.normpath(bag_dir))}_0.mcap'


class BagWriter:
    """One bag directory; ``close(custom_data)`` finalises the MCAP and writes metadata.yaml.

    ``bag_dir`` must not exist yet (as rosbag2 refuses an existing one).
    """

    def __init__(self, bag_dir: str, describe: Describe, ros_distro: str,
                 chunk_size: int = DEFAULT_CHUNK_SIZE_BYTES, compression: str = 'none'):
        if compression not in COMPRESSIONS:
            raise ValueError(f'compression must be one of {sorted(COMPRESSIONS)}, '
                             f'got {compression!r}')
        os.makedirs(bag_dir)
        self.bag_dir = bag_dir
        self.file_name = bag_file_name(bag_dir)
        self.path = os.path.join(bag_dir, self.file_name)
        self.describe = describe
        self.ros_distro = ros_distro
        self.failure: str | None = None     # set when the disk refused a write
        self._stream = open(self.path, 'wb')
        # No attachment index: rosbag2's libmcap omits empty summary groups. Every CRC the
        # format has (chunk records, summary, data section): the reader checks each.
        self._writer = Writer(self._stream, chunk_size=chunk_size,
                              compression=COMPRESSIONS[compression],
                              index_types=IndexType.ALL & ~IndexType.ATTACHMENT,
                              enable_crcs=True, enable_data_crcs=True)
        self._writer.start(profile='ros2', library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self.topics: dict[str, TopicRecord] = {}
        self.first_log_time_ns: int | None = None
        self.last_log_time_ns: int | None = None
        self.closed = False
        self._add_rosbag2_record({})
        # Header and the open-time record on disk now: a recorder killed inside its first
        # chunk leaves an MCAP that --recover opens (empty), not a file that is none.
        self._stream.flush()

    def add_topic(self, name: str, type_name: str) -> TopicRecord:
        ros2msg_schema(type_name)       # fail now, not at the first message
        record = TopicRecord(name, type_name)
        self.topics[name] = record
        return record

    def _register(self, topic: TopicRecord) -> None:
        topic.offered_qos_profiles, topic.type_description_hash = self.describe(
            topic.name, topic.type_name)
        if topic.type_name not in self._schemas:
            self._schemas[topic.type_name] = self._writer.register_schema(
                name=topic.type_name, encoding='ros2msg',
                data=ros2msg_schema(topic.type_name).encode('utf-8'))
        topic.channel_id = self._writer.register_channel(
            topic=topic.name, message_encoding='cdr', schema_id=self._schemas[topic.type_name],
            metadata={'offered_qos_profiles': bag_format.emit(topic.offered_qos_profiles),
                      'topic_type_hash': topic.type_description_hash})

    def write(self, topic: TopicRecord, data: bytes, log_time_ns: int,
              publish_time_ns: int) -> None:
        try:
            if topic.channel_id is None:
                self._register(topic)
            self._writer.add_message(channel_id=topic.channel_id, log_time=log_time_ns,
                                     data=data, publish_time=publish_time_ns, sequence=0)
        except OSError as error:
            self._fail(error)
        topic.count += 1
        if self.first_log_time_ns is None or log_time_ns < self.first_log_time_ns:
            self.first_log_time_ns = log_time_ns
        if self.last_log_time_ns is None or log_time_ns > self.last_log_time_ns:
            self.last_log_time_ns = log_time_ns

    def information(self, custom_data: dict[str, str]) -> dict:
        """The bag's metadata now (rosbag2's BagMetadata as a map)."""
        if self.first_log_time_ns is None:
            start, duration = bag_format.UNSET_START_NS, 0
        else:
            start, duration = (self.first_log_time_ns,
                               self.last_log_time_ns - self.first_log_time_ns)
        topics = [{'name': topic.name, 'type': topic.type_name,
                   'offered_qos_profiles': topic.offered_qos_profiles,
                   'type_description_hash': topic.type_description_hash,
                   'message_count': topic.count} for topic in self.topics.values()]
        return bag_format.bag_information(topics, self.file_name, start, duration,
                                          custom_data, self.ros_distro)

    def _add_rosbag2_record(self, custom_data: dict[str, str]) -> None:
        self._writer.add_metadata('rosbag2', {
            'serialized_metadata': bag_format.emit(self.information(custom_data))})

    def close(self, custom_data: dict[str, str] | None = None) -> None:
        """As rosbag2's close: the final ``rosbag2`` record (after the last chunk), then
        metadata.yaml, then the MCAP summary."""
        if self.closed:
            return
        self.closed = True
        custom_data = custom_data or {}
        for topic in self.topics.values():
            if topic.channel_id is None:        # no message: described for metadata.yaml only
                topic.offered_qos_profiles, topic.type_description_hash = self.describe(
                    topic.name, topic.type_name)
        if self.failure is not None:
            return                  # what reached the disk stays readable with --recover
        try:
            self._writer.flush()    # closes the open chunk, as libmcap's write(Metadata)
            self._add_rosbag2_record(custom_data)
            with open(os.path.join(self.bag_dir, 'metadata.yaml'), 'w',
                      encoding='utf-8') as handle:
                handle.write(bag_format.metadata_yaml(self.information(custom_data)))
            self._writer.finish()
            self._stream.close()
        except OSError as error:
            self._fail(error)

    def _fail(self, error: OSError) -> None:
        """Stop writing for good: the chunks already on disk are the recording."""
        self.closed = True
        self.failure = f'cannot write {self.path}: {error.strerror or error}'
        try:
            self._stream.close()
        except OSError:
            pass                    # the unwritten tail is lost with the disk, not the rest
        raise BagWriteError(error.errno, self.failure) from None
