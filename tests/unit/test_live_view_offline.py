"""The live view's parts without a graph (issue 28): the replay's pace, waiting for a
subscriber, a port in use, the live keys, the campaign's progress line."""

from __future__ import annotations

import pytest

# A port chosen free here is bound by the run later: no other live server in between.
pytestmark = pytest.mark.timing


# ------------------------------------------------------------------ pure parts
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


def test_a_port_in_use_is_one_line():
    import socket

    from rlv_recording.live import LiveError, LiveServer
    with socket.socket() as taken:
        taken.bind(('127.0.0.1', 0))
        taken.listen()
        with pytest.raises(LiveError, match=r'cannot serve on 127\.0\.0\.1:\d+'):
            LiveServer(taken.getsockname()[1])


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
