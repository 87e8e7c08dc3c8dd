"""The direct engine (rlv_sil.engines.direct) on its own: determinism, the run directory and
its bag, the refusals, the failures, the law study's closed loop (tests/graph/
test_direct_engine.py flies the same scenarios through the graph, back to back)."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import yaml
from helpers import REPO_ROOT

from rlv_common.params import ConfigurationError

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')

# Every plant feature that changes the numbers, at once (a plant feature added later
# belongs here too: the two engines must stay equal).
DISPERSED_PLANT = {
    'inertia_error_scale': 0.35,
    'inertia_perturbation': [0.02, -0.03, 0.01, -0.03, 0.04, 0.01],
    'initial_body_rate_degps': [1.5, -0.8, 0.6],
    'initial_attitude_deg': [3.0, 0.5, 4.0],
    'disturbance_model': 'band_limited_random', 'disturbance_random_std_Nm': 4.0e4,
    'disturbance_random_bandwidth_hz': 3.0, 'disturbance_random_seed': 11,
    'torque_limit_mode': 'asymmetric', 'torque_limit_Nm': [2.5e5, 2.8e5, 2.6e5],
    'torque_limit_lower_Nm': [-2.2e5, -3.0e5, -2.4e5],
    'torque_rate_limit_Nmps': 4.0e6,
    'attitude_noise_std_deg': 0.02, 'body_rate_noise_std_degps': 0.05,
    'attitude_bias_deg': [0.01, -0.02, 0.0], 'body_rate_bias_walk_degps_per_sqrt_s': 0.01,
    'attitude_quantum_deg': 0.001, 'measurement_delay_steps': 1, 'sensor_seed': 5,
    'actuator_delay_steps': 1, 'actuator_bandwidth_hz': 12.0, 'actuator_quantum_Nm': 50.0,
    'actuator_effectiveness': [1.0, 0.7, 1.0], 'actuator_effectiveness_time_s': 1.0,
    'torque_drop_probability': 0.05, 'torque_drop_seed': 3,
    'actuator_stuck_time_s': [100.0, 100.0, 1.2],
    'aero_lift_scale': 1.08, 'aero_drag_scale': 0.93, 'aero_side_force_scale': 1.05,
}


def write_scenario(directory, name: str, base: str = 'case2', **keys) -> str:
    from rlv_sil.scenario import load_scenario
    source = load_scenario(base).source
    with open(source, encoding='utf-8') as handle:
        document = yaml.safe_load(handle) or {}
    document.update(name=name, **keys)
    path = os.path.join(str(directory), f'{name}.yaml')
    with open(path, 'w', encoding='utf-8') as handle:
        yaml.safe_dump(document, handle)
    return path


def summary_of(run_dir) -> dict:
    with open(os.path.join(str(run_dir), 'summary.json'), encoding='utf-8') as handle:
        return json.load(handle)


def fly_direct(scenario_path: str, run_dir: str, **options):
    from rlv_sil import engines
    from rlv_sil import scenario as scenarios
    return engines.fly_scenario(scenarios.load_scenario(scenario_path), run_dir,
                                engine=engines.DIRECT, report=False, **options)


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
