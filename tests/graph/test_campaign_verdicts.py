"""Verdicts over campaigns: paired comparison against a baseline (--compare, --baseline),
adaptive stopping (--until-halfwidth) and JUnit output, on the direct engine."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yaml
from campaign_specs import SHORT

from rlv_common.exit_codes import EXIT_USAGE, EXIT_WORSE

# One worker for the module, whose runs are session-scoped fixtures: each is flown once
# (a module fixture would be flown again whenever another module's test ran between).
pytestmark = pytest.mark.xdist_group('verdicts')

MIXED = {**SHORT, 'runs': 8, 'criteria': {'max_error_after_deg': {'after_s': 1.5,
                                                                   'limit': 6.5}}}


def write(tmp_path, name: str, **changes) -> str:
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump({**MIXED, **changes}))
    return str(path)


def campaign(*args, timeout=300):
    return subprocess.run([sys.executable, '-m', 'rlv_experiments.campaign', *args,
                           *(('--workers', '2') if '--compare' not in args else ())],
                          capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


@pytest.fixture(scope='session')
def baseline(tmp_path_factory):
    root = tmp_path_factory.mktemp('verdicts')
    out = root / 'baseline'
    result = campaign(write(root, 'spec'), '--engine', 'direct', '--out', str(out), '--junit',
                      str(root / 'baseline.xml'))
    assert result.returncode == 0, result.stderr
    return out


def rows_of(out_dir) -> dict[int, dict]:
    rows_dir = os.path.join(out_dir, 'rows')
    return {int(name[:4]): json.load(open(os.path.join(rows_dir, name)))
            for name in sorted(os.listdir(rows_dir))}


def test_a_rerun_of_the_same_spec_is_not_worse(baseline, tmp_path):
    out = tmp_path / 'rerun'
    result = campaign(write(tmp_path, 'spec'), '--engine', 'direct', '--out', str(out),
                      '--baseline', str(baseline))
    assert result.returncode == 0, result.stderr
    assert 'not worse over 8 paired runs' in result.stdout
    report = (out / 'campaign.md').read_text()
    assert '## Against the baseline' in report and '**not worse**' in report
    again = campaign('--compare', str(baseline), str(out))
    assert again.returncode == 0, again.stderr


def test_a_fixed_setting_that_fails_every_run_is_worse(baseline, tmp_path):
    out = tmp_path / 'weak'
    result = campaign(write(tmp_path, 'weak', **{'plant.actuator_effectiveness': 0.05}),
                      '--engine', 'direct', '--out', str(out), '--baseline', str(baseline))
    assert result.returncode == EXIT_WORSE, result.stdout + result.stderr
    assert 'WORSE' in result.stdout
    rows, base = rows_of(out), rows_of(baseline)
    assert not any(row['passed'] for row in rows.values())
    comparison = json.loads((out / 'comparison.json').read_text())
    worsened = sum(1 for i in rows if base[i]['passed'] and not rows[i]['passed'])
    assert comparison['pass_rate']['worsened'] == worsened > 0
    assert comparison['pass_rate']['worse']
    report = (out / 'campaign.md').read_text()
    assert 'The runs that regressed most' in report and 'scripts/sil.sh --scenario' in report


def test_worse_on_a_key_metric_alone_is_worse(baseline, tmp_path):
    """Rate noise leaves the tracking verdicts but makes the torque chatter."""
    out = tmp_path / 'noisy'
    result = campaign(write(tmp_path, 'noisy', **{'plant.body_rate_noise_std_degps': 0.2}),
                      '--engine', 'direct', '--out', str(out))
    assert result.returncode == 0, result.stderr
    compared = campaign('--compare', str(baseline), str(out))
    assert compared.returncode == EXIT_WORSE, compared.stdout + compared.stderr
    comparison = json.loads((out / 'comparison.json').read_text())
    chattering = next(row for row in comparison['metrics']
                      if row['column'] == 'max_chattering_Nmps')
    # The truth, from the rows: every paired difference is an increase.
    rows, base = rows_of(out), rows_of(baseline)
    differences = np.array([rows[i]['max_chattering_Nmps'] - base[i]['max_chattering_Nmps']
                            for i in rows])
    assert np.all(differences > 0)
    assert chattering['worse'] and chattering['low'] > 0
    assert chattering['mean_difference'] == pytest.approx(differences.mean())


def test_other_dispersions_cannot_be_paired(baseline, tmp_path):
    result = campaign(write(tmp_path, 'other', seed=12), '--engine', 'direct', '--out',
                      str(tmp_path / 'other'), '--baseline', str(baseline))
    assert result.returncode == EXIT_USAGE
    assert 'run 0 flew' in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / 'other' / 'rows').exists()     # refused before any run


def test_adaptive_stopping_stops_on_the_first_runs(tmp_path):
    out = tmp_path / 'adaptive'
    spec = write(tmp_path, 'many', runs=200,
                 criteria={'max_error_after_deg': {'after_s': 1.5, 'limit': 30.0}})
    result = campaign(spec, '--engine', 'direct', '--out', str(out), '--until-halfwidth',
                      '0.2', '--fail-under', '0.9', '--junit', str(tmp_path / 'runs.xml'))
    assert result.returncode == 0, result.stderr
    rows = rows_of(out)
    assert 6 <= len(rows) <= 40      # all pass: a half-width of 0.2 takes 6, plus those under way
    assert sorted(rows) == list(range(len(rows)))          # a prefix of the spec's runs
    assert all(row['passed'] for row in rows.values())
    assert 'stopping early' in result.stderr
    report = (out / 'campaign.md').read_text()
    assert 'stopped early' in report
    suite = ET.parse(tmp_path / 'runs.xml').getroot()
    assert suite.get('tests') == '200' and suite.get('failures') == '0'
    assert int(suite.get('skipped')) == 200 - len(rows)


def test_junit_lists_failed_criteria_as_failures(baseline):
    rows = rows_of(baseline)
    suite = ET.parse(baseline.parent / 'baseline.xml').getroot()
    assert suite.get('tests') == '8'
    failures = [case for case in suite.iter('testcase') if case.find('failure') is not None]
    assert len(failures) == sum(1 for row in rows.values() if not row['passed']) > 0
    assert 'max_error_after_deg' in failures[0].find('failure').get('message')
    assert all(case.find('system-out').text.startswith('scripts/sil.sh --scenario')
               for case in suite.iter('testcase'))


def test_sobol_sampling_is_saltellis_design_and_the_report_ranks_the_limit_first(tmp_path):
    """sampling: sobol flies SALib's Saltelli design through the inverse CDFs; the report's
    Sobol indices put the peak applied torque on the torque limit (it saturates)."""
    from rlv_experiments import campaign_spec
    from SALib.sample import sobol as saltelli
    dispersions = {'plant.torque_limit_Nm': {'uniform': [2.0e5, 3.5e5], 'shared': True},
                   'plant.inertia_error_scale': {'uniform': [-0.2, 0.4]}}
    wrong = write(tmp_path, 'wrong', runs=20, sampling='sobol', dispersions=dispersions)
    with pytest.raises(campaign_spec.ConfigurationError, match='runs: sampling sobol .* 24'):
        campaign_spec.load_spec(wrong)
    spec = write(tmp_path, 'sobol', runs=24, sampling='sobol', dispersions=dispersions)
    out = tmp_path / 'sobol'
    result = campaign(spec, '--engine', 'direct', '--out', str(out))
    assert result.returncode == 0, result.stderr
    rows = rows_of(out)
    design = np.clip(saltelli.sample({'num_vars': 2, 'names': ['a', 'b'],
                                      'bounds': [[0, 1]] * 2}, 4, calc_second_order=True,
                                     scramble=True, seed=MIXED['seed']), 1e-12, 1 - 1e-12)
    paths = [d.path for d in campaign_spec.load_spec(spec).dispersions]   # the design's columns
    limit, inertia = paths.index('plant.torque_limit_Nm'), paths.index('plant.inertia_error_scale')
    for index, row in rows.items():
        assert row['plant.torque_limit_Nm[0]'] == pytest.approx(2.0e5 + 1.5e5 * design[index,
                                                                                      limit])
        assert row['plant.inertia_error_scale'] == pytest.approx(-0.2 + 0.6 * design[index,
                                                                                    inertia])
    report = (out / 'campaign.md').read_text()
    assert '## Sobol indices' in report and (out / 'figures' / 'sobol.png').exists()
    line = next(line for line in report.splitlines()
                if line.startswith('| plant.torque_limit_Nm[0] |') and '±' in line)
    other = next(line for line in report.splitlines()
                 if line.startswith('| plant.inertia_error_scale |') and '±' in line)
    header = next(line for line in report.splitlines() if line.startswith('| dimension |'))
    def cells(text: str) -> list[str]:          # a Markdown row; an escaped \| stays
        return [cell.strip() for cell in re.split(r'(?<!\\)\|', text)]
    column = cells(header).index('peak applied torque over axes [N m] S1 / ST')
    total = lambda text: float(cells(text)[column].split('/')[1].split('±')[0])  # noqa: E731
    # The peak applied torque is the limit whatever the inertia: the inertia's total index
    # vanishes, the limit's does not (24 runs: the indices themselves are rough).
    assert total(other) < 0.05 < total(line)
