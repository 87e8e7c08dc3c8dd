"""Load a recorded run (MCAP) into aligned numpy series, keyed by step stamp.

Where a run keeps its bag: ``rlv_analysis.run_layout`` (``find_mcap``, re-exported here).
"""

from __future__ import annotations

import struct
from collections import defaultdict

import numpy as np
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader
from rclpy.serialization import deserialize_message

from rlv_analysis.metrics import RunSeries
from rlv_analysis.run_layout import BAG_DIR_NAME, RunDataError, bag_directory, find_mcap  # noqa: F401
from rlv_common import contract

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


def read_topics(path: str, topics, recover: bool = False) -> dict[str, list]:
    """Decoded messages per topic name, in file order."""
    types = {topic.name: topic.msg_type for topic in topics}
    messages: dict[str, list] = defaultdict(list)
    for topic, message in iter_raw_messages(path, types, recover):
        messages[topic].append(deserialize_message(message.data, types[topic]))
    return messages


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
    published = {key.split(':', 1)[1]: int(value) for key, value in values.items()
                 if key.startswith('published:')}
    published[contract.TORQUE_COMMAND.name] = int(values['torque_commands_received'])
    return published


def recorded_counts(path: str, topics, recover: bool = False) -> dict[str, int]:
    """Messages per topic the recording holds: a finalized file's statistics record (what
    ``ros2 bag info`` lists), else counted message by message (``recover``)."""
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


# The encapsulation the contract's codecs read (XCDR1, little endian): every rmw on the
# machines we target writes it; anything else is decoded by rclpy instead.
CDR_LITTLE_ENDIAN = b'\x00\x01'


def read_stamped(path: str, topics, recover: bool = False, others=()
                 ) -> tuple[dict[str, dict[int, tuple]], dict[str, list]]:
    """One pass over the file: per stamped contract topic, stamp (ns) -> (x, y, z) (the
    vector, or a wrench's torque), decoded by the topic's codec without building message
    objects (the reading cost of a report was mostly rclpy's); plus the decoded messages
    of ``others`` (e.g. the plant status), in file order."""
    stamped = {topic.name: topic for topic in topics}
    decoded = {topic.name: topic for topic in others}
    series: dict[str, dict[int, tuple]] = {name: {} for name in stamped}
    messages: dict[str, list] = {name: [] for name in decoded}
    for name, message in iter_raw_messages(path, [*stamped, *decoded], recover):
        if name in decoded:
            messages[name].append(deserialize_message(message.data, decoded[name].msg_type))
            continue
        topic, data = stamped[name], message.data
        if data[:2] == CDR_LITTLE_ENDIAN:
            stamp_ns, x, y, z = topic.codec.decode(data)
        else:
            msg = deserialize_message(data, topic.msg_type)
            vector = msg.wrench.torque if hasattr(msg, 'wrench') else msg.vector
            stamp_ns, x, y, z = contract.ns_from_stamp(msg.header.stamp), vector.x, vector.y, \
                vector.z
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


def state_stream_digest(path: str) -> str:
    """SHA-256 of the decoded attitude, body-rate, commanded and applied torque streams
    (stamps included): equal digests mean bit-identical runs."""
    return series_digest(load_series(path)[0])


def series_digest(series: RunSeries) -> str:
    """``state_stream_digest`` of series already loaded."""
    import hashlib
    digest = hashlib.sha256()
    for array in (series.time_s, series.attitude_rad, series.body_rate_radps,
                  series.torque_command_Nm, series.applied_torque_Nm):
        digest.update(np.ascontiguousarray(array, dtype='<f8').tobytes())
    return digest.hexdigest()
