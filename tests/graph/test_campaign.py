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

import pytest
from campaign_specs import campaign, rows_of, write_spec
from helpers import interruptible, plant_sim_time_s, still_running, wait_for


def test_bad_spec_exits_2_before_any_run(tmp_path):
    out = tmp_path / 'out'
    spec = write_spec(tmp_path, dispersions={'plant.no_such_key': {'uniform': [0, 1]}})
    result = campaign(spec, '--out', str(out))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and 'plant.no_such_key' in lines[0]
    assert not out.exists()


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


def stop_all(processes) -> None:
    """SIGTERM, then SIGKILL after 10 s, to the processes this test started (last first)."""
    for child in reversed(processes):
        if child.poll() is None:
            child.terminate()
            try:
                child.wait(timeout=10)
            except subprocess.TimeoutExpired:
                child.kill()


def scheduler_address(path) -> str | None:
    """The address a scheduler wrote to its file, once the file is whole."""
    try:
        return json.loads(path.read_text())['address']
    except (OSError, ValueError, KeyError):
        return None


def test_interrupted_campaign_resumes(tmp_path):
    out = tmp_path / 'out'
    spec = write_spec(tmp_path, runs=3)
    process = subprocess.Popen([sys.executable, '-m', 'rlv_experiments.campaign', spec, '--out',
                                str(out), '--workers', '1'], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL,
                               preexec_fn=interruptible)
    try:
        wait_for(lambda: still_running(process, 'the campaign') or (
            out / 'rows' / '0000.json').exists(), 120, 'the first row')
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
        address = wait_for(lambda: scheduler_address(scheduler_file), 60,
                           'the scheduler file')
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
        wait_for(lambda: still_running(process, 'the campaign') or plant_sim_time_s(
            status.parent) >= 0.5, 120, 'run 0 to fly 0.5 s')
        started[1].kill()                          # a worker dies with a graph running
        stdout, stderr = process.communicate(timeout=300)
        assert process.returncode == 0, stderr
        rows = rows_of(out)
        assert sorted(rows) == [0, 1, 2]
        assert {row['status'] for row in rows.values()} == {'ok'}
        assert len({row['worker'] for row in rows.values()}) >= 1
        assert 'campaign: 3/3 done' in stdout
    finally:
        stop_all(started)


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
        address = wait_for(lambda: scheduler_address(scheduler_file), 60,
                           'the scheduler file')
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
        stop_all(started)


