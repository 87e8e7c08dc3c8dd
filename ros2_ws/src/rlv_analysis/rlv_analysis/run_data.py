"""A recorded run's messages decoded: aligned numpy series keyed by step stamp, the plant's
statuses, published against recorded counts.

The bag itself (where a run keeps it, its raw MCAP reading, ``RunDataError``) is
``rlv_recording``'s: ``run_layout`` and ``bag_reader`` (docs/design.md §9). This module
decodes what they read with the contract's CDR codecs (``rlv_common.cdr``): no ROS runtime.
"""

from __future__ import annotations

import hashlib
import struct
from collections import defaultdict

import numpy as np
from rlv_recording.bag_reader import CorruptRecording, iter_messages, recorded_counts
from rlv_recording.run_layout import RunDataError, find_mcap

from rlv_analysis.metrics import RunSeries
from rlv_common import cdr, contract
from rlv_common.one_line import shown

# What decoding bytes that are not the expected CDR can raise, whichever codec reads them
# (a message class's own setters assert their field types).
UNDECODABLE = (cdr.CdrError, struct.error, ValueError, OverflowError, KeyError, IndexError,
               TypeError, AssertionError)


def read_topics(path: str, topics, recover: bool = False) -> dict[str, list]:
    """Decoded messages per topic name, in file order."""
    by_name = {topic.name: topic for topic in topics}
    messages: dict[str, list] = defaultdict(list)
    for channel, message in _contract_messages(path, by_name, recover):
        messages[channel.topic].append(decode_message(by_name[channel.topic], message, path))
    return messages


def _contract_messages(path: str, by_name: dict, recover: bool, on_loss=None):
    """``iter_messages`` of the named contract topics, each channel held to the contract:
    a topic recorded with another type or encoding is refused, not decoded as garbage."""
    checked = set()
    for channel, message in iter_messages(path, by_name, recover, on_loss):
        if channel.id not in checked:
            topic = by_name[channel.topic]
            if (channel.schema_name, channel.message_encoding) != (topic.type_name, 'cdr'):
                raise RunDataError(
                    f'{find_mcap(path)}: {topic.name} is recorded as '
                    f'{shown(channel.schema_name) or "no schema"} '
                    f'({shown(channel.message_encoding)}); '
                    f'the contract says {topic.type_name} (cdr)')
            checked.add(channel.id)
        yield channel, message


def decode_message(topic: contract.Topic, message, path: str):
    """A recorded message (``bag_reader.RawMessage``) of ``topic`` as its message object;
    CorruptRecording naming the topic and the record's byte where the bytes are not its
    CDR."""
    if topic.message_codec is None:
        raise RunDataError(f'{path}: {topic.name} has no message decoder (read it as a '
                           f'stamped series)')
    try:
        return topic.message_codec.decode(message.data)
    except UNDECODABLE as error:
        raise _undecodable(path, topic, message, error) from None


def _undecodable(path: str, topic: contract.Topic, message, error) -> CorruptRecording:
    return CorruptRecording(find_mcap(path), message.offset,
                            f'a {topic.name} message is not {topic.type_name} ({error})')


def published_and_recorded(path: str, recover: bool = False, statuses=None
                           ) -> dict[str, tuple[int, int]]:
    """Per topic: (messages published, messages the recording holds).

    Published counts come from the plant's final status (``statuses``: the decoded plant
    statuses when the caller has read them already): its own outputs, and for
    the torque command the commands the plant received (each step waits for it).
    The guidance command and the controller's diagnostics have no published count
    there (the plant may end before it has counted the last guidance command), so
    they are not listed.
    """
    if statuses is None:
        statuses = read_topics(path, [contract.PLANT_STATUS],
                               recover)[contract.PLANT_STATUS.name]
    if not statuses:
        raise RunDataError(f'{path}: the recording holds no plant status')
    published = published_counts(statuses)
    recorded = recorded_counts(path, published, recover)
    return {topic: (count, recorded[topic]) for topic, count in published.items()}


def published_counts(statuses) -> dict[str, int]:
    """Messages published per topic, by the plant's final status (see
    ``published_and_recorded``)."""
    values = {item.key: item.value for item in statuses[-1].values}
    try:
        published = {key.split(':', 1)[1]: int(value) for key, value in values.items()
                     if key.startswith('published:')}
        published[contract.TORQUE_COMMAND.name] = int(values['torque_commands_received'])
    except (KeyError, ValueError) as error:
        raise RunDataError(f'the plant\'s final status has no count of published messages '
                           f'({type(error).__name__}: {error})') from None
    return published


# The encapsulation the contract's codecs read (XCDR1, little endian): every rmw on the
# machines we target writes it; anything else is read field by field.
CDR_LITTLE_ENDIAN = b'\x00\x01'


def read_stamped(path: str, topics, recover: bool = False, others=(), on_loss=None
                 ) -> tuple[dict[str, dict[int, tuple]], dict[str, list]]:
    """One pass over the file: per stamped contract topic, stamp (ns) -> (x, y, z) (the
    vector, or a wrench's torque), decoded by the topic's codec without building message
    objects (the reading cost of a report was mostly rclpy's); plus the decoded messages
    of ``others`` (e.g. the plant status), in file order. ``on_loss``: as
    ``bag_reader.iter_messages``'s."""
    stamped = {topic.name: topic for topic in topics}
    decoded = {topic.name: topic for topic in others}
    series: dict[str, dict[int, tuple]] = {name: {} for name in stamped}
    messages: dict[str, list] = {name: [] for name in decoded}
    for channel, message in _contract_messages(path, {**stamped, **decoded}, recover,
                                               on_loss):
        name = channel.topic
        if name in decoded:
            messages[name].append(decode_message(decoded[name], message, path))
            continue
        topic, data = stamped[name], message.data
        try:
            if data[:2] == CDR_LITTLE_ENDIAN:
                stamp_ns, x, y, z = topic.codec.decode(data)
            else:
                stamp_ns, x, y, z = cdr.unpack_stamped_any(
                    data, torque=topic.msg_type.__name__ == 'WrenchStamped')
        except UNDECODABLE as error:
            raise _undecodable(path, topic, message, error) from None
        series[name][stamp_ns] = (x, y, z)
    return series, messages


SERIES_TOPICS = (contract.ATTITUDE, contract.BODY_RATE, contract.GUIDANCE_COMMAND,
                 contract.TORQUE_COMMAND, contract.APPLIED_TORQUE, contract.TRUTH_ATTITUDE,
                 contract.TRUTH_BODY_RATE)


def load_series(path: str, recover: bool = False) -> tuple[RunSeries, list]:
    """Series aligned on the steps that have every signal; plus the plant status list."""
    stamped, messages = read_stamped(path, SERIES_TOPICS, recover, [contract.PLANT_STATUS])
    return series_from(stamped, path), messages[contract.PLANT_STATUS.name]


def series_from(stamped: dict[str, dict[int, tuple]], path: str) -> RunSeries:
    """The RunSeries of ``read_stamped``'s result (it must hold SERIES_TOPICS): the true
    state (the truth topics where a sensor model was on, else /rlv/attitude and
    /rlv/body_rate, which then carry the truth)."""
    measured_attitude, measured_rate, command, torque, applied, true_attitude, true_rate = (
        stamped[t.name] for t in SERIES_TOPICS)
    attitude = true_attitude or measured_attitude
    rate = true_rate or measured_rate
    stamps = sorted(set(attitude) & set(rate) & set(command) & set(torque) & set(applied))
    if not stamps:
        raise RunDataError(f'{path}: the recording holds no complete control step')
    series = RunSeries(
        time_s=np.array(stamps) * 1e-9,
        attitude_rad=np.array([attitude[s] for s in stamps]),
        command_rad=np.array([command[s] for s in stamps]),
        torque_command_Nm=np.array([torque[s] for s in stamps]),
        applied_torque_Nm=np.array([applied[s] for s in stamps]),
        body_rate_radps=np.array([rate[s] for s in stamps]))
    return series


def series_digest(series: RunSeries) -> str:
    """SHA-256 of the attitude, body-rate, commanded and applied torque series (stamps
    included): equal digests mean bit-identical runs (summary.json's state digest)."""
    digest = hashlib.sha256()
    for array in (series.time_s, series.attitude_rad, series.body_rate_radps,
                  series.torque_command_Nm, series.applied_torque_Nm):
        digest.update(np.ascontiguousarray(array, dtype='<f8').tobytes())
    return digest.hexdigest()
