"""``scripts/baselines.sh``: CABFTSMC against industry baselines, and its own ablations.

Every registered law and every ablation of a law (``rlv_controller.laws.law_names``,
``ablation_variants``) flies Case 1, Case 2 and the long-reversal profile, ideal and under
each non-ideality of ``CONDITIONS``, in the direct engine (the graph's digests, docs/design.md
§11); then a paired campaign per industry baseline against CABFTSMC on the envelope spec
(``scripts/campaign.sh --engine direct``, then ``--compare``: its exit code is the verdict).
Writes docs/baselines/results.json, docs/baselines/figures/ and docs/baselines.md
(``baselines_report``).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import datetime
import json
import multiprocessing
import os
import shutil
import subprocess
import sys
import tempfile

import yaml

from rlv_analysis.campaign_results import metric_columns
from rlv_analysis.metrics import (
    CHANNELS,
    OSCILLATION_AFTER_SETTLING_S,
    steady_oscillation,
    steady_windows,
)
from rlv_controller.laws import ablation_variants, law_class, law_names
from rlv_sil import engines
from rlv_sil import scenario as scenarios

# profile key -> (shipped scenario, what it is)
PROFILES = {'case1': ('case1', 'Case 1: no torque limit'),
            'case2': ('case2', 'Case 2: |u_i| <= 3e5 N m'),
            'long': ('case2_long', 'Case 2 on the long profile (60 s, three bank reversals)')}
NOMINAL_NOISE = {'attitude_noise_std_deg': 0.05, 'body_rate_noise_std_degps': 0.2}
NOISE_SEEDS = (0, 1, 2, 3, 4)
# condition key -> plant overrides over the profile's scenario (docs/robustness.md's axes)
CONDITIONS = {
    'ideal': {},
    'delay_1': {'measurement_delay_steps': 1},
    'delay_2': {'measurement_delay_steps': 2},
    'delay_3': {'measurement_delay_steps': 3},
    'actuator_2hz': {'actuator_bandwidth_hz': 2.0},
    'effectiveness_0.7': {'actuator_effectiveness': [0.7, 0.7, 0.7],
                          'actuator_effectiveness_time_s': 0.0},
    **{f'noise_seed_{seed}': {**NOMINAL_NOISE, 'sensor_seed': seed} for seed in NOISE_SEEDS},
    'inertia_-20%': {'inertia_error_scale': -0.2},
    'inertia_+40%': {'inertia_error_scale': 0.4},
    'random_disturbance': {'disturbance_model': 'band_limited_random',
                           'disturbance_random_std_Nm': 3.0e4,
                           'disturbance_random_bandwidth_hz': 1.0,
                           'disturbance_random_seed': 0},
    'step_disturbance': {'disturbance_model': 'step',
                         'disturbance_constant_Nm': [5.0e4, 5.0e4, 5.0e4],
                         'disturbance_step_time_s': 8.0},
}
REFERENCE = 'cabftsmc'
# The steady torque oscillation is measured after this time for every law (CABFTSMC settles
# Case 2 by 2.8 s; the first manoeuvre starts at 10 s).
OSCILLATION_FROM_S = 5.0


def variants() -> list[dict]:
    """Every law as shipped, then every ablation: label, controller, ablate."""
    return ([{'label': name, 'controller': name, 'ablate': ''} for name in law_names()]
            + [{'label': f'{law}-{ablation}', 'controller': law, 'ablate': ablation}
               for law, ablation in ablation_variants()])


def baselines() -> list[str]:
    """The registered laws that are not the paper's (the industry baselines)."""
    return [name for name in law_names() if not law_class(name).OF_THE_PAPER]


def request_scenario(request: dict) -> scenarios.Scenario:
    """The scenario of one run of the matrix (also the freshness test's)."""
    return scenarios.apply_overrides(scenarios.load_scenario(request['base']),
                                     controller=request['controller'],
                                     ablate=request['ablate'], plant=request['plant'])


def fly(request: dict) -> dict:
    """One run in memory: its request, metric columns, the report's metrics and digest."""
    with tempfile.TemporaryDirectory(prefix='rlv_baselines_') as work:
        outcome = engines.fly_scenario(request_scenario(request), os.path.join(work, 'run'),
                                       engine=engines.DIRECT, report=False, record=False)
    summary = outcome.summary or {}
    metrics = summary.get('metrics') or {}
    row = {'request': request, 'failure': outcome.failure,
           'state_digest_sha256': summary.get('state_digest_sha256')}
    if metrics:
        columns = metric_columns(metrics)
        quiet = [columns[f'max_abs_error_after_8s_outside_maneuvers_deg.{name}']
                 for name in CHANNELS]
        row.update({
            'tracks': bool(outcome.failure is None and metrics['tracking']['ok_everywhere']),
            'max_error_after_8s_deg': columns['max_error_after_8s_deg'],
            'settling_s': columns['max_settling_time_s'],
            'steady_error_deg': None if None in quiet else max(quiet),
            'peak_command_Nm': max(axis['peak_command_Nm'] for axis in metrics['torque'].values()),
            'saturation_s': columns['max_time_in_saturation_s'],
            'steady_oscillation_Nm': quiet_oscillation(outcome.series),
            'chattering_Nmps': columns['max_chattering_Nmps']})
    else:
        row['tracks'] = False
    return row


def quiet_oscillation(series) -> float | None:
    """The report's steady torque oscillation (peak to peak above 1 Hz, largest axis) in the
    quiet stretches after OSCILLATION_FROM_S for every law: the report starts them 1 s after
    settling, which a law that settles late (or never) would not have."""
    if series is None:
        return None
    windows = steady_windows(series.time_s, series.command_rad,
                             OSCILLATION_FROM_S - OSCILLATION_AFTER_SETTLING_S)
    peaks = steady_oscillation(series.time_s, series.torque_command_Nm, windows)['pp_Nm']
    return None if None in peaks else max(peaks)


def matrix_requests() -> list[dict]:
    return [{'variant': variant['label'], 'profile': profile, 'condition': condition,
             'base': PROFILES[profile][0], 'controller': variant['controller'],
             'ablate': variant['ablate'], 'plant': plant}
            for profile in PROFILES for variant in variants()
            for condition, plant in CONDITIONS.items()]


def fly_matrix(workers: int, log) -> list[dict]:
    from rlv_sil.engines.direct import load_kernels
    load_kernels()              # once, before the workers fork: they start ready
    requests = matrix_requests()
    rows = []
    context = multiprocessing.get_context('fork')
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
        for index, row in enumerate(pool.map(fly, requests, chunksize=4)):
            rows.append(row)
            if (index + 1) % 20 == 0 or index + 1 == len(requests):
                log(f'baselines: {index + 1}/{len(requests)} runs')
    return rows


# ------------------------------------------------------------------ paired campaigns
def campaign_spec_for(law: str, envelope_path: str) -> dict:
    """The envelope spec with the law as its controller (its dispersions unchanged, so the
    campaigns pair run by run)."""
    with open(envelope_path, encoding='utf-8') as handle:
        spec = yaml.safe_load(handle)
    return {**spec, 'name': f'envelope-{law}', 'controller': law}


def run_campaigns(root: str, work_dir: str, runs: int, workers: int, log) -> dict:
    """A direct campaign per law of CABFTSMC and the baselines (resumed where one is done in
    ``work_dir``), then ``campaign.sh --compare`` of each baseline against CABFTSMC."""
    script = os.path.join(root, 'scripts', 'campaign.sh')
    envelope = os.path.join(root, 'campaigns', 'envelope.yaml')
    directories = {}
    for law in (REFERENCE, *baselines()):
        spec_path = os.path.join(work_dir, f'envelope-{law}.yaml')
        with open(spec_path, 'w', encoding='utf-8') as handle:
            yaml.safe_dump(campaign_spec_for(law, envelope), handle, sort_keys=False)
        out = os.path.join(work_dir, f'campaign-{law}')
        done = os.path.isfile(os.path.join(out, 'results.parquet')) and campaign_runs(out) == runs
        if not done:
            command = [script, spec_path, '--engine', 'direct', '--runs', str(runs),
                       '--workers', str(workers), '--out', out]
            if os.path.isdir(os.path.join(out, 'rows')):
                command.append('--resume')
            log(f'baselines: campaign {law} ({runs} direct runs)')
            code = subprocess.run(command, stdout=subprocess.DEVNULL).returncode
            if code not in (0, 3):
                raise RuntimeError(f'campaign {law} failed with exit {code} (see {out})')
        directories[law] = out
    verdicts = {}
    for law in baselines():
        # "Is the baseline worse than CABFTSMC?": the exit code is the verdict; where the
        # baseline is better is read from the same comparison's intervals (baselines_report).
        result = subprocess.run([script, '--compare', directories[REFERENCE], directories[law]],
                                capture_output=True, text=True)
        with open(os.path.join(directories[law], 'comparison.json'), encoding='utf-8') as handle:
            comparison = json.load(handle)
        lines = result.stdout.strip().splitlines()
        verdicts[law] = {'baseline': REFERENCE, 'candidate': law,
                         'exit_code': result.returncode, 'line': lines[-1] if lines else '',
                         'comparison': comparison}
    pass_rates = {law: campaign_pass_rate(directory) for law, directory in directories.items()}
    return {'runs': runs, 'spec': 'campaigns/envelope.yaml', 'verdicts': verdicts,
            'pass_rates': pass_rates}


def campaign_runs(out: str) -> int:
    import pyarrow.parquet as pq
    return pq.read_table(os.path.join(out, 'results.parquet'), columns=['run']).num_rows


def campaign_pass_rate(out: str) -> float:
    import pyarrow.parquet as pq
    passed = pq.read_table(os.path.join(out, 'results.parquet'),
                           columns=['passed']).column('passed').to_pylist()
    return sum(bool(value) for value in passed) / len(passed)


# ------------------------------------------------------------------ the command line
def commit_of(root: str) -> str:
    try:
        return subprocess.run(['git', '-C', root, 'rev-parse', '--short', 'HEAD'],
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return 'unknown'


def main(argv=None) -> int:
    from rlv_experiments import baselines_report
    parser = argparse.ArgumentParser(prog='scripts/baselines.sh', description=__doc__.split(
        '\n\n')[0])
    parser.add_argument('--root', default=os.environ.get('RLV_ROOT', os.getcwd()))
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--campaign-runs', type=int, default=500)
    parser.add_argument('--work-dir', default=os.path.join(tempfile.gettempdir(),
                                                           'rlv_baselines_work'),
                        help='where the campaigns are flown (a finished one is reused)')
    parser.add_argument('--stage', choices=('all', 'matrix', 'campaigns', 'render'),
                        default='all', help='all (the default); matrix: fly the matrix and '
                        'write results.json without campaigns; campaigns: fly (or reuse) the '
                        'campaigns into the results.json there; render: only the document and '
                        'figures from results.json')
    args = parser.parse_args(argv)

    def log(message):
        print(message, file=sys.stderr, flush=True)
    os.makedirs(args.work_dir, exist_ok=True)
    out_dir = os.path.join(args.root, 'docs', 'baselines')
    results_path = os.path.join(out_dir, 'results.json')
    if args.stage in ('all', 'matrix'):
        started = datetime.datetime.now(datetime.timezone.utc)
        results = {'commit': commit_of(args.root), 'date': started.date().isoformat(),
                   'profiles': {key: text for key, (_, text) in PROFILES.items()},
                   'conditions': CONDITIONS, 'noise_seeds': list(NOISE_SEEDS),
                   'variants': variants(), 'baselines': baselines(), 'reference': REFERENCE,
                   'runs': fly_matrix(args.workers, log), 'campaigns': None}
    else:
        with open(results_path, encoding='utf-8') as handle:
            results = json.load(handle)
    if args.stage in ('all', 'campaigns'):
        results['campaigns'] = run_campaigns(args.root, args.work_dir, args.campaign_runs,
                                             args.workers, log)
        results['campaigns']['commit'] = commit_of(args.root)
    os.makedirs(out_dir, exist_ok=True)
    with open(results_path, 'w', encoding='utf-8') as handle:
        json.dump(results, handle, indent=1, sort_keys=False)
        handle.write('\n')
    figures = os.path.join(out_dir, 'figures')
    shutil.rmtree(figures, ignore_errors=True)
    os.makedirs(figures)
    baselines_report.draw_figures(results, figures)
    with open(os.path.join(args.root, 'docs', 'baselines.md'), 'w', encoding='utf-8') as handle:
        handle.write(baselines_report.render(results))
    log(f"baselines: wrote docs/baselines.md ({len(results['runs'])} runs)")
    return 0


if __name__ == '__main__':
    sys.exit(main())
