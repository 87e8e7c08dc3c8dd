"""Replay: (a) a recorded guidance command drives a live graph; (b) recorded plant
topics drive a controller alone and its torques are compared with the recording."""

from __future__ import annotations

import os
import subprocess

import pytest
from helpers import REFERENCE_DURATION_S, REFERENCE_STEPS, REPO_ROOT

from rlv_common.ros_qos import profile

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')
REPLAY = os.path.join(REPO_ROOT, 'scripts', 'replay.sh')


def sil(*args):
    return subprocess.run([SIL, *args], capture_output=True, text=True, timeout=300,
                          stdin=subprocess.DEVNULL)


@pytest.fixture
def first_run(reference_run):
    return reference_run


def streams(run_dir):
    from rlv_analysis.run_data import load_series
    series, _ = load_series(str(run_dir))
    return series


def test_recorded_guidance_drives_a_live_graph(first_run, tmp_path):
    out = tmp_path / 'replayed'
    result = sil('--duration', str(REFERENCE_DURATION_S), '--guidance-replay', str(first_run),
                 '--out', str(out), '--no-report')
    assert result.returncode == 0, result.stdout + result.stderr
    assert 'replay' in (out / 'logs' / 'guidance.log').read_text()
    first, second = streams(first_run), streams(out)
    assert first.time_s.size == second.time_s.size == REFERENCE_STEPS
    # The same commands, so the same deterministic closed loop, bit for bit.
    assert first.command_rad.tobytes() == second.command_rad.tobytes()
    assert first.attitude_rad.tobytes() == second.attitude_rad.tobytes()
    assert first.torque_command_Nm.tobytes() == second.torque_command_Nm.tobytes()


def drive_controller(run_dir, domain_id, extra_params=()):
    from rlv_common.resolve import executable_path
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    controller = subprocess.Popen(
        [executable_path('rlv_controller', 'controller_node'), '--ros-args', '--params-file',
         str(run_dir / 'params' / 'controller.yaml'), '-p',
         'graph_roles:=[plant, guidance, controller]', *extra_params],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        replay = subprocess.run([REPLAY, str(run_dir), '--drive-controller', '--timeout', '30'],
                                capture_output=True, text=True, timeout=120, env=env)
    finally:
        controller.terminate()
        controller.communicate(timeout=30)
    return replay


def test_controller_alone_reproduces_the_recorded_torques(first_run, domain_id):
    replay = drive_controller(first_run, domain_id)
    assert replay.returncode == 0, replay.stdout + replay.stderr
    assert f'replay: {REFERENCE_STEPS} steps driven' in replay.stdout
    assert 'identical: True' in replay.stdout


def test_a_changed_gain_is_caught_by_the_open_loop_regression(first_run, domain_id):
    replay = drive_controller(first_run, domain_id, ['-p', 'lambda21:=[10.0, 15.0, 15.0]'])
    assert replay.returncode == 1, replay.stdout + replay.stderr
    assert 'identical: False' in replay.stdout


def test_replay_of_a_missing_or_corrupt_recording_is_one_line(tmp_path):
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(b'not an mcap at all')
    for target in (str(tmp_path / 'missing'), str(bad)):
        result = subprocess.run([REPLAY, target], capture_output=True, text=True, timeout=60)
        assert result.returncode == 2
        assert result.stderr.startswith('replay: error:') and 'Traceback' not in result.stderr


def collect_while(process, context, topics, max_wall_s=60.0, stop_after=None):
    """Spin a collector node until ``process`` exits (or ``stop_after`` messages): per topic
    (DDS source timestamp in s, message). The source stamp is the replay's own clock at each
    publish, so its pacing is judged as the replay paced, whatever delays the delivery."""
    import time

    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from rlv_common import contract
    by_name = {topic.name: topic for topic in contract.RECORDED_TOPICS + (contract.CLOCK,)}
    received = {name: [] for name in topics}
    node = rclpy.create_node('collector', context=context)
    try:
        for name in topics:
            topic = by_name[name]
            node.create_subscription(
                topic.msg_type, name,
                lambda msg, info, name=name: received[name].append(
                    (info['source_timestamp'] * 1e-9, msg)),
                profile(topic.qos))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + max_wall_s
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
            if stop_after is not None and sum(map(len, received.values())) >= stop_after:
                break
            if process.poll() is not None:
                for _ in range(20):
                    executor.spin_once(timeout_sec=0.02)
                break
    finally:
        node.destroy_node()
    return received


def replay_process(domain_id, *args):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    return subprocess.Popen([REPLAY, *args], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def recorded_log_span_s(run_dir, topic):
    from rlv_recording.bag_reader import iter_raw_messages
    times = [message.log_time for _, message in iter_raw_messages(str(run_dir), [topic])]
    return (times[-1] - times[0]) * 1e-9


@pytest.mark.timing
def test_original_timing_rate_and_topic_filter(first_run, domain_id, ros_context):
    process = replay_process(domain_id, str(first_run), '--topics', '/rlv/attitude',
                             '--rate', '4')
    try:
        received = collect_while(process, ros_context, ['/rlv/attitude', '/rlv/body_rate'])
        output, _ = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, output
    attitude = received['/rlv/attitude']
    assert len(attitude) == REFERENCE_STEPS, 'every step of the chosen topic'
    assert not received['/rlv/body_rate'], 'only the chosen topic'
    stamps = [msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec for _, msg in attitude]
    assert stamps == [k * 10_000_000 for k in range(REFERENCE_STEPS)]
    # Paced, not dumped: the replay publishes over at least half the recorded span / 4 (its
    # own clock, the DDS source stamps: load delays delivery, never the pacing; no ceiling:
    # a shared machine may be slow, and a slow replay is not wrong).
    span = attitude[-1][0] - attitude[0][0]
    expected = recorded_log_span_s(first_run, '/rlv/attitude') / 4.0
    assert span > 0.5 * expected, (span, expected)


def test_loop_and_recorded_clock(first_run, domain_id, ros_context):
    process = replay_process(domain_id, str(first_run), '--topics', '/rlv/attitude', '--clock',
                             '--loop', '--rate', '20')
    try:
        received = collect_while(process, ros_context, ['/rlv/attitude', '/clock'],
                                 stop_after=3 * REFERENCE_STEPS)
    finally:
        process.terminate()
        process.communicate(timeout=30)
    assert len(received['/rlv/attitude']) > REFERENCE_STEPS, 'looped past the end of the recording'
    clock_stamps = {msg.clock.sec * 10**9 + msg.clock.nanosec for _, msg in received['/clock']}
    # The recorded clock (arrival order of a late-matched history is not guaranteed).
    assert {k * 10_000_000 for k in range(5)} <= clock_stamps
    assert all(stamp % 10_000_000 == 0 and stamp <= REFERENCE_DURATION_S * 1e9
               for stamp in clock_stamps)
