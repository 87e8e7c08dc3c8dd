"""The direct engine (rlv_sil.engines.direct) on its own: determinism, the run directory and
its bag, the refusals, the failures, the law study's closed loop (tests/graph/
test_direct_engine.py flies the same scenarios through the graph, back to back)."""

from __future__ import annotations

import os

import numpy as np
import pytest
from direct_runs import DISPERSED_PLANT, fly_direct, summary_of, write_scenario

from rlv_common.params import ConfigurationError

# ------------------------------------------------------------ back to back (the graph)


# ------------------------------------------------------------ the engine alone (no graph)
def test_a_direct_run_is_deterministic_and_its_bag_holds_what_memory_held(tmp_path):
    from rlv_analysis.run_data import load_series, series_digest
    path = write_scenario(tmp_path, 'dispersed', duration_s=1.5, plant=DISPERSED_PLANT)
    recorded = fly_direct(path, str(tmp_path / 'recorded'))
    in_memory = fly_direct(path, str(tmp_path / 'memory'), record=False)
    again = fly_direct(path, str(tmp_path / 'again'), record=False)
    assert recorded.exit_code == 0, recorded.failure
    digest = recorded.summary['state_digest_sha256']
    assert in_memory.summary['state_digest_sha256'] == digest
    assert again.summary['state_digest_sha256'] == digest
    assert in_memory.summary['metrics'] == recorded.summary['metrics']
    assert in_memory.summary['messages'] == recorded.summary['messages']
    assert recorded.summary['recorded_equals_published']
    assert in_memory.summary['mcap'] is None
    assert not os.path.exists(tmp_path / 'memory' / 'bag')
    series, statuses = load_series(str(tmp_path / 'recorded'))
    assert series_digest(series) == digest
    assert statuses[-1].message == 'finished'
    assert series.time_s.size == 151          # steps 0 .. 150, every signal of each
    assert summary_of(tmp_path / 'recorded')['result'] == 'ok'
    assert os.path.exists(tmp_path / 'recorded' / 'settings.json')
    assert 'stepping' in (tmp_path / 'recorded' / 'logs' / 'direct.log').read_text()


def test_the_direct_bag_is_a_rosbag2_bag_that_says_its_engine(tmp_path):
    from mcap.reader import make_reader
    from rlv_recording.run_layout import find_mcap
    path = write_scenario(tmp_path, 'short', duration_s=0.5)
    outcome = fly_direct(path, str(tmp_path / 'run'))
    assert outcome.exit_code == 0
    assert os.path.exists(tmp_path / 'run' / 'bag' / 'metadata.yaml')
    with open(find_mcap(str(tmp_path / 'run')), 'rb') as handle:
        reader = make_reader(handle)
        summary = reader.get_summary()
        metadata = {record.name: dict(record.metadata) for record in reader.iter_metadata()}
    topics = {channel.topic for channel in summary.channels.values()}
    assert {'/clock', '/rlv/attitude', '/rlv/torque_command', '/rlv/plant/status',
            '/rlv/geodetic'} <= topics
    custom = metadata['rosbag2']
    assert 'direct' in str(custom)


def test_composed_and_a_guidance_replay_are_refused(tmp_path):
    path = write_scenario(tmp_path, 'refused', duration_s=0.5)
    for options, needle in (({'one_process': ('plant', 'guidance')}, '--composed'),
                            ({'guidance_replay': str(tmp_path)}, '--guidance-replay')):
        with pytest.raises(ConfigurationError, match=needle):
            fly_direct(path, str(tmp_path / 'run'), **options)


def test_an_invalid_state_ends_the_run_as_the_plant_ends_it(tmp_path):
    path = write_scenario(tmp_path, 'dive', duration_s=5.0, plant={
        'initial_altitude_m': 50.0, 'initial_flight_path_deg': -10.0})
    outcome = fly_direct(path, str(tmp_path / 'run'))
    assert outcome.exit_code == 1
    assert outcome.failure.startswith('plant exited with exit code 1: plant state invalid')
    assert outcome.failure_kind == 'run'
    assert (tmp_path / 'run' / 'FAILED').read_text().startswith('plant exited')
    assert outcome.summary['result'].startswith('failed: plant exited')
    assert outcome.series.time_s[-1] < 5.0


def test_a_law_that_raises_is_the_runs_failure_and_the_steps_before_are_kept(tmp_path,
                                                                             monkeypatch):
    from rlv_controller.laws import law_class
    law = law_class('cabftsmc')
    original = law.step_values       # what the engine calls for a kernel law
    calls = {'n': 0}

    def failing(self, *args):
        calls['n'] += 1
        if calls['n'] > 20:
            raise ZeroDivisionError('gain schedule')
        return original(self, *args)
    monkeypatch.setattr(law, 'step_values', failing)
    path = write_scenario(tmp_path, 'crash', duration_s=1.0)
    outcome = fly_direct(path, str(tmp_path / 'run'))
    assert outcome.exit_code == 1
    assert 'controller crashed: ZeroDivisionError: gain schedule' in outcome.failure
    assert outcome.failure_kind == 'run'
    assert outcome.series.time_s.size == 20
    assert outcome.summary['plant_counters']['steps'] == '20'


def test_the_law_study_closed_loop_is_the_direct_engine():
    """simulate() flies the reference scenario's plant: its unlimited CABFTSMC run equals a
    direct run of the same scenario, value for value."""
    from rlv_analysis.run_data import series_from
    from rlv_common import contract
    from rlv_sil import scenario as scenarios
    from rlv_sil.engines.direct import fly, simulate
    run = simulate('cabftsmc', 3.0e5, duration_s=1.0, params={'torque_limit_Nm': 3.0e5})
    settings = scenarios.resolve_run(scenarios.apply_overrides(
        scenarios.load_scenario('case2'), duration_s=1.0), '', scenarios.GRAPH_ROLES)
    _, _, recording = fly(settings)
    series = series_from(recording.stamped, 'case2')
    assert run['completed']
    assert np.array_equal(run['attitude'], series.attitude_rad)
    assert np.array_equal(run['applied'], series.applied_torque_Nm)
    s1 = np.array([recording.stamped[contract.CONTROLLER_SLIDING_OUTER.name][stamp]
                   for stamp in sorted(recording.stamped[contract.APPLIED_TORQUE.name])])
    assert np.array_equal(run['diag']['s1'], s1)
