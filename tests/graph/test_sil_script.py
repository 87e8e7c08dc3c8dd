"""scripts/sil.sh as a user runs it: separate processes, exit code, summary."""

from __future__ import annotations

import json
import os
import subprocess

import pytest
from helpers import REPO_ROOT, every_step_has_a_torque_or_a_miss

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')


def run_sil(*args, timeout=240, cwd=None):
    env = dict(os.environ)
    return subprocess.run([SIL, *args], capture_output=True, text=True, timeout=timeout,
                          env=env, cwd=cwd, stdin=subprocess.DEVNULL)


def test_sil_runs_a_short_scenario_through_four_processes(tmp_path):
    out = tmp_path / 'run'
    result = run_sil('--duration', '3', '--out', str(out))
    assert result.returncode == 0, result.stdout + result.stderr
    assert 'sil: OK' in result.stdout
    assert 'settling [s]' in result.stdout and 'real-time factor' in result.stdout
    for role in ('plant', 'guidance', 'controller', 'recorder'):
        assert (out / 'logs' / f'{role}.log').stat().st_size > 0
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['controller'] == 'cabftsmc' and summary['torque_limit'] == '300000 N m'
    assert summary['metrics']['samples'] == 301
    assert summary['plant_final_status'] == 'finished'
    assert sorted(os.listdir(out / 'bag')) == ['bag_0.mcap', 'metadata.yaml']
    assert (out / 'bag' / 'bag_0.mcap').stat().st_size > 0


@pytest.mark.parametrize('args,message', [
    (('--scenario', 'nope'), "unknown scenario 'nope'"),
    (('--torque-limit', 'lots'), '--torque-limit must be a number'),
    (('--controller', 'pid'), "invalid choice: 'pid'"),
    (('--guidance', '/no/such/file.csv', '--duration', '1'), 'guidance file not found'),
])
def test_sil_rejects_bad_input_with_one_line(tmp_path, args, message):
    result = run_sil(*args, '--out', str(tmp_path / 'bad'), timeout=120)
    assert result.returncode != 0
    assert message in result.stderr
    assert 'Traceback' not in result.stderr + result.stdout


def test_sil_help_lists_the_options():
    result = run_sil('--help', timeout=60)
    assert result.returncode == 0
    for option in ('--scenario', '--controller', '--guidance', '--duration', '--rate',
                   '--torque-limit', '--mode', '--out'):
        assert option in result.stdout


@pytest.mark.timing
def test_sil_realtime_mode_paces_the_graph_and_reports_misses(tmp_path):
    out = tmp_path / 'realtime'
    result = run_sil('--mode', 'realtime', '--duration', '2', '--out', str(out), '--no-report')
    assert result.returncode == 0, result.stdout + result.stderr
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['mode'] == 'realtime' and summary['metrics']['samples'] == 201
    # Paced to the wall clock (factor 1): 2 s simulated take about 2 s of stepping.
    assert summary["timing"]["stepping_s"] > 1.5
    assert every_step_has_a_torque_or_a_miss(summary['plant_counters'])
