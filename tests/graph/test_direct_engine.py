"""The direct engine (rlv_sil.engines.direct) against the graph it stands for.

Back to back: the same scenario flown through the four-process graph and in the direct
engine gives the same state digest - the shipped scenarios and dispersed ones (inertia
error, initial rates, random disturbance, asymmetric torque limits, sensor noise, bias,
quantization and delay, actuator delay, lag, slew, quantization and loss of
effectiveness, torque drops). tests/unit/test_direct_engine_alone.py flies the engine on
its own: determinism, the run directory, the refusals, the failures.
"""

from __future__ import annotations

import os
import subprocess

import pytest
from direct_runs import DISPERSED_PLANT, fly_direct, summary_of, write_scenario
from helpers import REFERENCE_DURATION_S, REPO_ROOT

from rlv_common.params import ConfigurationError

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')

def sil(*args, timeout_s: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([SIL, '--no-report', *args], capture_output=True, text=True,
                          timeout=timeout_s, stdin=subprocess.DEVNULL)


def stepping_counters(summary: dict) -> dict:
    """The plant's counters but the guidance commands it heard. The guidance's command for
    the last step serves the controller; whether it reaches the plant's executor before the
    last torque (and so the final status) is a race in the graph (seen under load: 250 of
    251), and the plant uses that count only to tell a silent guidance from a silent
    controller."""
    return {key: value for key, value in summary['plant_counters'].items()
            if key != 'guidance_commands_received'}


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


