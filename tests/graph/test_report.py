"""scripts/report.sh and scripts/compare.sh on real recorded runs; the reproduction through an
injected runner; the Foxglove layout."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess

import numpy as np
import pytest
import yaml
from helpers import REPO_ROOT

from rlv_common.reference_vehicle import TORQUE_LIMIT_NM

# One worker for the module, whose runs are session-scoped fixtures: each is flown once
# (a module fixture would be flown again whenever another module's test ran between).
pytestmark = pytest.mark.xdist_group('report')

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')
REPORT = os.path.join(REPO_ROOT, 'scripts', 'report.sh')
COMPARE = os.path.join(REPO_ROOT, 'scripts', 'compare.sh')
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'
FIGURES = ('attitude.png', 'body_rates.png', 'torque.png', 'tracking_error.png',
           'disturbance.png', 'controller.png')


def run_script(script, *args, timeout=240, cwd=None):
    env = dict(os.environ)
    return subprocess.run([script, *args], capture_output=True, text=True, timeout=timeout,
                          env=env, cwd=cwd, stdin=subprocess.DEVNULL)


def record(directory, *args):
    """A short real run (the direct engine: the graph's recording, docs/design.md §11); its
    summary as the runner wrote it."""
    result = run_script(SIL, '--duration', '3', '--controller', 'abftsmc', '--engine',
                        'direct', *args, '--out', str(directory))
    assert (directory / 'bag' / 'bag_0.mcap').exists(), result.stdout + result.stderr
    assert (directory / 'summary.json').exists(), result.stdout + result.stderr
    return json.loads((directory / 'summary.json').read_text())


@pytest.fixture(scope='session')
def reported_run(tmp_path_factory):
    """An unlimited ABFTSMC run, then scripts/report.sh on it."""
    run_dir = tmp_path_factory.mktemp('report') / 'run'
    runner_summary = record(run_dir, '--torque-limit', 'none')
    assert runner_summary['result'] == 'ok', runner_summary['result']
    result = run_script(REPORT, str(run_dir))
    return run_dir, runner_summary, result


@pytest.fixture(scope='session')
def limited_run(tmp_path_factory):
    """ABFTSMC with the torque limit clipped at the plant (may abort: still a recording)."""
    run_dir = tmp_path_factory.mktemp('report_limited') / 'run'
    runner_summary = record(run_dir, '--torque-limit', f'{TORQUE_LIMIT_NM:g}')
    result = run_script(REPORT, str(run_dir))
    return run_dir, runner_summary, result


def plant_limit(run_dir):
    """The upper torque limit from params/plant.yaml, read here independently of report.py."""
    plant = yaml.safe_load((run_dir / 'params' / 'plant.yaml').read_text())['plant'][
        'ros__parameters']
    if plant['torque_limit_mode'] == 'none':
        return None
    return np.array([float(v) for v in plant['torque_limit_Nm']])


def roundtrip(value):
    return json.loads(json.dumps(value, allow_nan=True))


def assert_png(path, min_bytes=10_000):
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC, f'{path} is not a PNG'
    assert len(data) > min_bytes, f'{path} is only {len(data)} bytes'
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.image
    image = matplotlib.image.imread(str(path))
    assert image.shape[0] > 200 and image.shape[1] > 400
    assert float(np.std(image[..., :3])) > 0.01, f'{path} is a blank image'


def one_line_error(result):
    assert result.returncode != 0
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert 'Traceback' not in result.stderr + result.stdout
    return lines[0]


def test_report_writes_markdown_and_figures(reported_run):
    run_dir, _, result = reported_run
    assert result.returncode == 0, result.stdout + result.stderr
    assert 'report.md' in result.stdout
    assert (run_dir / 'report.md').stat().st_size > 0
    for name in FIGURES:
        assert_png(run_dir / 'figures' / name)
    # Every figure the report links exists.
    links = re.findall(r'!\[[^\]]*\]\(([^)]+)\)', (run_dir / 'report.md').read_text())
    assert sorted(os.path.basename(link) for link in links) == sorted(FIGURES)
    for link in links:
        assert (run_dir / link).is_file(), link


def test_summary_metrics_are_compute_metrics_and_runner_keys_are_kept(reported_run):
    from rlv_analysis.metrics import compute_metrics
    from rlv_analysis.run_data import load_series
    run_dir, runner_summary, result = reported_run
    assert result.returncode == 0, result.stderr
    summary = json.loads((run_dir / 'summary.json').read_text())
    series, _ = load_series(str(run_dir))
    expected = roundtrip(compute_metrics(series, plant_limit(run_dir)))
    assert summary['metrics'] == expected
    assert summary['metrics']['samples'] == series.time_s.size
    for key in ('timing', 'plant_counters', 'result', 'scenario', 'controller', 'mcap'):
        assert summary[key] == runner_summary[key], key
    assert summary['report']['figures'] == [f'figures/{name}' for name in FIGURES]


def test_report_states_settling_times_and_verdict(reported_run):
    run_dir, _, _ = reported_run
    text = (run_dir / 'report.md').read_text()
    metrics = json.loads((run_dir / 'summary.json').read_text())['metrics']
    for name, channel in metrics['channels'].items():
        settle = channel['settling_time_s']
        expected = 'not settled' if settle is None else f'{settle:.2f}'
        rows = [line for line in text.splitlines() if line.startswith(f'| {name} (')]
        assert len(rows) == 1, name
        cells = [cell.strip() for cell in rows[0].strip('|').split('|')]
        assert cells[1] == expected, (name, rows[0])
        assert f'{channel["max_abs_error_deg"]:.3f}' in rows[0]
    verdict = 'PASS' if metrics['tracking']['ok_everywhere'] else 'FAIL'
    assert re.search(rf'after {metrics["tracking"]["from_s"]:g} s: \*\*{verdict}\*\*', text)
    assert 'abftsmc' in text and 'torque limit: none' in text
    for axis in ('roll', 'pitch', 'yaw'):
        assert f'| {axis} (' in text


def test_report_of_limited_run_carries_the_limit(limited_run):
    run_dir, runner_summary, result = limited_run
    assert result.returncode == 0, result.stdout + result.stderr
    summary = json.loads((run_dir / 'summary.json').read_text())
    limit = plant_limit(run_dir)
    assert limit is not None
    assert summary['metrics']['torque_limit_Nm'] == [float(v) for v in limit]
    # The runner's metrics and the report's come from the same definition.
    assert summary['metrics'] == runner_summary['metrics']
    text = (run_dir / 'report.md').read_text()
    assert f'torque limit: {limit[0]:g} N m' in text
    assert_png(run_dir / 'figures' / 'torque.png')


def test_truncated_mcap_gives_one_line_error(reported_run, tmp_path):
    run_dir, _, _ = reported_run
    broken = tmp_path / 'broken'
    broken.mkdir()
    shutil.copytree(run_dir / 'params', broken / 'params')
    data = (run_dir / 'bag' / 'bag_0.mcap').read_bytes()
    (broken / 'bag').mkdir()
    (broken / 'bag' / 'bag_0.mcap').write_bytes(data[:len(data) // 2])
    line = one_line_error(run_script(REPORT, str(broken)))
    assert line.startswith('report: error:') and 'bag_0.mcap' in line
    assert not (broken / 'report.md').exists()
    assert not (broken / 'summary.json').exists()


def test_missing_run_dir_gives_one_line_error(tmp_path):
    line = one_line_error(run_script(REPORT, str(tmp_path / 'nope')))
    assert line.startswith('report: error:') and 'nope' in line


def test_compare_two_runs_writes_table_with_both_labels(reported_run, limited_run, tmp_path):
    from rlv_analysis.compare import run_labels
    from rlv_analysis.run_record import load_run
    run_a, run_b = reported_run[0], limited_run[0]
    out = tmp_path / 'cmp'
    result = run_script(COMPARE, str(run_a), str(run_b), '--out', str(out))
    assert result.returncode == 0, result.stdout + result.stderr
    labels = run_labels([load_run(str(run_a)), load_run(str(run_b))])
    assert len(set(labels)) == 2 and all('ABFTSMC' in label for label in labels)
    text = (out / 'compare.md').read_text()
    header = next(line for line in text.splitlines() if line.startswith('| metric |'))
    assert [cell.strip() for cell in header.strip('|').split('|')][1:] == labels
    assert header in result.stdout
    # One value per run in each row, and the settling row matches each run's metrics.
    settle_row = next(line for line in text.splitlines()
                      if line.startswith('| settling time alpha'))
    cells = [cell.strip() for cell in settle_row.strip('|').split('|')][1:]
    for cell, run in zip(cells, (run_a, run_b)):
        value = json.loads((run / 'summary.json').read_text())['metrics']['channels'][
            'alpha']['settling_time_s']
        assert cell == ('not settled' if value is None else f'{value:.2f}')
    assert_png(out / 'compare.png')


def test_compare_rejects_an_unreadable_run(reported_run, tmp_path):
    line = one_line_error(run_script(COMPARE, str(reported_run[0]), str(tmp_path / 'missing'),
                                     '--out', str(tmp_path / 'cmp')))
    assert line.startswith('compare: error:')


# ----------------------------------------------------------------- reproduction, injected runner

class FakeOutcome:
    def __init__(self, exit_code, failure, run_dir):
        self.exit_code, self.failure, self.wall_s, self.run_dir = exit_code, failure, 0.5, run_dir


@pytest.fixture
def case2_run(reference_run):
    """A real Case 2 recording long enough for the steady-state measures (t >= 4 s)."""
    return reference_run


def fake_runner(source, calls, fail_first=(), invalid=()):
    """run_scenario that copies ``source``; the first call of a base in ``fail_first``
    fails outside the control loop, a base in ``invalid`` stops on plant validity."""
    def run_scenario(base, run_dir, *, duration_s, plant, controller_gains,
                     law_torque_limit_Nm, log_path, preset, engine):
        calls.append({'base': base, 'run_dir': run_dir, 'duration_s': duration_s,
                      'plant': plant, 'controller_gains': controller_gains,
                      'law_torque_limit_Nm': law_torque_limit_Nm, 'preset': preset,
                      'engine': engine})
        with open(log_path, 'w', encoding='utf-8') as log:
            log.write(f'fake run of {base}\n')
        if base in fail_first and sum(c['run_dir'] == run_dir for c in calls) == 1:
            os.makedirs(run_dir)
            return FakeOutcome(1, 'peer lost: controller', run_dir)
        shutil.copytree(source, run_dir)
        if base in invalid:
            return FakeOutcome(1, 'plant state invalid: |beta| >= 80 deg', run_dir)
        return FakeOutcome(0, None, run_dir)
    return run_scenario


def test_reproduction_through_an_injected_runner(case2_run, tmp_path):
    from rlv_experiments import reproduction

    from rlv_analysis.reproduction.plan import limit_text
    out, work, calls = tmp_path / 'out', tmp_path / 'work', []
    runner = fake_runner(case2_run, calls, fail_first=('case1_bosmc',), invalid=('case1c',))
    assert reproduction.main(['--quick', '--out', str(out), '--work-dir', str(work)],
                             run_scenario=runner) == 0
    bases = [c['base'] for c in calls if c['preset'] == 'bench']
    assert bases.count('case1_bosmc') == 2 and bases.count('case1c') == 1
    paper = sorted(c['base'] for c in calls if c['preset'] == 'paper')
    assert paper == ['case1', 'case1c', 'case2', 'case2_long']     # BOSMC has no additions
    assert (work / 'case1_bosmc.failed-1').is_dir()
    mismatch = [c for c in calls if c['law_torque_limit_Nm'] is not None]
    assert len(mismatch) == 1 and mismatch[0]['law_torque_limit_Nm'] == TORQUE_LIMIT_NM
    assert mismatch[0]['plant']['torque_limit_Nm'] != [TORQUE_LIMIT_NM] * 3
    assert all(c['duration_s'] > 0 for c in calls)
    assert {c['engine'] for c in calls} == {'graph'}, 'the graph unless told'
    text = (out / 'README.md').read_text(encoding='utf-8')
    assert 'reproduced through the ROS 2 SIL graph' in text
    plant_limit = limit_text(mismatch[0]['plant']['torque_limit_Nm'][0])
    assert (f'| **mismatch:** plant applies {plant_limit}, law designs for '
            f'{limit_text(TORQUE_LIMIT_NM)} |') in text
    assert 'recorded twice' in text and '## Claims' in text
    for name in re.findall(r'\]\(figures/([^)]+)\)', text):
        assert_png(out / 'figures' / name, min_bytes=1000)
    results = json.loads((out / 'results.json').read_text(encoding='utf-8'))
    assert results['runs']['case1c']['failure'].startswith('plant state invalid')
    assert {c['preset'] for c in results['claims']} == {'paper', 'bench'}
    assert results['runs']['paper_case2']['request']['preset'] == 'paper'
    rows = results['sensitivity']['limit']
    assert sorted(r['law_torque_limit_Nm'] is not None for r in rows) == [False, False, True]
    # --reuse: every run is read back, none is run again.
    calls.clear()
    assert reproduction.main(['--quick', '--reuse', '--out', str(out), '--work-dir',
                              str(work)], run_scenario=runner) == 0
    assert calls == []


def test_figures_on_forked_workers_equal_one_by_one_and_print_nothing(reported_run, tmp_path,
                                                                      capfd):
    """Lever 6: the same files from 2 workers as from 1, and no traceback from a worker
    that inherited a raising SIGTERM handler (sil.sh installs one) when the pool ends."""
    import signal

    from rlv_analysis.report_figures import write_figures
    from rlv_analysis.run_record import load_run

    def raising(signum, _frame):
        raise KeyboardInterrupt(f'signal {signum}')
    run = load_run(str(reported_run[0]))
    previous = signal.signal(signal.SIGTERM, raising)
    try:
        parallel = write_figures(run, str(tmp_path / 'parallel'), workers=2)
    finally:
        signal.signal(signal.SIGTERM, previous)
    serial = write_figures(run, str(tmp_path / 'serial'), workers=1)
    assert parallel == serial and len(serial) == 6
    for name, _ in serial:
        assert_png(tmp_path / 'parallel' / name)
    assert 'Traceback' not in capfd.readouterr().err
