"""Reads a recorded bag's MCAP as raw messages (no rclpy import).

The reading half of the bag's one home (``bag_writer`` writes it, docs/design.md §9):
messages in file order as ``(topic, mcap Message)`` with their CDR bytes undecoded, from a
finalized file through its index or, with ``recover``, from a cut one record by record up
to its last complete chunk; and the per-topic counts a finalized file's statistics hold.
Decoding the bytes into values is the reader's business (``rlv_analysis.run_data``).
"""

from __future__ import annotations

import struct

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader

from rlv_recording.run_layout import RunDataError, find_mcap

MCAP_MAGIC = b'\x89MCAP0\r\n'


def _read_summary(mcap_path: str):
    """The file's MCAP summary section, or None when it has none (not finalized)."""
    try:
        with open(mcap_path, 'rb') as stream:
            magic = stream.read(len(MCAP_MAGIC))
    except OSError as error:
        raise RunDataError(f'{mcap_path}: cannot open ({error})') from None
    if magic != MCAP_MAGIC:
        raise RunDataError(f'{mcap_path}: not an MCAP file')
    try:
        with open(mcap_path, 'rb') as stream:
            return make_reader(stream).get_summary()
    except Exception:  # noqa: BLE001 - any failure here means: no usable summary
        return None


def iter_raw_messages(path: str, topics=None, recover: bool = False):
    """Yield ``(topic, mcap Message)`` in file order.

    A finalized file is read through its index. A file without summary (the
    recorder was killed, or the file was cut) is an error unless ``recover``:
    then it is streamed record by record up to the last complete chunk, so a
    crashed run still gives everything written before the crash.
    """
    mcap_path = find_mcap(path)
    wanted = None if topics is None else set(topics)
    summary = _read_summary(mcap_path)
    if summary is not None:
        try:
            with open(mcap_path, 'rb') as stream:
                # File order: what the recorder wrote, in non-decreasing log time; asking
                # the reader to merge chunks by log time cost more than decoding.
                for _, channel, message in make_reader(stream).iter_messages(
                        topics=None if wanted is None else list(wanted), log_time_order=False):
                    yield channel.topic, message
            return
        except (McapError, OSError, ValueError, EOFError, struct.error) as error:
            raise RunDataError(f'{mcap_path}: cannot read MCAP ({error})') from None
    if not recover:
        raise RunDataError(f'{mcap_path}: the MCAP file is not finalized (truncated or the '
                           f'recorder was killed); use --recover to read its complete chunks')
    channels = {}
    with open(mcap_path, 'rb') as stream:
        try:
            for record in StreamReader(stream, skip_magic=False).records:
                if isinstance(record, Channel):
                    channels[record.id] = record.topic
                elif isinstance(record, Message):
                    topic = channels.get(record.channel_id)
                    if topic is not None and (wanted is None or topic in wanted):
                        yield topic, record
        except (McapError, EOFError, ValueError, struct.error):
            return   # the crash point: everything before it has been yielded


def recorded_counts(path: str, topics, recover: bool = False) -> dict[str, int]:
    """Messages per topic name the recording holds: a finalized file's statistics record
    (what ``ros2 bag info`` lists), else counted message by message (``recover``)."""
    counts = dict.fromkeys(topics, 0)
    summary = _read_summary(find_mcap(path))
    if summary is not None and summary.statistics is not None:
        per_channel = summary.statistics.channel_message_counts
        for channel_id, channel in summary.channels.items():
            if channel.topic in counts:
                counts[channel.topic] += per_channel.get(channel_id, 0)
        return counts
    for topic, _ in iter_raw_messages(path, list(counts), recover):
        counts[topic] += 1
    return counts
