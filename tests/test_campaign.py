"""Monte Carlo campaigns: spec validation, sampling, the local and an external Dask cluster,
resume after an interruption, a killed worker, and rerun-by-scenario digest equality."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from rlv_experiments import campaign_spec
from rlv_experiments.campaign_sampling import sample

from rlv_common.params import ConfigurationError

SHORT = {'name': 'short', 'base': 'case2', 'runs': 4, 'seed': 11, 'duration_s': 2.0,
         'dispersions': {'plant.inertia_error_scale': {'uniform': [-0.2, 0.4]},
                         'plant.initial_attitude_deg': {'normal': {'mean': [2, 1, 5],
                                                                   'std': [1, 0.5, 2]}},
                         'plant.torque_limit_Nm': {'uniform': [2.5e5, 3.5e5], 'shared': True}},
         'criteria': {'max_error_after_deg': {'after_s': 1.5, 'limit': 5.0}}}


def write_spec(tmp_path, **changes) -> str:
    path = tmp_path / 'spec.yaml'
    path.write_text(yaml.safe_dump({**SHORT, **changes}))
    return str(path)


def campaign(*args, timeout=240, **kwargs):
    return subprocess.run([sys.executable, '-m', 'rlv_experiments.campaign', *args],
                          capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL, **kwargs)


def rows_of(out_dir) -> dict[int, dict]:
    rows_dir = os.path.join(out_dir, 'rows')
    rows = [json.load(open(os.path.join(rows_dir, n))) for n in sorted(os.listdir(rows_dir))]
    return {row['run']: row for row in rows}


@pytest.mark.parametrize('changes, key', [
    ({'dispersions': {'plant.inertia_scale': {'uniform': [0, 1]}}}, 'plant.inertia_scale'),
    ({'dispersions': {'plant.disturbance_model': {'uniform': [0, 1]}}},
     'plant.disturbance_model'),
    ({'dispersions': {'plant.initial_attitude_deg': {'uniform': [0, 120]}}},
     'plant.initial_attitude_deg'),
    ({'dispersions': {'plant.initial_attitude_deg': {'normal': {'mean': 80, 'std': 20}}}},
     'plant.initial_attitude_deg'),
    ({'dispersions': {'plant.initial_attitude_deg': {'uniform': [[0, 1], [1, 2]]}}},
     'plant.initial_attitude_deg'),
    ({'dispersions': {'plant.aero_lift_scale': {'gaussian': [0, 1]}}}, 'plant.aero_lift_scale'),
    ({'dispersions': {'controller_gains.no_such_gain': {'uniform': [0, 1]}}},
     'controller_gains.no_such_gain'),
    ({'runs': 0}, 'runs'),
    ({'criteria': {'settling_time_s': {}}}, 'criteria.settling_time_s'),
    ({'duration_s': -1}, 'duration_s'),
    # The default criterion judges after 8 s: a 4 s run cannot be judged by it.
    ({'duration_s': 4.0, 'criteria': None}, 'criteria.max_error_after_deg'),
    ({'criteria': {'max_error_after_deg': {'after_s': 2.0, 'limit': 1.0}}},
     'criteria.max_error_after_deg'),
    ({'dispersions': {'duration_s': {'uniform': [1.0, 3.0]}}}, 'criteria.max_error_after_deg'),
])
def test_bad_spec_names_the_key(tmp_path, changes, key):
    with pytest.raises(ConfigurationError) as error:
        campaign_spec.load_spec(write_spec(tmp_path, **changes))
    message = str(error.value)
    assert key in message and '\n' not in message


def test_bad_spec_exits_2_before_any_run(tmp_path):
    out = tmp_path / 'out'
    spec = write_spec(tmp_path, dispersions={'plant.no_such_key': {'uniform': [0, 1]}})
    result = campaign(spec, '--out', str(out))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and 'plant.no_such_key' in lines[0]
    assert not out.exists()


def test_sampling_depends_only_on_spec_seed_and_index(tmp_path):
    spec = campaign_spec.load_spec(write_spec(tmp_path))
    first = sample(spec)
    assert first == sample(campaign_spec.load_spec(write_spec(tmp_path)))
    assert sample(campaign_spec.load_spec(write_spec(tmp_path), runs=2)) == first[:2]
    assert sample(campaign_spec.load_spec(write_spec(tmp_path, seed=12))) != first
    more = dict(SHORT['dispersions'], **{'plant.disturbance_phase_deg': {'uniform': [0, 360]}})
    extended = sample(campaign_spec.load_spec(write_spec(tmp_path, dispersions=more)))
    assert [{k: v for k, v in run.items() if k in first[0]} for run in extended] == first
    limits = [run['plant.torque_limit_Nm'] for run in first]
    assert all(len(set(limit)) == 1 and 2.5e5 <= limit[0] <= 3.5e5 for limit in limits)


def test_latin_hypercube_fills_every_stratum(tmp_path):
    spec = campaign_spec.load_spec(write_spec(tmp_path, runs=10, sampling='latin_hypercube'))
    scales = [run['plant.inertia_error_scale'] for run in sample(spec)]
    strata = np.floor((np.array(scales) + 0.2) / 0.6 * 10).astype(int)
    assert sorted(strata) == list(range(10))


def test_choice_and_log_uniform(tmp_path):
    spec = campaign_spec.load_spec(write_spec(tmp_path, runs=20, dispersions={
        'controller': {'choice': ['cabftsmc', 'abftsmc']},
        'plant.disturbance_amplitude_Nm': {'log_uniform': [1e3, 1e5]}}))
    samples = sample(spec)
    assert {run['controller'] for run in samples} == {'cabftsmc', 'abftsmc'}
    assert all(1e3 <= run['plant.disturbance_amplitude_Nm'] <= 1e5 for run in samples)


def test_the_wilson_interval_is_scipys_and_holds_the_observed_rate():
    """Against scipy's binomtest (an independent implementation); the interval holds the
    observed rate even at 0 and 1, where rounding once left it outside (a campaign whose
    every run in a bin failed could not draw its pass-probability figure)."""
    from scipy.stats import binomtest

    from rlv_analysis.campaign_results import wilson_interval
    for total in range(1, 60):
        for passed in range(total + 1):
            low, high = wilson_interval(passed, total)
            truth = binomtest(passed, total).proportion_ci(0.95, method='wilson')
            assert low == pytest.approx(truth.low, abs=1e-12)
            assert high == pytest.approx(truth.high, abs=1e-12)
            assert 0.0 <= low <= passed / total <= high <= 1.0, (passed, total)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_the_edge_figure_draws_bins_that_all_pass_or_all_fail(tmp_path):
    from rlv_analysis.campaign_sensitivity import _pass_probability_figure, binned_pass_probability
    from rlv_analysis.report_figures import pyplot
    x = np.arange(30.0)
    bins = binned_pass_probability(x, x < 12)    # 0 of 6 in a bin: rounded outside before
    assert [b['passed'] for b in bins][0] == bins[0]['runs'] and bins[-1]['passed'] == 0
    _pass_probability_figure(pyplot(), {'x': bins}, str(tmp_path / 'edge.png'))
    assert (tmp_path / 'edge.png').stat().st_size > 0


def test_local_campaign_end_to_end_and_rerun_digest(tmp_path):
    """4 runs through the local cluster; the table reads in pyarrow and DuckDB; a run's
    scenario.yaml through sil reproduces its state digest bit for bit."""
    out = tmp_path / 'out'
    result = campaign(write_spec(tmp_path), '--out', str(out), '--workers', '2',
                      '--keep-recordings', 'failed')
    assert result.returncode == 0, result.stderr
    assert 'campaign: 4/4 done' in result.stdout
    import duckdb
    import pyarrow.parquet as pq
    table = pq.read_table(out / 'results.parquet').to_pydict()
    assert table['run'] == [0, 1, 2, 3]
    assert set(table['status']) == {'ok'} and all(table['recorded_equals_published'])
    for column in ('plant.inertia_error_scale', 'plant.initial_attitude_deg[2]',
                   'plant.torque_limit_Nm[0]', 'pass.max_error_after_deg', 'passed',
                   'settling_time_s.alpha', 'control_energy_N2m2s', 'state_digest', 'wall_s',
                   'worker', 'chattering_Nmps.roll', 'time_in_saturation_s.pitch'):
        assert column in table
    assert len(set(table['state_digest'])) == 4
    count, = duckdb.sql(f"select count(*) from '{out / 'results.parquet'}' "
                        f"where status = 'ok'").fetchall()[0]
    assert count == 4
    report = (out / 'campaign.md').read_text()
    assert 'Wilson interval' in report and 'runs per hour' in report
    assert (out / 'figures' / 'histograms.png').exists()
    for run in range(4):   # only failed runs keep their recording
        kept = (out / 'runs' / f'{run:04d}' / 'bag').is_dir()
        assert kept == (not table['passed'][run])
    rerun = tmp_path / 'rerun'
    result = subprocess.run([sys.executable, '-m', 'rlv_sil.sil_command', '--scenario',
                             str(out / 'runs' / '0001' / 'scenario.yaml'), '--out', str(rerun),
                             '--no-report'], capture_output=True, text=True, timeout=120,
                            stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stderr
    summary = json.loads((rerun / 'summary.json').read_text())
    assert summary['state_digest_sha256'] == table['state_digest'][1]


def test_interrupted_campaign_resumes(tmp_path):
    out = tmp_path / 'out'
    spec = write_spec(tmp_path, runs=3)
    process = subprocess.Popen([sys.executable, '-m', 'rlv_experiments.campaign', spec, '--out',
                                str(out), '--workers', '1'], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not (out / 'rows' / '0000.json').exists():
            assert time.monotonic() < deadline and process.poll() is None
            time.sleep(0.1)
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=240)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, stderr
    before = rows_of(out)
    assert 0 in before and len(before) < 3
    assert campaign(spec, '--out', str(out)).returncode == 2       # no silent overwrite
    result = campaign(spec, '--out', str(out), '--resume', '--workers', '1')
    assert result.returncode == 0, result.stderr
    assert f'({3 - len(before)} to do)' in result.stdout
    after = rows_of(out)
    assert sorted(after) == [0, 1, 2]
    assert after[0] == before[0]                                   # finished runs are skipped
    assert len(json.load(open(out / 'campaign.json'))['sessions']) == 2


def test_external_scheduler_two_workers_and_a_killed_worker(tmp_path):
    """dask scheduler + two dask worker processes on loopback; one worker is killed
    mid-run: its run is retried on the other, and every row appears exactly once."""
    dask = shutil.which('dask', path=os.path.dirname(sys.executable)) or shutil.which('dask')
    scheduler_file = tmp_path / 'scheduler.json'
    started = [subprocess.Popen([dask, 'scheduler', '--host', '127.0.0.1', '--port', '0',
                                 '--no-dashboard', '--scheduler-file', str(scheduler_file)],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists():
            assert time.monotonic() < deadline
            time.sleep(0.1)
        time.sleep(0.2)
        address = json.loads(scheduler_file.read_text())['address']
        for _ in range(2):
            started.append(subprocess.Popen(
                [dask, 'worker', address, '--nthreads', '1', '--no-nanny', '--no-dashboard',
                 '--host', '127.0.0.1'], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        out = tmp_path / 'out'
        spec = write_spec(tmp_path, runs=3, duration_s=3.0)
        process = subprocess.Popen([sys.executable, '-m', 'rlv_experiments.campaign', spec,
                                    '--out', str(out), '--scheduler', address],
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                   stdin=subprocess.DEVNULL)
        status = out / 'runs' / '0000' / 'status' / 'plant.json'
        deadline = time.monotonic() + 120
        while not status.exists() or json.loads(status.read_text() or '{}').get(
                'sim_time_s', 0) < 0.5:
            assert time.monotonic() < deadline and process.poll() is None
            time.sleep(0.05)
        started[1].kill()                          # a worker dies with a graph running
        stdout, stderr = process.communicate(timeout=300)
        assert process.returncode == 0, stderr
        rows = rows_of(out)
        assert sorted(rows) == [0, 1, 2]
        assert {row['status'] for row in rows.values()} == {'ok'}
        assert len({row['worker'] for row in rows.values()}) >= 1
        assert 'campaign: 3/3 done' in stdout
    finally:
        for child in reversed(started):
            if child.poll() is None:
                child.terminate()
                try:
                    child.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    child.kill()


class InlineClient:
    """The two calls Campaign.run makes of a Dask client, run inline (no cluster)."""

    class Done:
        def __init__(self, value):
            self.value, self.status = value, 'finished'

        def done(self):
            return True

        def result(self):
            return self.value

    def __init__(self):
        self.keys = []

    def submit(self, function, task, key, pure):
        self.keys.append(key)
        return self.Done(function(task))

    def nthreads(self):
        return {'inline': 1}


def test_an_infrastructure_failure_runs_again_and_is_kept_apart(tmp_path, monkeypatch):
    from rlv_experiments import campaign_outputs, campaign_run
    calls = []

    def fake_run_task(task):
        index = int(os.path.basename(task['run_dir']))
        calls.append(index)
        if index == 1 and calls.count(1) == 1:       # the bench fails run 1 once
            return {'status': 'infrastructure', 'failure': 'recorder exited with exit code 1',
                    'worker': 'w'}
        if index == 2:                               # the bench always fails run 2
            return {'status': 'infrastructure', 'failure': 'start-up timed out', 'worker': 'w'}
        return {'status': 'aborted' if index == 3 else 'ok', 'passed': index == 0,
                'failure': 'plant state invalid' if index == 3 else None, 'worker': 'w'}
    monkeypatch.setattr(campaign_run, 'run_task', fake_run_task)
    spec = campaign_spec.load_spec(write_spec(tmp_path), None)
    out = str(tmp_path / 'out')
    runs = campaign_run.Campaign(spec, out, 'all', campaign_outputs.prepare(spec, out, False))
    client = InlineClient()
    assert runs.run(client, campaign_outputs.Progress(spec.runs, stream=open(os.devnull, 'w'))) \
        is False
    assert sorted(calls) == [0, 1, 1, 2, 2, 3]      # one more attempt each, no more
    assert len(set(client.keys)) == len(client.keys)
    rows = rows_of(out)
    assert [rows[i]['status'] for i in range(4)] == ['ok', 'ok', 'infrastructure', 'aborted']
    assert [rows[i]['attempts'] for i in range(4)] == [1, 2, 2, 1]
    assert runs.counts() == (3, 1, 2)               # run 2 has no result; run 3 is a failure


def test_run_task_keeps_a_bench_failure_out_of_the_results(tmp_path, monkeypatch):
    from rlv_experiments.campaign_run import Campaign
    from rlv_experiments.campaign_tasks import run_task

    from rlv_common.exit_codes import EXIT_FAILED
    from rlv_sil import engines, outcome

    def fake_fly_scenario(scenario, run_dir, **kwargs):
        return outcome.RunOutcome(EXIT_FAILED, 'recorder exited with exit code 1: '
                                  'messages lost', run_dir, 1.0, {'metrics': {}},
                                  outcome.FAILURE_INFRASTRUCTURE)
    monkeypatch.setattr(engines, 'fly_scenario', fake_fly_scenario)
    scenario_yaml = Campaign(
        campaign_spec.load_spec(write_spec(tmp_path), None), str(tmp_path / 'c'), 'all',
        {}).scenario_yaml(0)
    fields = run_task({'run_dir': str(tmp_path / 'run'), 'criteria': {},
                       'scenario_yaml': scenario_yaml,
                       'keep_recordings': 'all', 'stop_event': 'unused'})
    assert fields['status'] == 'infrastructure' and 'passed' not in fields
    assert fields['failure'].startswith('recorder exited')


def test_a_direct_campaign_equals_the_graph_on_the_runs_both_flew(tmp_path):
    """Two-tier: a direct campaign, its failed runs and the closest to failing confirmed
    through the graph; the digests agree and the report shows both."""
    out = tmp_path / 'direct'
    # A tight limit: some runs fail, the rest are ranked by their margin.
    spec = write_spec(tmp_path, runs=8, criteria={'max_error_after_deg': {
        'after_s': 1.5, 'limit': 6.5}})
    result = campaign(spec, '--out', str(out), '--engine', 'direct', '--confirm', '1',
                      '--workers', '2', timeout=600)
    assert result.returncode == 0, result.stderr
    rows = rows_of(out)
    assert sorted(rows) == list(range(8))
    assert {row['engine'] for row in rows.values()} == {'direct'}
    failed = [i for i, row in rows.items() if not row['passed']]
    passed = sorted((row['margin.max_error_after_deg'], i) for i, row in rows.items()
                    if row['passed'])
    assert failed and passed
    for i in failed:        # a failed criterion carries its value and its limit
        assert rows[i]['value.max_error_after_deg'] >= rows[i]['limit.max_error_after_deg'] == 6.5
    confirmed = sorted(i for i, row in rows.items() if 'confirm.state_digest' in row)
    assert confirmed == sorted(failed + [passed[0][1]])
    for i in confirmed:
        assert rows[i]['confirm.digest_equal'], rows[i]
        assert rows[i]['confirm.state_digest'] == rows[i]['state_digest']
        assert rows[i]['confirm.passed'] == rows[i]['passed']
    # MCAPs only where kept (direct default: failed runs), and every confirmation's.
    for i, row in rows.items():
        has_bag = os.path.isdir(out / 'runs' / f'{i:04d}' / 'bag')
        assert has_bag == (not row['passed']), i
    report = (out / 'campaign.md').read_text()
    assert 'Confirmed through the graph' in report and 'engine direct' in report
    assert f'{len(confirmed)} of {len(confirmed)} state digests equal' in report
    value = rows[failed[0]]['value.max_error_after_deg']
    assert f'max_error_after_deg {value:.4g} / 6.5' in report


@pytest.mark.unit
@pytest.mark.parametrize('args, needle', [
    (['--scheduler', 'tcp://10.1.2.3:8786'], 'plain tcp://'),
    (['--scheduler', '192.168.0.5:8786'], 'plain tcp://'),
    (['--scheduler', 'tcp://cluster.example.org:8786'], 'plain tcp://'),
    (['--scheduler', 'tls://10.1.2.3:8786'], 'needs --tls-ca, --tls-cert and --tls-key'),
    (['--scheduler', 'tls://10.1.2.3:8786', '--tls-ca', 'ca.pem', '--tls-cert', 'c.pem',
      '--tls-key', 'k.pem'], 'TLS file not found'),
    (['--scheduler', 'tcp://127.0.0.1:8786', '--tls-ca', 'ca.pem'], 'need a tls://'),
    (['--tls-ca', 'ca.pem'], 'go with --scheduler'),
    (['--scheduler', 'ucx://10.1.2.3:8786'], 'use tls://'),
    (['--confirm', '3'], '--engine direct'),
])
def test_an_open_cluster_is_refused_before_any_connection(tmp_path, args, needle):
    started = time.monotonic()
    result = campaign(write_spec(tmp_path), '--out', str(tmp_path / 'out'), *args,
                      cwd=str(tmp_path))
    assert result.returncode == 2
    assert needle in result.stderr
    assert not (tmp_path / 'out').exists()
    assert time.monotonic() - started < 20       # no connection was tried


@pytest.mark.unit
def test_tcp_on_loopback_or_with_insecure_is_allowed():
    from argparse import Namespace

    from rlv_experiments.campaign_cluster import scheduler_problem
    base = dict(tls_ca=None, tls_cert=None, tls_key=None, insecure=False)
    for address in ('tcp://127.0.0.1:8786', '127.0.0.1:8786', 'tcp://localhost:1',
                    'tcp://[::1]:8786'):
        assert scheduler_problem(Namespace(scheduler=address, **base)) is None, address
    assert scheduler_problem(Namespace(scheduler='tcp://10.0.0.1:1',
                                       **{**base, 'insecure': True})) is None


def make_tls_files(directory) -> dict[str, str]:
    """A self-signed CA and one certificate for 127.0.0.1 signed by it (openssl)."""
    openssl = shutil.which('openssl')
    if openssl is None:
        pytest.skip('openssl is not installed: no certificates to test TLS with')
    files = {name: str(directory / f'{name}.pem') for name in ('ca', 'ca_key', 'cert', 'key')}
    run = lambda *args: subprocess.run([openssl, *args], check=True, capture_output=True)  # noqa: E731
    run('req', '-x509', '-newkey', 'rsa:2048', '-nodes', '-days', '2', '-subj', '/CN=rlv-ca',
        '-keyout', files['ca_key'], '-out', files['ca'])
    request = str(directory / 'request.csr')
    run('req', '-newkey', 'rsa:2048', '-nodes', '-subj', '/CN=127.0.0.1', '-keyout',
        files['key'], '-out', request)
    extensions = directory / 'san.cnf'
    extensions.write_text('subjectAltName=IP:127.0.0.1\n')
    run('x509', '-req', '-in', request, '-CA', files['ca'], '-CAkey', files['ca_key'],
        '-CAcreateserial', '-days', '2', '-extfile', str(extensions), '-out', files['cert'])
    return files


def test_a_tls_campaign_on_loopback_completes(tmp_path):
    """dask scheduler --protocol tls and a TLS worker as their own processes, the campaign
    a TLS client of them with a self-signed CA; a client without certificates is refused."""
    tls = make_tls_files(tmp_path)
    tls_args = ['--tls-ca-file', tls['ca'], '--tls-cert', tls['cert'], '--tls-key', tls['key']]
    dask = shutil.which('dask', path=os.path.dirname(sys.executable)) or shutil.which('dask')
    scheduler_file = tmp_path / 'scheduler.json'
    started = [subprocess.Popen([dask, 'scheduler', '--protocol', 'tls', '--host', '127.0.0.1',
                                 '--port', '0', '--no-dashboard', '--scheduler-file',
                                 str(scheduler_file), *tls_args],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists():
            assert time.monotonic() < deadline
            time.sleep(0.1)
        time.sleep(0.2)
        address = json.loads(scheduler_file.read_text())['address']
        assert address.startswith('tls://127.0.0.1:')
        started.append(subprocess.Popen(
            [dask, 'worker', address, '--nthreads', '1', '--no-nanny', '--no-dashboard',
             '--host', '127.0.0.1', *tls_args],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        out = tmp_path / 'out'
        result = campaign(write_spec(tmp_path, runs=3), '--out', str(out), '--scheduler',
                          address, '--engine', 'direct', '--tls-ca', tls['ca'], '--tls-cert',
                          tls['cert'], '--tls-key', tls['key'], timeout=300)
        assert result.returncode == 0, result.stderr
        assert sorted(rows_of(out)) == [0, 1, 2]
        assert 'campaign: 3/3 done' in result.stdout
        plain = campaign(write_spec(tmp_path, runs=1), '--out', str(tmp_path / 'plain'),
                         '--scheduler', address.replace('tls://', 'tcp://'), timeout=120)
        assert plain.returncode != 0
        assert not (tmp_path / 'plain' / 'rows' / '0000.json').exists()
    finally:
        for child in reversed(started):
            if child.poll() is None:
                child.terminate()
                try:
                    child.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    child.kill()


@pytest.mark.unit
def test_what_flew_is_read_back_and_a_lost_dispersion_is_named(tmp_path):
    """The nodes report the values they were built with; a sample that did not reach the
    run (here: the scenario given to the run lost it) is an infrastructure failure naming
    the key, and a row holds what flew."""
    from rlv_experiments.campaign_run import Campaign
    from rlv_experiments.campaign_tasks import run_task
    spec = campaign_spec.load_spec(write_spec(tmp_path, duration_s=1.6, criteria={
        'max_error_after_deg': {'after_s': 1.0, 'limit': 30.0}}), None)
    runs = Campaign(spec, str(tmp_path / 'c'), 'failed', {}, 'direct')
    task = {'run_dir': str(tmp_path / 'run'), 'criteria': spec.criteria,
            'scenario_yaml': runs.scenario_yaml(0), 'sample': runs.samples[0],
            'keep_recordings': 'failed', 'stop_event': 'unused', 'engine': 'direct'}
    fields = run_task(task)
    assert fields['status'] == 'ok', fields
    flown = fields['effective']
    assert flown['plant.inertia_error_scale'] == runs.samples[0]['plant.inertia_error_scale']
    assert flown['plant.torque_limit_Nm'] == [runs.samples[0]['plant.torque_limit_Nm'][0]] * 3
    lost = dict(task, run_dir=str(tmp_path / 'lost'),
                sample={**runs.samples[0], 'plant.inertia_error_scale': 0.123})
    fields = run_task(lost)
    assert fields['status'] == 'infrastructure'
    assert fields['failure'].startswith('dispersion plant.inertia_error_scale did not reach '
                                        'the run: sampled 0.123')
