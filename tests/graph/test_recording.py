"""Recorded MCAP runs read by three independent readers, and survive interruption."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time

import numpy as np
import pytest
import yaml
from helpers import REFERENCE_STEPS, wait_for
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rlv_recording.run_layout import find_mcap

from rlv_common.ros_qos import profile

STEPS = REFERENCE_STEPS


@pytest.fixture
def recorded_run(reference_run):
    return reference_run


def plant_published_counts(run_dir) -> dict[str, int]:
    from rlv_analysis.run_data import read_topics
    from rlv_common import contract
    statuses = read_topics(str(run_dir), [contract.PLANT_STATUS])[contract.PLANT_STATUS.name]
    final = statuses[-1]
    assert final.message == 'finished'
    return {item.key.split(':', 1)[1]: int(item.value) for item in final.values
            if item.key.startswith('published:')}


def test_mcap_reader_sees_a_finalized_ros2_file(recorded_run):
    with open(find_mcap(str(recorded_run)), 'rb') as stream:
        reader = make_reader(stream)
        header = reader.get_header()
        summary = reader.get_summary()
        assert header.profile == 'ros2'
        assert summary is not None and summary.statistics.message_count > 0
        schemas = {schema.name: schema for schema in summary.schemas.values()}
        channels = {channel.topic: channel for channel in summary.channels.values()}
    assert all(schema.encoding == 'ros2msg' for schema in schemas.values())
    wrench = schemas['geometry_msgs/msg/WrenchStamped'].data.decode()
    assert wrench.startswith('# A wrench')
    separator = '=' * 80
    assert f'{separator}\nMSG: std_msgs/Header\n' in wrench
    assert f'{separator}\nMSG: geometry_msgs/Vector3\n' in wrench
    assert wrench.count('MSG: geometry_msgs/Vector3\n') == 1, 'dependencies de-duplicated'
    for topic, channel in channels.items():
        assert channel.message_encoding == 'cdr'
        qos = yaml.safe_load(channel.metadata['offered_qos_profiles'])
        assert qos[0]['reliability'] == 'reliable'
    assert channels['/rlv/plant/status'].metadata['offered_qos_profiles'].count('transient_local')


def test_counts_equal_what_the_nodes_published(recorded_run):
    published = plant_published_counts(recorded_run)
    with open(find_mcap(str(recorded_run)), 'rb') as stream:
        summary = make_reader(stream).get_summary()
    stats, channels = summary.statistics, summary.channels
    counts = {channels[cid].topic: count for cid, count in stats.channel_message_counts.items()}
    for topic, count in published.items():
        assert counts.get(topic, 0) == count, topic
    assert published['/rlv/attitude'] == STEPS
    assert counts['/rlv/torque_command'] == STEPS
    assert counts['/rlv/guidance/command'] == STEPS
    assert counts['/rlv/controller/s1'] == STEPS


def test_recorded_counts_from_the_statistics_equal_the_messages_read(recorded_run):
    """The summary (and a campaign row) take the recorded counts from the file's statistics
    record instead of a second pass: it must say what reading every message says."""
    from rlv_recording.bag_reader import iter_raw_messages

    from rlv_analysis.run_data import published_and_recorded
    counted = {}
    for topic, _ in iter_raw_messages(str(recorded_run)):
        counted[topic] = counted.get(topic, 0) + 1
    counts = published_and_recorded(str(recorded_run))
    assert {topic: recorded for topic, (_, recorded) in counts.items()} == {
        topic: counted.get(topic, 0) for topic in counts}    # truth topics: 0 without sensors
    summary = json.loads((recorded_run / 'summary.json').read_text())
    assert summary['messages'] == {topic: {'published': published, 'recorded': recorded}
                                   for topic, (published, recorded) in counts.items()}
    assert summary['recorded_equals_published'] is True


def test_mcap_ros2_decoder_reads_every_message(recorded_run):
    stamps, attitude = [], []
    with open(find_mcap(str(recorded_run)), 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            if channel.topic == '/rlv/attitude':
                stamp = decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec
                # Log time: the latest /clock at receipt (a whole step, within the recorder
                # window of 100 steps); publish time: the plant's wall clock (DDS source time).
                assert message.log_time % 10_000_000 == 0
                assert abs(message.log_time - stamp) <= 100 * 10_000_000
                assert message.publish_time > 1_600_000_000 * 10**9
                assert decoded.header.frame_id == 'rlv/body_frd'
                stamps.append(stamp)
                attitude.append((decoded.vector.x, decoded.vector.y, decoded.vector.z))
    assert np.array_equal(np.array(stamps), np.arange(STEPS) * 10_000_000)
    np.testing.assert_allclose(np.degrees(attitude[0]), [2.0, 1.0, 5.0], atol=1e-12)


def test_rosbags_reads_the_run_directory_and_agrees(recorded_run):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    from rlv_analysis.run_data import load_series
    typestore = get_typestore(Stores.ROS2_JAZZY)
    torques = []
    with Reader(recorded_run / 'bag') as reader:
        assert reader.message_count > 0
        topics = reader.topics
        assert topics['/rlv/torque_command'].msgtype == 'geometry_msgs/msg/WrenchStamped'
        assert topics['/rlv/torque_command'].msgcount == STEPS
        connections = [c for c in reader.connections if c.topic == '/rlv/torque_command']
        qos = connections[0].ext.offered_qos_profiles[0]
        # As the graph reports the controller's publisher (rmw_fastrtps: history unknown).
        assert qos.reliability.name == 'RELIABLE' and qos.durability.name == 'TRANSIENT_LOCAL'
        for connection, _, raw in reader.messages(connections=connections):
            msg = typestore.deserialize_cdr(raw, connection.msgtype)
            torques.append((msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z))
    series, _ = load_series(str(recorded_run))
    np.testing.assert_array_equal(np.array(torques), series.torque_command_Nm)


def start_recorder(out_dir, domain_id, *extra):
    """A recorder writing the bag directory ``out_dir/bag``."""
    from rlv_common.resolve import executable_path
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    return subprocess.Popen(
        [executable_path('rlv_recording', 'recorder'), '--ros-args', '-p',
         f'output_dir:={out_dir}/bag',
         '-p', 'chunk_size_bytes:=4096', '-p', 'compression:=none',
         '-p', 'graph_roles:=[recorder]', '-p', 'plant_timeout_s:=600.0', *extra],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def feed_recorder(context, seconds: float) -> int:
    """Publish attitude messages to the recorder from this process; return the count."""
    import rclpy

    from rlv_common import contract
    from rlv_common.messages import vector3_stamped
    node = rclpy.create_node('feeder', context=context)
    try:
        publisher = node.create_publisher(contract.ATTITUDE.msg_type, contract.ATTITUDE.name,
                                          profile(contract.ATTITUDE.qos))
        wait_for(lambda: publisher.get_subscription_count() > 0, 20, 'the recorder to subscribe')
        count = 0
        stop = time.monotonic() + seconds
        while time.monotonic() < stop:
            publisher.publish(vector3_stamped(count * 10_000_000, (0.1, 0.2, 0.3)))
            count += 1
            time.sleep(0.002)
        from rclpy.duration import Duration
        publisher.wait_for_all_acked(Duration(seconds=5))
        return count
    finally:
        node.destroy_node()


def count_readable(path) -> int:
    from rlv_recording.bag_reader import iter_raw_messages
    return sum(1 for _ in iter_raw_messages(str(path), recover=True))


def readable_so_far(path) -> int:
    """``count_readable`` of a file the recorder is still writing (0 before its header)."""
    from rlv_recording.run_layout import RunDataError
    try:
        return count_readable(path)
    except (OSError, RunDataError):
        return 0


@pytest.mark.parametrize('stop_signal', [signal.SIGINT, signal.SIGTERM])
def test_interrupted_recorder_leaves_a_finalized_file(tmp_path, domain_id, ros_context,
                                                     stop_signal):
    recorder = start_recorder(tmp_path, domain_id)
    try:
        published = feed_recorder(ros_context, 1.0)
        recorder.send_signal(stop_signal)
        output, _ = recorder.communicate(timeout=30)
    finally:
        if recorder.poll() is None:
            recorder.kill()
    assert recorder.returncode == 0, output
    with open(tmp_path / 'bag' / 'bag_0.mcap', 'rb') as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None, 'summary written: the file is finalized'
    assert summary.statistics.message_count == published
    metadata = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    assert metadata['rosbag2_bagfile_information']['custom_data']['rlv.recording'] == (
        'interrupted')
    assert sorted(os.listdir(tmp_path / 'bag')) == ['bag_0.mcap', 'metadata.yaml']


def test_killed_recorder_leaves_the_completed_chunks_readable(tmp_path, domain_id, ros_context):
    recorder = start_recorder(tmp_path, domain_id)
    try:
        published = feed_recorder(ros_context, 1.5)
        # Killed once it has written what it received, but for the chunk it is filling.
        wait_for(lambda: readable_so_far(tmp_path / 'bag' / 'bag_0.mcap') >= published - 60,
                 20, 'the recorder to write the completed chunks')
        recorder.send_signal(signal.SIGKILL)
        recorder.wait(timeout=10)
    finally:
        if recorder.poll() is None:
            recorder.kill()
    from rlv_recording.bag_reader import iter_raw_messages
    from rlv_recording.run_layout import RunDataError
    with pytest.raises(RunDataError, match='not finalized.*--recover'):
        next(iter_raw_messages(str(tmp_path / 'bag')))
    readable = count_readable(tmp_path / 'bag' / 'bag_0.mcap')
    from rlv_recording.bag_reader import recorded_counts
    topics = {topic for topic, _ in iter_raw_messages(str(tmp_path / 'bag'), recover=True)}
    assert sum(recorded_counts(str(tmp_path / 'bag'), topics, recover=True).values()) \
        == readable, 'no statistics in a cut file: counted message by message'
    # 4 KiB chunks of ~100-byte records: at most one chunk (~50 messages) is lost.
    assert published - 60 <= readable <= published
    assert readable > 100


def test_recorder_also_records_topics_matching_a_pattern(tmp_path, domain_id, ros_context):
    import rclpy
    from rclpy.duration import Duration
    from std_msgs.msg import String
    recorder = start_recorder(tmp_path, domain_id, '-p', 'extra_topics:=/rlv_test/*')
    node = rclpy.create_node('chatter', context=ros_context)
    try:
        publisher = node.create_publisher(String, '/rlv_test/chatter', 100)
        ignored = node.create_publisher(String, '/elsewhere/chatter', 10)
        wait_for(lambda: publisher.get_subscription_count() > 0, 30,
                 'the pattern to be subscribed')
        for index in range(25):
            publisher.publish(String(data=f'hello {index}'))
            ignored.publish(String(data='nobody records me'))
        publisher.wait_for_all_acked(Duration(seconds=5))
        recorder.send_signal(signal.SIGINT)
        output, _ = recorder.communicate(timeout=30)
    finally:
        node.destroy_node()
        if recorder.poll() is None:
            recorder.kill()
    assert recorder.returncode == 0, output
    with open(tmp_path / 'bag' / 'bag_0.mcap', 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        texts = [decoded.data for _, channel, _, decoded in reader.iter_decoded_messages()
                 if channel.topic == '/rlv_test/chatter']
        topics = {channel.topic for channel in reader.get_summary().channels.values()}
    assert texts == [f'hello {index}' for index in range(25)]
    assert '/elsewhere/chatter' not in topics
