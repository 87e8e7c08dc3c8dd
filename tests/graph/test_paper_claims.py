"""The paper's claims (docs/design.md §8 (Paper claims)), asserted on short runs
through scripts/sil.sh --engine direct (the graph's recorded states bit for bit,
tests/test_direct_engine.py; the law and plant logic is what is judged here).

Each case runs once (module-scoped fixtures), 10 s, and is judged from its recorded
MCAP with rlv_analysis.metrics (the metrics' only definition). The thresholds are the
claims' own, imported from rlv_analysis.reproduction.claims; the measured values come
from the runs, so each test can fail. The last tests run scripts/reproduce.sh --quick
--skip-sweep on the direct engine and check the generated report, and fly one
reproduction run through both engines.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess

import numpy as np
import pytest
from helpers import REPO_ROOT

from rlv_analysis.metrics import (
    AXES,
    CHANNELS,
    SETTLING_BAND_DEG,
    TRACKING_BOUND_DEG,
    compute_metrics,
)
from rlv_analysis.reproduction.claims import (
    CASE1_SETTLING_BOUND_S,
    CHATTER_RATIO_MIN,
    DIVERGED_ERROR_DEG,
    LIMIT_NM,
    LIMIT_TOLERANCE,
    LOSS_CHECK_FROM_S,
    STEADY_FROM_S,
    TRANSIENT_END_S,
)
from rlv_analysis.run_data import load_series

# One worker for the module, whose runs are session-scoped fixtures: each is flown once
# (a module fixture would be flown again whenever another module's test ran between).
pytestmark = pytest.mark.xdist_group('paper_claims')

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')
REPRODUCE = os.path.join(REPO_ROOT, 'scripts', 'reproduce.sh')
DURATION_S = 10.0          # the reference profile's first maneuver starts at 10 s


class Run:
    def __init__(self, name, run_dir, result):
        self.name = name
        self.run_dir = run_dir
        self.returncode = result.returncode
        self.output = result.stdout + result.stderr
        assert os.path.exists(os.path.join(run_dir, 'bag', 'bag_0.mcap')), (
            f'{name}: nothing recorded\n{self.output[-3000:]}')
        self.series, self.statuses = load_series(run_dir)
        limited = name in ('case1c', 'case2')
        self.metrics = compute_metrics(self.series, np.full(3, LIMIT_NM) if limited else None)

    @property
    def final_status(self):
        return self.statuses[-1].message if self.statuses else None

    def settling(self):
        return [self.metrics['channels'][n]['settling_time_s'] for n in CHANNELS]

    def error_deg(self):
        return np.degrees(np.abs(self.series.attitude_rad - self.series.command_rad))

    def steady_metrics(self):
        """The metrics of the part of the run from STEADY_FROM_S on."""
        from rlv_analysis.metrics import RunSeries
        s = self.series
        mask = s.time_s >= STEADY_FROM_S
        return compute_metrics(RunSeries(s.time_s[mask], s.attitude_rad[mask],
                                         s.command_rad[mask], s.torque_command_Nm[mask],
                                         s.applied_torque_Nm[mask], s.body_rate_radps[mask]))


def record(name, tmp_path_factory) -> Run:
    run_dir = str(tmp_path_factory.mktemp(name) / 'run')
    env = dict(os.environ)
    result = subprocess.run([SIL, '--scenario', name, '--duration', f'{DURATION_S:g}',
                             '--engine', 'direct', '--out', run_dir, '--no-report'],
                            capture_output=True, text=True,
                            timeout=300, env=env, stdin=subprocess.DEVNULL)
    return Run(name, run_dir, result)


@pytest.fixture(scope='session')
def case1(tmp_path_factory):
    run = record('case1', tmp_path_factory)
    assert run.returncode == 0, run.output[-3000:]
    return run


@pytest.fixture(scope='session')
def bosmc(tmp_path_factory):
    run = record('case1_bosmc', tmp_path_factory)
    assert run.returncode == 0, run.output[-3000:]
    return run


@pytest.fixture(scope='session')
def case1c(tmp_path_factory):
    return record('case1c', tmp_path_factory)     # may stop on a validity limit: exit 1


@pytest.fixture(scope='session')
def case2(tmp_path_factory):
    run = record('case2', tmp_path_factory)
    assert run.returncode == 0, run.output[-3000:]
    return run


def test_claim1_case1_settles_within_4s_and_torque_exceeds_the_limit(case1):
    settle = case1.settling()
    assert all(v is not None and v <= CASE1_SETTLING_BOUND_S for v in settle), (
        f'settling {settle} s')
    peaks = [case1.metrics['torque'][a]['peak_command_Nm'] for a in AXES]
    assert max(peaks) > LIMIT_NM, f'peak torque {peaks} N m'
    # ... in the transient only: after the settling bound every axis is back below the limit.
    late = np.abs(case1.series.torque_command_Nm[case1.series.time_s >= CASE1_SETTLING_BOUND_S])
    assert late.max() < LIMIT_NM, (
        f'|u| {late.max():.3g} N m after {CASE1_SETTLING_BOUND_S:g} s')
    assert case1.metrics['tracking']['ok_everywhere']


def test_claim2_bosmc_chatters_and_is_not_more_precise(case1, bosmc):
    assert all(v is not None for v in bosmc.settling()), f'BOSMC settling {bosmc.settling()}'
    # Chattering index (total variation per second) in the steady state; over the whole
    # run both laws share one large transient swing, which is not chattering.
    steady_a, steady_b = case1.steady_metrics(), bosmc.steady_metrics()
    ratios = [steady_b['torque'][a]['total_variation_per_s_Nm']
              / steady_a['torque'][a]['total_variation_per_s_Nm'] for a in AXES]
    assert min(ratios) >= CHATTER_RATIO_MIN, f'BOSMC/ABFTSMC torque total variation {ratios}'
    quiet = 'max_abs_error_after_8s_outside_maneuvers_deg'
    err_a = [case1.metrics['channels'][n][quiet] for n in CHANNELS]
    err_b = [bosmc.metrics['channels'][n][quiet] for n in CHANNELS]
    assert all(b >= a for a, b in zip(err_a, err_b)), (
        f'steady |e| ABFTSMC {err_a}, BOSMC {err_b} deg')


def test_claim3_case1c_loses_tracking(case1c, capsys):
    late = case1c.error_deg()[case1c.series.time_s >= LOSS_CHECK_FROM_S]
    worst = float(late.max()) if late.size else 0.0
    stopped = case1c.returncode != 0 or case1c.final_status == 'aborted'
    if stopped:
        reason = re.search(r'sil: FAILED: (.*)', case1c.output)
        observed = (f'the plant stopped at t = {case1c.series.time_s[-1]:.2f} s: '
                    f'{reason.group(1) if reason else case1c.final_status}')
    else:
        observed = (f'the run completed; max |e| for t >= {LOSS_CHECK_FROM_S:g} s = '
                    f'{", ".join(f"{v:.2f}" for v in late.max(axis=0))} deg (alpha, beta, sigma)')
    with capsys.disabled():
        print(f'\n[claim 3] Case 1c observed: {observed}')
    assert stopped or worst > DIVERGED_ERROR_DEG, f'Case 1c kept tracking: {observed}'


def test_claim4_case2_respects_the_limit_tracks_and_is_slower(case1, case2):
    s, m = case2.series, case2.metrics
    assert np.abs(s.applied_torque_Nm).max() <= LIMIT_NM * (1 + LIMIT_TOLERANCE)
    saturated = [m['torque'][a]['time_in_saturation_s'] for a in AXES]
    last = [m['torque'][a]['last_saturated_s'] for a in AXES]
    assert max(saturated) > 0.0, 'Case 2 never saturated: the limit was not exercised'
    assert all(v is None or v <= TRANSIENT_END_S for v in last), f'last saturated {last} s'
    settle = case2.settling()
    assert all(v is not None for v in settle), f'settling {settle}'
    error = case2.error_deg()
    after = s.time_s >= TRANSIENT_END_S
    assert (error[after, 0].max() < SETTLING_BAND_DEG
            and error[after, 1].max() < SETTLING_BAND_DEG), (
        f'max |e| after {TRANSIENT_END_S:g} s {error[after].max(axis=0)} deg')
    sigma_quiet = m['channels']['sigma']['max_abs_error_after_8s_outside_maneuvers_deg']
    assert error[after, 2].max() < TRACKING_BOUND_DEG and sigma_quiet < TRACKING_BOUND_DEG
    slower = [b - a for a, b in zip(case1.settling(), settle)]
    assert all(d > 0 for d in slower), f'Case 2 - Case 1 settling {slower} s'


def test_reproduce_quick_writes_the_report_with_a_claims_table(tmp_path):
    out, work = tmp_path / 'report', tmp_path / 'work'
    env = dict(os.environ)
    result = subprocess.run([REPRODUCE, '--quick', '--skip-sweep', '--engine', 'direct',
                             '--out', str(out), '--work-dir', str(work)], capture_output=True,
                            text=True, timeout=600, env=env, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
    text = (out / 'README.md').read_text(encoding='utf-8')
    assert 'reproduced in the direct engine' in text
    assert 'scripts/reproduce.sh --quick --skip-sweep --engine direct' in text
    assert '## Claims' in text
    assert '| # | preset | claim | paper | measured here | agrees | why |' in text
    rows = re.findall(r'^\| (\w+) \| (paper|bench) \| .* \| \*\*(yes|partly|no)\*\* \| .* \|$',
                      text, re.M)
    for preset in ('paper', 'bench'):
        assert {row[0] for row in rows if row[1] == preset} >= {
            '1a', '1b', '1c', '2a', '2b', '3', '4a', '4b', '4c', '4d'}
    assert "## The paper's stability conditions against this scenario" in text
    assert 'Assumption 8' in text and 'Remark 10' in text
    for name in re.findall(r'\]\(figures/([^)]+)\)', text):
        assert (out / 'figures' / name).stat().st_size > 0, name
    assert len(list((out / 'figures').glob('fig*.png'))) >= 5
    # The report's numbers are the recordings' numbers.
    results = json.loads((out / 'results.json').read_text(encoding='utf-8'))
    series, _ = load_series(str(work / 'case1'))
    fresh = compute_metrics(series)
    reported = results['runs']['case1']['metrics']
    for name in CHANNELS:
        a = reported['channels'][name]['settling_time_s']
        b = fresh['channels'][name]['settling_time_s']
        assert a == b or math.isclose(a, b)
        assert f'{b:.2f}' in text
    assert {(c['id'], c['preset']): c['verdict'] for c in results['claims']} == {
        (row[0], row[1]): row[2] for row in rows}
    assert {'case2', 'paper_case2', 'case1', 'paper_case1'} <= set(results['conditions'])
    assert results['engine'] == 'direct'


def test_a_reproduction_run_records_the_same_states_on_both_engines(tmp_path):
    """The reproduction's own call of the runner (the paper preset, the law told of another
    limit than the plant's), through the four processes and in the direct engine."""
    from rlv_experiments.reproduction import run_scenario
    digests = {}
    for engine in ('graph', 'direct'):
        run_dir = tmp_path / engine
        outcome = run_scenario('case2', str(run_dir), duration_s=1.5,
                               plant={'torque_limit_Nm': [2.5e5] * 3}, controller_gains={},
                               law_torque_limit_Nm=3e5, preset='paper',
                               log_path=str(tmp_path / f'{engine}.log'), engine=engine)
        assert outcome.exit_code == 0, outcome.failure
        summary = json.loads((run_dir / 'summary.json').read_text())
        assert summary['metrics']['samples'] == 151
        digests[engine] = summary['state_digest_sha256']
    assert digests['graph'] == digests['direct']
    assert 'ROS_DOMAIN_ID=' in (tmp_path / 'graph.log').read_text()
