"""Reports without a recorded run: an empty run directory, the reproduction stopped by an
interrupted run, the Foxglove layout."""

from __future__ import annotations

import json
import os

import pytest
from helpers import REPO_ROOT

# One worker for the module: its module-scoped runs are flown once, not once per worker.
pytestmark = pytest.mark.xdist_group('report')

LAYOUT = os.path.join(REPO_ROOT, 'docs', 'foxglove-layout.json')


def test_empty_run_dir_gives_one_line_error_in_process(tmp_path, capsys):
    from rlv_analysis.report import main
    assert main([str(tmp_path)]) != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and 'no .mcap' in err


# ----------------------------------------------------------------- reproduction, injected runner

class FakeOutcome:
    def __init__(self, exit_code, failure, run_dir):
        self.exit_code, self.failure, self.wall_s, self.run_dir = exit_code, failure, 0.5, run_dir


def test_reproduction_stops_when_a_run_is_interrupted(tmp_path, capsys):
    from rlv_experiments import reproduction
    calls = []

    def interrupted(base, run_dir, **kwargs):
        calls.append(base)
        return FakeOutcome(130, None, run_dir)
    assert reproduction.main(['--skip-sweep', '--out', str(tmp_path / 'out'), '--work-dir',
                              str(tmp_path / 'work')], run_scenario=interrupted) == 130
    assert calls == ['case1'] and 'interrupted' in capsys.readouterr().err
    assert not (tmp_path / 'out' / 'README.md').exists()


# ----------------------------------------------------------------- Foxglove layout

def _layout_leaves(node):
    if isinstance(node, str):
        yield node
        return
    assert set(node) >= {'first', 'second', 'direction'}, node
    assert node['direction'] in ('row', 'column')
    yield from _layout_leaves(node['first'])
    yield from _layout_leaves(node['second'])


def _resolve_field(msg_type, fields):
    value = msg_type()
    for name in fields:
        assert hasattr(value, name), f'{msg_type.__name__} has no field {name!r}'
        value = getattr(value, name)
    return value


def test_foxglove_layout_is_valid_and_uses_contract_topics():
    from rlv_common import contract
    with open(LAYOUT, encoding='utf-8') as handle:
        layout = json.load(handle)
    assert set(layout) >= {'configById', 'layout', 'globalVariables', 'userNodes',
                           'playbackConfig'}
    panels = layout['configById']
    leaves = list(_layout_leaves(layout['layout']))
    assert sorted(leaves) == sorted(panels)
    topics = {topic.name: topic for topic in contract.RECORDED_TOPICS}
    referenced = set()
    reference_lines = 0
    for panel_id, config in panels.items():
        kind = panel_id.split('!')[0]
        if kind == 'Plot':
            assert config['paths'], panel_id
            for item in config['paths']:
                value = item['value']
                try:
                    float(value)
                    reference_lines += 1
                    continue
                except ValueError:
                    pass
                topic_name, _, field_path = value.partition('.')
                assert topic_name in topics, f'{panel_id}: {topic_name} not in contract'
                fields = [f for f in field_path.split('.') if not f.startswith('@')]
                leaf = _resolve_field(topics[topic_name].msg_type, fields)
                assert isinstance(leaf, float), f'{value} is not a number'
                referenced.add(topic_name)
        elif kind == 'Map':
            assert config['followTopic'] in topics
            assert topics[config['followTopic']].msg_type.__name__ == 'NavSatFix'
            referenced.add(config['followTopic'])
        elif kind == 'RawMessages':
            assert config['topicPath'] in topics
            referenced.add(config['topicPath'])
    assert reference_lines >= 2   # the torque limit, both signs
    for topic in (contract.ATTITUDE, contract.GUIDANCE_COMMAND, contract.BODY_RATE,
                  contract.CONTROLLER_RATE_COMMAND, contract.TORQUE_COMMAND,
                  contract.APPLIED_TORQUE, contract.GEODETIC):
        assert topic.name in referenced, topic.name


