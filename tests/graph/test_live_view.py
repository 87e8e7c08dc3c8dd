"""The live view (issue 28): a run served to Foxglove while it flies, and a recording served
from its MCAP, checked with Foxglove's own client (@foxglove/ws-protocol, decoding with
@foxglove/rosmsg2-serialization; tests/clients/foxglove_live.mjs) against the MCAP.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import subprocess

import pytest
from helpers import REFERENCE_DURATION_S, REPO_ROOT, foxglove_dir

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')
REPLAY = os.path.join(REPO_ROOT, 'scripts', 'replay.sh')
LOOP_TOPICS = ('/rlv/attitude', '/rlv/body_rate', '/rlv/guidance/command',
               '/rlv/torque_command', '/rlv/applied_torque')
# A port chosen free here is bound by the run later: no other live server in between.
pytestmark = pytest.mark.timing


# ------------------------------------------------------------------ pure parts


# ------------------------------------------------------------------ with Foxglove's client
def watch(url: str, timeout_s: float) -> subprocess.Popen:
    """Foxglove's client, connecting (with retries) to ``url``; its JSON on stdout."""
    directory = foxglove_dir()
    return subprocess.Popen(['node', os.path.join(directory, 'foxglove_live.mjs'), url,
                             str(timeout_s)], cwd=directory, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@contextlib.contextmanager
def started(command):
    """A process of ours with pipes; killed (by its PID) if the test leaves it running."""
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, stdin=subprocess.DEVNULL)
    try:
        yield process
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()


def watched(client: subprocess.Popen) -> dict:
    try:
        stdout, stderr = client.communicate(timeout=180)
    except subprocess.TimeoutExpired:
        client.kill()
        client.communicate()
        raise
    assert client.returncode == 0, stderr
    return json.loads(stdout)


def recorded(run_dir) -> dict[str, list]:
    """Per topic, each recorded message's (log time, SHA-256 of its CDR bytes)."""
    from mcap.reader import make_reader
    from rlv_recording.run_layout import find_mcap
    messages = {}
    with open(find_mcap(str(run_dir)), 'rb') as stream:
        for _, channel, message in make_reader(stream).iter_messages(log_time_order=False):
            messages.setdefault(channel.topic, []).append(
                [str(message.log_time), hashlib.sha256(message.data).hexdigest()])
    return messages


def decoded_vectors(run_dir, topic: str) -> list[list[float]]:
    """A loop topic's vectors (torque for a wrench) as an independent ROS 2 decoder reads
    them (mcap-ros2-support)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rlv_recording.run_layout import find_mcap
    vectors = []
    with open(find_mcap(str(run_dir)), 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, _, _, message in reader.iter_decoded_messages(topics=[topic]):
            vector = message.wrench.torque if hasattr(message, 'wrench') else message.vector
            vectors.append([vector.x, vector.y, vector.z])
    return vectors


def client_vectors(view: dict, topic: str) -> list[list[float]]:
    return [[(m['wrench']['torque'] if 'wrench' in m else m['vector'])[axis]
             for axis in 'xyz'] for m in view['decoded'][topic]]


def assert_served_as_recorded(view: dict, run_dir, whole: bool) -> None:
    """Zero decode errors, ros2msg/cdr channels, time events; each message received is the
    recorded one (bytes and log time), in order; ``whole``: every recorded message."""
    assert view['decodeErrors'] == []
    assert view['subprotocol'] == 'foxglove.sdk.v1'
    assert 'time' in view['capabilities']
    assert view['timeEvents'] > 0 and view['closed']
    truth = recorded(run_dir)
    assert set(view['channels']) >= set(truth)
    for topic, channel in view['channels'].items():
        assert (channel['encoding'], channel['schemaEncoding']) == ('cdr', 'ros2msg'), topic
    for topic, messages in view['messages'].items():
        if whole:
            assert messages == truth[topic], topic
        else:       # the client came in during the run: what it got is the recording's tail
            assert messages == truth[topic][len(truth[topic]) - len(messages):], topic
    for topic in LOOP_TOPICS:
        got = client_vectors(view, topic)
        assert got == decoded_vectors(run_dir, topic)[-len(got):], topic


def test_a_lockstep_run_served_live_is_decoded_by_foxglove_and_records_the_same(
        tmp_path, reference_run):
    from rlv_recording.live import free_port
    port = free_port()
    client = watch(f'ws://127.0.0.1:{port}', 120)
    out = tmp_path / 'run'
    result = subprocess.run([SIL, '--duration', str(REFERENCE_DURATION_S), '--out', str(out),
                             '--no-report', '--live', '--live-port', str(port)],
                            capture_output=True, text=True, timeout=300, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stderr
    assert f'sil: live view on ws://127.0.0.1:{port}' in result.stdout
    view = watched(client)
    # Connected before step 0 (the graph's discovery takes seconds): the whole run.
    assert_served_as_recorded(view, out, whole=True)
    assert int(view['lastTime']) == int(REFERENCE_DURATION_S * 1e9)
    # The shipped Foxglove layout's topics are all served live.
    with open(os.path.join(REPO_ROOT, 'docs', 'foxglove-layout.json'), encoding='utf-8') as f:
        layout_topics = set(re.findall(r'"(/rlv/[a-z_/]+|/clock)', f.read()))
    assert layout_topics and layout_topics <= set(view['channels'])
    # The recording is unchanged: recorded = published, the digest of the same run unwatched.
    from rlv_analysis.run_data import published_and_recorded
    counts = published_and_recorded(str(out)).values()
    assert all(published == count for published, count in counts)
    summaries = [json.loads((run / 'summary.json').read_text()) for run in (out, reference_run)]
    assert summaries[0]['state_digest_sha256'] == summaries[1]['state_digest_sha256']


def test_a_realtime_run_served_live_on_a_port_the_system_chose(tmp_path):
    out = tmp_path / 'run'
    with started([SIL, '--mode', 'realtime', '--duration', '3', '--out', str(out),
                  '--no-report', '--live', '--live-port', '0']) as sil:
        url = None
        for line in sil.stdout:
            if line.startswith('sil: live view on '):
                url = line.split()[4]
                break
        assert url and url.startswith('ws://127.0.0.1:'), 'no live view line'
        view = watched(watch(url, 120))
        _, stderr = sil.communicate(timeout=120)
    assert sil.returncode == 0, stderr
    assert sum(len(messages) for messages in view['messages'].values()) > 500
    assert_served_as_recorded(view, out, whole=False)


def test_replay_live_serves_a_recording_without_a_graph(reference_run):
    from rlv_recording.live import free_port
    port = free_port()
    with started([REPLAY, str(reference_run), '--live', '--live-port', str(port),
                  '--rate', '4']) as replay:
        view = watched(watch(f'ws://127.0.0.1:{port}', 120))
        stdout, stderr = replay.communicate(timeout=60)
    assert replay.returncode == 0, stderr
    total = sum(len(messages) for messages in recorded(reference_run).values())
    assert f'replay: served {total} messages' in stdout
    # The replay starts when the client has subscribed: every message, /clock and status too.
    assert_served_as_recorded(view, reference_run, whole=True)
    assert int(view['firstTime']) == 0


# ------------------------------------------------------------------ campaign progress


