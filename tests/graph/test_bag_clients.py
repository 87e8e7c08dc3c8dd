"""A run's bag against clients we did not write, and against rosbag2 Jazzy's reading rules.

- Foxglove's TypeScript stack (@mcap/core, @mcap/support, @foxglove/rosmsg,
  @foxglove/rosmsg2-serialization, pinned in tests/clients/package.json) decodes every
  message; installed once with npm into a cache outside git (skipped without node/npm).
- metadata.yaml against rosbag2's version-9 decoder (rosbag2_storage yaml.hpp, qos.cpp):
  the type of every field as the Jazzy source reads it.
- the MCAP records as rosbag2's mcap storage plugin writes them.
"""

from __future__ import annotations

import json
import os
import re
import subprocess

import pytest
import yaml
from helpers import REFERENCE_STEPS, foxglove_dir
from mcap.reader import make_reader

STEPS = REFERENCE_STEPS
RIHS01 = re.compile(r'^RIHS01_[0-9a-f]{64}$')
QOS_STRINGS = {   # rmw's *_to_str spellings, as rosbag2 v9 writes and reads them
    'history': {'system_default', 'keep_last', 'keep_all', 'unknown'},
    'reliability': {'system_default', 'reliable', 'best_effort', 'best_available', 'unknown'},
    'durability': {'system_default', 'transient_local', 'volatile', 'best_available', 'unknown'},
    'liveliness': {'system_default', 'automatic', 'manual_by_topic', 'best_available',
                   'unknown'},
}


@pytest.fixture
def run_dir(reference_run):
    return reference_run


def plant_counts(run_dir) -> tuple[dict[str, int], dict[str, int]]:
    """What the bag must hold, from the plant's final status: exactly what the plant
    published, and at least what it received of its peers' topics (a peer's last message
    may reach the recorder after the plant wrote its final counts)."""
    from rlv_common import status_file
    status = status_file.read(str(run_dir / 'status'), 'plant')
    published = {key.split(':', 1)[1]: value for key, value in status.items()
                 if key.startswith('published:')}
    received = {'/rlv/torque_command': status['torque_commands_received'],
                '/rlv/guidance/command': status['guidance_commands_received']}
    return published, received


def check_counts_hold_the_run(counts: dict[str, int], run_dir) -> None:
    published, received = plant_counts(run_dir)
    for topic, count in published.items():     # a topic never published has no message
        assert counts.get(topic, 0) == count, topic
    for topic, count in received.items():
        assert counts.get(topic, 0) >= count, topic
    assert counts['/rlv/torque_command'] == STEPS, 'one torque per state in lockstep'


# ------------------------------------------------------------ rosbag2's v9 reading rules
def is_uint64(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and 0 <= value < 2**64


def check_time_fields(node: dict, where: str) -> None:
    assert is_uint64(node['duration']['nanoseconds']), where           # yaml.hpp:230
    assert is_uint64(node['starting_time']['nanoseconds_since_epoch']), where   # :249


def check_qos(profile: dict, where: str) -> None:
    """rosbag2_storage qos.cpp decode (v9): enum strings, rmw_time_t maps, bool."""
    for key, allowed in QOS_STRINGS.items():                           # qos.cpp:175-195
        assert profile[key] in allowed, (where, key, profile[key])
    if profile['history'] == 'keep_last':                              # :197-199
        assert is_uint64(profile['depth']), where
    for key in ('deadline', 'lifespan', 'liveliness_lease_duration'):  # :137-149, 206-209
        assert set(profile[key]) == {'sec', 'nsec'}, where
        assert is_uint64(profile[key]['sec']) and is_uint64(profile[key]['nsec']), where
    assert isinstance(profile['avoid_ros_namespace_conventions'], bool), where   # :210


def check_bag_information(info: dict) -> None:
    """rosbag2_storage yaml.hpp convert<BagMetadata>::decode for version 9."""
    assert info['version'] == 9                                        # :279
    assert info['storage_identifier'] == 'mcap'                        # :280
    check_time_fields(info, 'bag')                                     # :281-282
    assert is_uint64(info['message_count'])                            # :284
    assert isinstance(info['topics_with_message_count'], list)         # :285-287, 182
    for entry in info['topics_with_message_count']:
        topic = entry['topic_metadata']
        for key in ('name', 'type', 'serialization_format'):           # :127-129
            assert isinstance(topic[key], str), key
        assert isinstance(topic['offered_qos_profiles'], list), topic['name']   # :130-132
        for profile in topic['offered_qos_profiles']:
            check_qos(profile, topic['name'])
        assert isinstance(topic['type_description_hash'], str)         # :137-138
        assert is_uint64(entry['message_count'])                       # :162
    assert all(isinstance(path, str) for path in info['relative_file_paths'])   # :289
    assert isinstance(info['compression_format'], str)                 # :291-293
    assert isinstance(info['compression_mode'], str)
    for entry in info['files']:                                        # :295-297, 209-213
        assert isinstance(entry['path'], str)
        check_time_fields(entry, entry['path'])
        assert is_uint64(entry['message_count'])
    custom = info['custom_data']                                       # :300-301, 61-67
    assert custom is None or all(isinstance(k, str) and isinstance(v, str)
                                 for k, v in custom.items())
    assert isinstance(info['ros_distro'], str)                         # :303-304


def test_bag_directory_holds_only_the_bag(run_dir):
    assert sorted(os.listdir(run_dir / 'bag')) == ['bag_0.mcap', 'metadata.yaml']
    assert {'summary.json', 'logs', 'params', 'status'} <= set(os.listdir(run_dir))


def test_metadata_yaml_follows_rosbag2_v9_reading_rules(run_dir):
    text = (run_dir / 'bag' / 'metadata.yaml').read_text()
    assert not text.endswith('\n'), 'yaml-cpp writes no trailing newline'
    assert not re.search(r'[&*]id\d', text), 'no anchors or aliases'
    assert '\n  topics_with_message_count:\n    - topic_metadata:\n' in text
    info = yaml.safe_load(text)['rosbag2_bagfile_information']
    check_bag_information(info)
    assert info['relative_file_paths'] == ['bag_0.mcap']
    assert info['files'][0]['path'] == 'bag_0.mcap'
    assert info['duration']['nanoseconds'] == (STEPS - 1) * 10_000_000, 'simulated time'
    assert info['starting_time']['nanoseconds_since_epoch'] == 0
    assert info['custom_data']['rlv.recording'] == 'complete'
    counts = {entry['topic_metadata']['name']: entry['message_count']
              for entry in info['topics_with_message_count']}
    assert info['message_count'] == sum(counts.values()) == info['files'][0]['message_count']
    check_counts_hold_the_run(counts, run_dir)
    for entry in info['topics_with_message_count']:
        topic = entry['topic_metadata']
        assert RIHS01.match(topic['type_description_hash']), topic['name']
        if entry['message_count']:
            assert topic['offered_qos_profiles'][0]['reliability'] == 'reliable'


def test_mcap_records_are_laid_out_as_rosbag2_writes_them(run_dir):
    from rlv_recording.message_definitions import type_description_hash
    metadata_text = (run_dir / 'bag' / 'metadata.yaml').read_text()
    with open(run_dir / 'bag' / 'bag_0.mcap', 'rb') as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == 'ros2'
        records = list(reader.iter_metadata())
        summary = reader.get_summary()
        messages = list(reader.iter_messages())
    assert [record.name for record in records] == ['rosbag2', 'rosbag2']
    assert all(list(record.metadata) == ['serialized_metadata'] for record in records)
    opened = yaml.safe_load(records[0].metadata['serialized_metadata'])
    assert opened['starting_time']['nanoseconds_since_epoch'] == 2**63 - 1
    # The final record is metadata.yaml without its wrapper, at column 0.
    inner = '\n'.join(line[2:] for line in metadata_text.splitlines()[1:])
    assert records[1].metadata['serialized_metadata'] == inner
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        assert sorted(channel.metadata) == ['offered_qos_profiles', 'topic_type_hash']
        assert channel.metadata['topic_type_hash'] == type_description_hash(schema.name)
        profiles = yaml.safe_load(channel.metadata['offered_qos_profiles'])
        assert channel.metadata['offered_qos_profiles'].startswith('- history: ')
        for profile in profiles:
            check_qos(profile, channel.topic)
        assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
    vector = next(schema.data.decode() for schema in summary.schemas.values()
                  if schema.name == 'geometry_msgs/msg/Vector3Stamped')
    assert re.findall(r'MSG: (\S+)', vector) == [
        'geometry_msgs/Vector3', 'std_msgs/Header',
        'builtin_interfaces/Time']   # sorted, depth first
    assert '\n\n' + '=' * 80 + '\nMSG: geometry_msgs/Vector3\n' in vector
    assert all(message.sequence == 0 for _, _, message in messages)
    clock = [message.log_time for _, channel, message in messages if channel.topic == '/clock']
    assert clock == [step * 10_000_000 for step in range(STEPS)], 'log time = sim time'


# ------------------------------------------------------------------- Foxglove's stack
def test_foxglove_decodes_every_message(run_dir):
    directory = foxglove_dir()
    result = subprocess.run(['node', os.path.join(directory, 'foxglove_decode.mjs'),
                             str(run_dir / 'bag' / 'bag_0.mcap')], cwd=directory,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    decoded = json.loads(result.stdout)
    print('foxglove decode counts:', json.dumps(decoded['counts'], sort_keys=True))
    assert decoded['profile'] == 'ros2'
    assert [record['name'] for record in decoded['metadata']] == ['rosbag2', 'rosbag2']
    check_counts_hold_the_run(decoded['counts'], run_dir)
    with open(run_dir / 'bag' / 'bag_0.mcap', 'rb') as stream:
        summary = make_reader(stream).get_summary()
    held = {summary.channels[channel].topic: count for channel, count
            in summary.statistics.channel_message_counts.items() if count}
    assert decoded['counts'] == held, 'every message the bag holds, decoded'
    assert decoded['counts']['/rlv/controller/s1'] == STEPS
    assert decoded['first']['/rlv/attitude']['header']['frame_id'] == 'rlv/body_frd'
    assert decoded['first']['/clock']['clock'] == {'sec': 0, 'nanosec': 0}
