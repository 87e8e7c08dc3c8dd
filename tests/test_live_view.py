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
from conftest import REFERENCE_DURATION_S, REPO_ROOT, foxglove_dir

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')
REPLAY = os.path.join(REPO_ROOT, 'scripts', 'replay.sh')
LOOP_TOPICS = ('/rlv/attitude', '/rlv/body_rate', '/rlv/guidance/command',
               '/rlv/torque_command', '/rlv/applied_torque')
# A port chosen free here is bound by the run later: no other live server in between.
pytestmark = pytest.mark.timing


# ------------------------------------------------------------------ pure parts
@pytest.mark.unit
def test_the_pace_is_the_log_time_over_the_rate_and_loops():
    from rlv_recording.playback import Pace, RecordedMessage
    messages = [RecordedMessage('/a', b'', t_ns, t_ns) for t_ns in (0, 10**9, 3 * 10**9)]
    pace = Pace(messages, rate=2.0)
    assert pace.due(100.0) == ([messages[0]], 0.5)
    assert pace.due(100.4) == ([], pytest.approx(0.1))
    assert pace.due(101.0) == ([messages[1]], pytest.approx(0.5))    # 3 s at rate 2: 1.5 s
    assert pace.due(101.5) == ([messages[2]], -1.0)
    looping = Pace(messages, rate=1.0, loop=True)
    assert looping.due(0.0)[0] == [messages[0]]
    assert looping.due(3.0) == (messages[1:], 0.0)       # the end: start over at once
    assert looping.due(3.0) == ([messages[0]], 1.0) and looping.rounds == 1


@pytest.mark.unit
def test_the_replay_waits_for_a_client_to_subscribe_to_every_channel():
    from rlv_recording.live import Subscribers

    class Seen:
        def __init__(self, id_=0, topic=''):
            self.id, self.topic = id_, topic
    subscribers = Subscribers(2)
    subscribers.on_subscribe(Seen(1), Seen(topic='/a'))
    assert not subscribers.ready.is_set()
    subscribers.on_subscribe(Seen(1), Seen(topic='/b'))
    assert subscribers.ready.is_set()


@pytest.mark.unit
def test_a_port_in_use_is_one_line():
    import socket

    from rlv_recording.live import LiveError, LiveServer
    with socket.socket() as taken:
        taken.bind(('127.0.0.1', 0))
        taken.listen()
        with pytest.raises(LiveError, match=r'cannot serve on 127\.0\.0\.1:\d+'):
            LiveServer(taken.getsockname()[1])


@pytest.mark.unit
def test_live_keys_are_validated_and_refused_where_nobody_watches(tmp_path):
    from rlv_experiments import campaign_spec

    from rlv_common.params import ConfigurationError
    from rlv_sil import scenario as scenarios
    from rlv_sil.engines import direct
    base = scenarios.load_scenario('case2')
    with pytest.raises(ConfigurationError, match='live_port'):
        scenarios.apply_overrides(base, live=True, live_port=70000)
    live = scenarios.apply_overrides(base, live=True, live_port=0)
    settings = scenarios.resolve_run(live, str(tmp_path / 'run'))
    assert direct.refusal(settings) is not None and 'live' in direct.refusal(settings)
    assert settings.nodes['recorder']['live'] is True
    assert settings.nodes['recorder']['live_port'] == 0
    with pytest.raises(ConfigurationError, match='live: a campaign'):
        campaign_spec.parse_spec({'base': 'case2', 'live': True, 'runs': 2})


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
class Terminal:
    """A stream that says it is a terminal, as rich and the plain lines ask."""

    def __init__(self, tty: bool):
        import io
        self.buffer, self.tty = io.StringIO(), tty

    def isatty(self) -> bool:
        return self.tty

    def write(self, text: str) -> int:
        return self.buffer.write(text)

    def flush(self) -> None:
        pass


@pytest.mark.unit
def test_campaign_progress_shows_the_pass_rate_with_its_wilson_interval(monkeypatch):
    from rlv_experiments.campaign_outputs import Progress, pass_rate_text

    from rlv_analysis.campaign_results import wilson_interval
    low, high = wilson_interval(8, 10)
    assert pass_rate_text(8, 10) == f'pass rate 0.80 [{low:.2f}, {high:.2f}]'
    assert pass_rate_text(0, 0) == 'pass rate --'
    pipe = Terminal(tty=False)
    progress = Progress(20, stream=pipe)
    progress.update(10, 8, 2, 2, 10)
    progress.update(11, 9, 2, 2, 11)                     # within 10 s: no second line
    progress.update(20, 17, 3, 0, 20, final=True)
    lines = pipe.buffer.getvalue().splitlines()
    assert lines == [f'campaign: 10/20 done, 8 passed, 2 failed, 2 running, '
                     f'{pass_rate_text(8, 10)}, ETA {lines[0].rsplit("ETA ", 1)[1]}',
                     f'campaign: 20/20 done, 17 passed, 3 failed, 0 running, '
                     f'{pass_rate_text(17, 20)}, ETA --']
    monkeypatch.setenv('COLUMNS', '120')
    terminal = Terminal(tty=True)
    bar = Progress(20, stream=terminal)
    bar.update(10, 8, 2, 2, 10)
    bar.update(20, 17, 3, 0, 20, final=True)
    shown = terminal.buffer.getvalue()
    assert '20/20' in shown and pass_rate_text(17, 20) in shown and '\r' not in lines[0]
    monkeypatch.setenv('COLUMNS', '60')                  # narrow: the count stays whole
    narrow = Terminal(tty=True)
    bar = Progress(200, stream=narrow)
    bar.update(200, 170, 30, 0, 200, final=True)
    assert '200/200' in narrow.buffer.getvalue()
