"""Reads a recorded bag's MCAP as raw messages, every CRC checked (no rclpy import).

The reading half of the bag's one home (``bag_writer`` writes it, docs/design.md §9):
messages in file order with their CDR bytes undecoded and their channel (topic, schema),
and the per-topic counts a finalized file's statistics hold. Each read checks the file as
``mcap_scan`` / ``mcap_walk`` describe: a chunk that fails its CRC, a record that does not
decode or a data section or summary that fails its CRC is a ``CorruptRecording`` (one line:
the file, the byte, the topics the chunk held), so a damaged recording is never analysed
as if intact. With ``recover`` a cut or damaged file is read from its intact chunks and
one line on stderr says how many messages were lost and from which time range
(``loss_line``). Decoding the bytes into values is the reader's business
(``rlv_analysis.run_data``).
"""

from __future__ import annotations

import os
import sys
from typing import Callable, Iterator

from rlv_recording.mcap_scan import (
    MAGIC,
    NS_PER_S,
    ChannelInfo,
    CorruptRecording,
    Loss,
    RawMessage,
    Summary,
    read_footer,
    read_summary,
)
from rlv_recording.mcap_walk import DataSectionWalk
from rlv_recording.run_layout import RunDataError, find_mcap

__all__ = ['ChannelInfo', 'CorruptRecording', 'RawMessage', 'iter_messages',
           'iter_raw_messages', 'loss_line', 'recorded_counts', 'say_losses']

LossReport = Callable[[str, list], None]
_said: set[tuple[str, str]] = set()     # loss lines already printed by this process


def _open(mcap_path: str, recover: bool, losses: list) -> tuple[Summary | None, bool, int]:
    """(summary or None, finalized, where the data section must end) of the file."""
    try:
        size = os.path.getsize(mcap_path)
        with open(mcap_path, 'rb') as stream:
            if stream.read(len(MAGIC)) != MAGIC:
                raise RunDataError(f'{mcap_path}: not an MCAP file')
            footer = read_footer(stream, size)
            if footer is None:
                return None, False, size
            footer_offset, summary_start, summary_crc = footer
            try:
                summary = read_summary(mcap_path, stream, footer_offset, summary_start,
                                       summary_crc)
            except CorruptRecording as error:
                if not recover:
                    raise
                losses.append(Loss(error.offset, f'{error.problem}; read without it', 0))
                summary = None
    except OSError as error:
        raise RunDataError(f'{mcap_path}: cannot open ({error})') from None
    limit = summary_start if len(MAGIC) < summary_start <= footer_offset else footer_offset
    return summary, True, limit


def iter_messages(path: str, topics=None, recover: bool = False,
                  on_loss: LossReport | None = None
                  ) -> Iterator[tuple[ChannelInfo, RawMessage]]:
    """Yield ``(channel, message)`` of the selected topic names in file order.

    A file without its summary (the recorder was killed, or the file was cut) is an error
    unless ``recover``; then it is read up to the cut. ``on_loss(mcap_path, losses)`` hears
    what ``recover`` could not read once the file has been read to its end (default: one
    line on stderr, ``say_losses``)."""
    mcap_path = find_mcap(path)
    wanted = None if topics is None else set(topics)
    losses: list[Loss] = []
    summary, finalized, limit = _open(mcap_path, recover, losses)
    if not finalized and not recover:
        raise RunDataError(f'{mcap_path}: the MCAP file is not finalized (truncated or the '
                           f'recorder was killed); use --recover to read its complete chunks')
    walk = DataSectionWalk(mcap_path, summary, limit, finalized, recover, losses.append)
    try:
        for channel, message in walk.messages():
            if wanted is None or channel.topic in wanted:
                yield channel, message
    except OSError as error:
        raise RunDataError(f'{mcap_path}: cannot read ({error})') from None
    if losses:
        (on_loss or say_losses)(mcap_path, losses)


def iter_raw_messages(path: str, topics=None, recover: bool = False):
    """Yield ``(topic, message)`` in file order (``iter_messages`` without the channel)."""
    for channel, message in iter_messages(path, topics, recover):
        yield channel.topic, message


def loss_line(mcap_path: str, losses: list[Loss]) -> str:
    """One line: how many messages ``recover`` lost, from which time range, where."""
    known = sum(loss.messages for loss in losses if loss.messages is not None)
    unknown = any(loss.messages is None for loss in losses)
    count = (f'{known} messages lost' + (' and an unknown number more' if known else '')
             if unknown else f'{known} messages lost')
    if unknown and not known:
        count = 'an unknown number of messages lost'
    spans = [(loss.start_ns, loss.end_ns) for loss in losses
             if loss.start_ns is not None and loss.end_ns is not None]
    span = (f' (t = {min(s for s, _ in spans) / NS_PER_S:.3f}..'
            f'{max(e for _, e in spans) / NS_PER_S:.3f} s)' if spans else '')
    places = '; '.join(f'byte {loss.offset}: {loss.problem}' for loss in losses[:3])
    more = f'; {len(losses) - 3} more' if len(losses) > 3 else ''
    return f'{mcap_path}: recovered: {count}{span}; {places}{more}'


def say_losses(mcap_path: str, losses: list[Loss]) -> None:
    """``loss_line`` on stderr, once per file and loss in this process (a report reads its
    bag more than once)."""
    line = loss_line(mcap_path, losses)
    if (mcap_path, line) not in _said:
        _said.add((mcap_path, line))
        print(line, file=sys.stderr, flush=True)


def recorded_counts(path: str, topics, recover: bool = False) -> dict[str, int]:
    """Messages per topic name the recording holds: a finalized file's statistics record
    (what ``ros2 bag info`` lists, CRC-checked with its summary), else, and always with
    ``recover`` (a skipped chunk is not in the statistics), counted message by message."""
    counts = dict.fromkeys(topics, 0)
    mcap_path = find_mcap(path)
    summary = None if recover else _open(mcap_path, False, [])[0]
    if summary is not None and summary.channel_counts is not None:
        for channel_id, (topic, _, _) in summary.channels.items():
            if topic in counts:
                counts[topic] += summary.channel_counts.get(channel_id, 0)
        return counts
    for topic, _ in iter_raw_messages(path, list(counts), recover):
        counts[topic] += 1
    return counts
