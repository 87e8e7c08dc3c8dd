"""The direct engine (rlv_sil.engines.direct) against the graph it stands for.

Back to back: the same scenario flown through the four-process graph and in the direct
engine gives the same state digest - the shipped scenarios and dispersed ones (inertia
error, initial rates, random disturbance, asymmetric torque limits, sensor noise, bias,
quantization and delay, actuator delay, lag, slew, quantization and loss of
effectiveness, torque drops). The unit tests need no graph: determinism, the run
directory, the refusals, the failures.
"""

from __future__ import annotations

import json
import os
import subprocess

import pytest
import yaml
from helpers import REFERENCE_DURATION_S, REPO_ROOT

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


def sil(*args, timeout_s: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([SIL, '--no-report', *args], capture_output=True, text=True,
                          timeout=timeout_s, stdin=subprocess.DEVNULL)


def summary_of(run_dir) -> dict:
    with open(os.path.join(str(run_dir), 'summary.json'), encoding='utf-8') as handle:
        return json.load(handle)


def stepping_counters(summary: dict) -> dict:
    """The plant's counters but the guidance commands it heard. The guidance's command for
    the last step serves the controller; whether it reaches the plant's executor before the
    last torque (and so the final status) is a race in the graph (seen under load: 250 of
    251), and the plant uses that count only to tell a silent guidance from a silent
    controller."""
    return {key: value for key, value in summary['plant_counters'].items()
            if key != 'guidance_commands_received'}


def fly_direct(scenario_path: str, run_dir: str, **options):
    from rlv_sil import engines
    from rlv_sil import scenario as scenarios
    return engines.fly_scenario(scenarios.load_scenario(scenario_path), run_dir,
                                engine=engines.DIRECT, report=False, **options)


# ------------------------------------------------------------ back to back (the graph)
def test_the_reference_run_has_the_graphs_digest_in_the_direct_engine(reference_run, tmp_path):
    result = sil('--engine', 'direct', '--duration', str(REFERENCE_DURATION_S),
                 '--out', str(tmp_path / 'direct'))
    assert result.returncode == 0, result.stdout + result.stderr
    graph, direct = summary_of(reference_run), summary_of(tmp_path / 'direct')
    assert direct['engine'] == 'direct' and graph['engine'] == 'graph'
    assert direct['state_digest_sha256'] == graph['state_digest_sha256']
    assert direct['metrics'] == graph['metrics']
    assert stepping_counters(direct) == stepping_counters(graph)
    assert direct['messages'] == graph['messages']
    assert direct['recorded_equals_published']


@pytest.mark.parametrize('scenario, keys', [
    ('case1', {}), ('case1_bosmc', {}), ('case1c', {}),
    ('dispersed', {'plant': DISPERSED_PLANT}),
    ('dispersed_abftsmc', {'plant': DISPERSED_PLANT, 'controller': 'abftsmc'}),
    ('dispersed_paper', {'plant': DISPERSED_PLANT, 'preset': 'paper'}),
])
def test_graph_and_direct_engine_give_the_same_digest(tmp_path, scenario, keys):
    base = scenario if not keys else 'case2'
    path = write_scenario(tmp_path, scenario, base, duration_s=2.5, **keys)
    graph = sil('--scenario', path, '--out', str(tmp_path / 'graph'))
    assert graph.returncode == 0, graph.stdout + graph.stderr
    direct = sil('--scenario', path, '--engine', 'direct', '--out', str(tmp_path / 'direct'))
    assert direct.returncode == 0, direct.stdout + direct.stderr
    graph_summary, direct_summary = summary_of(tmp_path / 'graph'), summary_of(tmp_path /
                                                                               'direct')
    assert direct_summary['state_digest_sha256'] == graph_summary['state_digest_sha256']
    assert direct_summary['metrics'] == graph_summary['metrics']
    assert stepping_counters(direct_summary) == stepping_counters(graph_summary)
    if scenario.startswith('dispersed'):
        assert int(graph_summary['plant_counters']['torque_drops']) > 0


# ------------------------------------------------------------ the engine alone (no graph)


@pytest.mark.parametrize('change, needle', [
    ({'mode': 'realtime'}, 'only lockstep runs'),
    ({'controller_command': 'true'}, 'external controller'),
])
def test_what_cannot_be_identical_is_refused_with_one_line(tmp_path, change, needle):
    path = write_scenario(tmp_path, 'refused', duration_s=0.5, **change)
    with pytest.raises(ConfigurationError) as error:
        fly_direct(path, str(tmp_path / 'run'))
    assert needle in str(error.value) and '\n' not in str(error.value)
    assert not os.path.exists(tmp_path / 'run')
    result = sil('--scenario', path, '--engine', 'direct', '--out', str(tmp_path / 'cli'))
    assert result.returncode == 2
    assert needle in result.stderr and len(result.stderr.strip().splitlines()) == 1


