"""``scripts/campaign.sh``: a Monte Carlo campaign of scenario runs on Dask.

Each run is one Dask task that flies its resolved scenario through the same
four-process graph ``scripts/sil.sh`` runs (``rlv_sil.engines``, its own
locked ROS domain) and returns its row; the client writes each row
atomically as ``DIR/rows/NNNN.json``, rebuilds ``DIR/results.parquet`` and,
at the end, the report ``DIR/campaign.md`` (``rlv_analysis.campaign_report``).
With ``--engine direct`` each run flies in the direct engine
(``rlv_sil.engines.direct``: same digest, row from memory, MCAP only where kept) and
``--confirm K`` flies the failed runs and the K closest to failing again through the
graph. Default cluster: a ``LocalCluster`` of worker processes on 127.0.0.1 (one
thread each, no dashboard); ``--scheduler tls://HOST:PORT`` (or ``tcp://`` on loopback)
uses a cluster started with ``dask scheduler`` / ``dask worker``. docs/campaigns.md.

Exit codes: 0 every run completed (passed or not); 1 an infrastructure
failure (a run without a result) or a confirmation whose digest differs from the
direct one; 2 a bad spec or usage, or campaigns that cannot be paired; 3 the pass rate is
below ``--fail-under``; 4 worse than ``--baseline`` (or ``--compare``: the candidate
worse than the baseline); 130 interrupted (rows so far kept, ``--resume`` goes on).
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import shutil
import signal
import socket
import sys
import threading
import time

import yaml

from rlv_common.exit_codes import (
    EXIT_FAIL_UNDER,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_USAGE,
    EXIT_WORSE,
)
from rlv_common.files import replaced_atomically, write_atomic
from rlv_common.params import ConfigurationError
from rlv_experiments import campaign_spec
from rlv_sil import engines
from rlv_sil.engines import ENGINES
from rlv_sil.outcome import FAILURE_INFRASTRUCTURE

RESULT_STATUSES = ('ok', 'aborted')     # a run with a result: it flew, or the plant ended it
INFRASTRUCTURE_RETRIES = 1             # a run the bench failed (not the controller) runs again
STOP_WAIT_S = 30.0                      # Ctrl-C: time for running graphs to stop and report
STOP_CHECK_S = 0.5                      # a worker's wait on the stop Event, per ask
POLL_S = 0.25
RESULTS_EVERY_S = 10.0      # results.parquet during a campaign (always at its end)
PLAIN_PROGRESS_EVERY_S = 10.0


# ------------------------------------------------------------ on the worker
def _reset_run_dir(run_dir: str) -> None:
    """A retried or resumed run starts clean: only its scenario.yaml survives."""
    os.makedirs(run_dir, exist_ok=True)
    for name in os.listdir(run_dir):
        if name != 'scenario.yaml':
            path = os.path.join(run_dir, name)
            shutil.rmtree(path) if os.path.isdir(path) else os.remove(path)


class StopFlag:
    """The campaign's stop Event, watched by a thread of its own on the worker.

    ``check`` is the run's on_progress callback: it raises KeyboardInterrupt (the
    runner's clean stop) once the client set the Event, and only reads a local flag,
    so a slow or unreachable scheduler can delay a stop but never hold up a run.
    """

    def __init__(self, event_name: str):
        from distributed import Event, get_client
        self.stop = threading.Event()
        self.done = threading.Event()
        try:
            client = get_client()       # the task's thread knows its worker's client
        except ValueError:
            return                      # not on a worker: nothing can ask for a stop
        self.event = Event(event_name, client=client)
        threading.Thread(target=self._watch, name='campaign-stop', daemon=True).start()

    def _watch(self) -> None:
        while not self.done.is_set():
            try:
                if self.event.wait(timeout=STOP_CHECK_S):
                    self.stop.set()
                    return
            except Exception:  # noqa: BLE001 - the scheduler is away: ask again later
                self.done.wait(STOP_CHECK_S)

    def check(self, _status) -> None:
        if self.stop.is_set():
            raise KeyboardInterrupt('campaign stopped')

    def close(self) -> None:
        self.done.set()


def _worker_name() -> str:
    try:
        from distributed import get_worker
        return str(get_worker().address)
    except ValueError:
        return f'{socket.gethostname()}:{os.getpid()}'


def prepare_direct_worker() -> None:
    """A worker's one-time start for direct runs: the compiled kernels and every module a
    run and its row import (seconds once, against ~0.4 s per run)."""
    import scipy.signal  # noqa: F401 - the oscillation metric's filter, 1.3 s to import

    from rlv_analysis import campaign_report, criteria  # noqa: F401 - imported to be ready
    from rlv_sil.engines.direct import load_kernels
    load_kernels()


def run_task(task: dict) -> dict:
    started = time.monotonic()
    fields = _run_task(task)
    fields['task_wall_s'] = time.monotonic() - started     # the run plus the worker's part
    return fields


def _run_task(task: dict) -> dict:
    """One run on a Dask worker: its result fields (status ok/aborted/infrastructure or
    interrupted, failure, metrics, verdicts, margins, digest, counts, wall time, worker).

    ``task['engine']`` direct: the run is held in memory and its row computed from it; its
    MCAP is written only where recordings are kept (a failed run is flown again, recorded:
    the engine is deterministic, so it is the same run)."""
    from rlv_sil.scenario import load_scenario
    run_dir = task['run_dir']
    engine = task.get('engine', 'graph')
    fields = {'worker': _worker_name(), 'status': 'infrastructure', 'failure': None,
              'engine': engine}
    stop = None
    try:
        _reset_run_dir(run_dir)
        scenario_file = os.path.join(run_dir, 'scenario.yaml')
        write_atomic(scenario_file, task['scenario_yaml'])
        stop = StopFlag(task['stop_event'])
        scenario = load_scenario(scenario_file)
        record = engine == 'graph' or task['keep_recordings'] == 'all'
        outcome = engines.fly_scenario(scenario, run_dir, report=False,
                                       on_progress=stop.check, engine=engine, record=record)
        if not record and outcome.summary is not None and not _passed(task, outcome):
            _reset_run_dir(run_dir)
            outcome = engines.fly_scenario(scenario, run_dir, report=False,
                                           on_progress=stop.check, engine=engine, record=True)
    except Exception as error:  # noqa: BLE001 - no result: an infrastructure failure
        fields['failure'] = f'{type(error).__name__}: {error}'.splitlines()[0]
        return fields
    finally:
        if stop is not None:
            stop.close()
    fields['wall_s'] = outcome.wall_s
    if outcome.exit_code == EXIT_INTERRUPTED:
        return {**fields, 'status': 'interrupted', 'failure': outcome.failure}
    if outcome.summary is None or outcome.failure_kind == FAILURE_INFRASTRUCTURE:
        fields['failure'] = outcome.failure or 'nothing recorded'
        return fields
    try:
        fields['effective'] = effective_sample(run_dir, task.get('sample', {}),
                                               outcome.settings.external_controller)
    except DispersionNotFlown as error:
        fields['failure'] = str(error)
        return fields
    try:
        fields.update(_result_fields(task, run_dir, outcome))
    except Exception as error:  # noqa: BLE001 - a recording that cannot be read
        fields['failure'] = f'cannot evaluate the recording: {error}'.splitlines()[0]
    return fields


class DispersionNotFlown(RuntimeError):
    """A run whose nodes were built with another value than the one sampled for it."""


def effective_sample(run_dir: str, sample: dict, external_controller: bool) -> dict:
    """The sampled key paths as the nodes report they flew them (their status files'
    effective parameters, after defaults and validation); DispersionNotFlown naming the
    first key whose value differs from its sample. An external controller's gains are its
    own: not checked."""
    from rlv_common import status_file
    status_dir = os.path.join(run_dir, 'status')
    effective = {role: (status_file.read(status_dir, role) or {}).get(
        status_file.EFFECTIVE_PARAMETERS) for role in ('plant', 'controller')}
    flown = {}
    for path, sampled in sample.items():
        section, _, name = path.partition('.')
        if section == 'controller_gains':
            role, key = 'controller', name
            if external_controller:
                continue
        elif section == 'plant':
            role, key = 'plant', name
        else:
            role, key = ('controller', 'controller') if path == 'controller' else ('plant', path)
        values = effective[role]
        if values is None:
            raise DispersionNotFlown(f'dispersion {path}: the {role} reported no effective '
                                     f'parameters (status/{role}.json)')
        if key not in values:
            continue        # not a node parameter (e.g. the guidance profile's name)
        value = values[key]
        if not _equal_values(sampled, value):
            raise DispersionNotFlown(f'dispersion {path} did not reach the run: sampled '
                                     f'{sampled!r}, the {role} flew {value!r}')
        flown[path] = value
    return flown


def _equal_values(sampled, flown) -> bool:
    import numpy as np
    if isinstance(sampled, str) or isinstance(flown, str):
        return sampled == flown
    try:
        sampled_array, flown_array = np.asarray(sampled, float), np.asarray(flown, float)
    except (TypeError, ValueError):
        return sampled == flown
    if sampled_array.shape != flown_array.shape:
        sampled_array = np.broadcast_to(sampled_array, flown_array.shape) \
            if sampled_array.size == 1 else sampled_array
    return sampled_array.shape == flown_array.shape and bool(np.all(sampled_array == flown_array))


def _passed(task: dict, outcome) -> bool:
    from rlv_analysis import criteria as run_criteria
    verdicts = run_criteria.evaluate(task['criteria'], outcome.summary['metrics'],
                                     outcome.series)
    return outcome.failure is None and all(verdicts.values())


def _result_fields(task: dict, run_dir: str, outcome) -> dict:
    from rlv_recording.run_layout import bag_directory

    from rlv_analysis import criteria as run_criteria
    from rlv_analysis.campaign_report import metric_columns
    summary = outcome.summary
    verdicts = run_criteria.evaluate(task['criteria'], summary['metrics'], outcome.series)
    margins = run_criteria.margins(task['criteria'], summary['metrics'], outcome.series)
    values = run_criteria.values_of(task['criteria'], summary['metrics'], outcome.series)
    counts = summary['messages']
    status = 'ok' if outcome.failure is None else 'aborted'
    passed = status == 'ok' and all(verdicts.values())
    if task['keep_recordings'] == 'failed' and passed and os.path.isdir(bag_directory(run_dir)):
        shutil.rmtree(bag_directory(run_dir))     # the whole bag: metadata.yaml too
    return {'status': status, 'failure': outcome.failure, 'passed': passed,
            **{f'pass.{name}': value for name, value in verdicts.items()},
            **{f'margin.{name}': value for name, value in margins.items()},
            **{f'value.{name}': value for name, value in values.items()},
            **{f'limit.{name}': settings['limit']
               for name, settings in task['criteria'].items()},
            **metric_columns(summary['metrics']),
            'state_digest': summary['state_digest_sha256'],
            'recorded': sum(count['recorded'] for count in counts.values()),
            'published': sum(count['published'] for count in counts.values()),
            'recorded_equals_published': summary['recorded_equals_published']}


# ------------------------------------------------------------ on the client
class Progress:
    """A live bar on a terminal (rich), plain lines every 10 s in a pipe or CI; both with the
    pass rate so far and its Wilson 95 % interval."""

    def __init__(self, total: int, stream=sys.stdout):
        self.total, self.stream = total, stream
        self.started = time.monotonic()
        self.last_plain = -PLAIN_PROGRESS_EVERY_S
        self.bar = None
        if stream.isatty():
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, TextColumn
            from rich.progress import Progress as RichProgress
            from rich.table import Column
            # On a narrow terminal the figures' text is cut, never the count.
            self.bar = RichProgress(
                TextColumn('campaign'), BarColumn(bar_width=16),
                MofNCompleteColumn(table_column=Column(no_wrap=True,
                                                       min_width=2 * len(str(total)) + 1)),
                TextColumn('{task.description}', table_column=Column(no_wrap=True,
                                                                     overflow='ellipsis')),
                console=Console(file=stream), transient=False)
            self.task = self.bar.add_task('', total=total)
            self.bar.start()

    def update(self, done: int, passed: int, failed: int, running: int, new_done: int,
               final: bool = False) -> None:
        elapsed = time.monotonic() - self.started
        eta = (f'{(self.total - done) * elapsed / new_done:.0f} s' if new_done and
               done < self.total else '--')
        text = (f'{passed} passed, {failed} failed, {running} running, '
                f'{pass_rate_text(passed, done)}, ETA {eta}')
        if self.bar is not None:
            self.bar.update(self.task, completed=done, description=text)
            if final:
                self.bar.stop()
        elif final or elapsed - self.last_plain >= PLAIN_PROGRESS_EVERY_S:
            self.last_plain = elapsed
            print(f'campaign: {done}/{self.total} done, {text}', file=self.stream, flush=True)


def pass_rate_text(passed: int, judged: int) -> str:
    """'pass rate 0.83 [0.71, 0.91]' (Wilson 95 %), or 'pass rate --' before a result."""
    from rlv_analysis.campaign_report import wilson_interval
    if not judged:
        return 'pass rate --'
    low, high = wilson_interval(passed, judged)
    return f'pass rate {passed / judged:.2f} [{low:.2f}, {high:.2f}]'


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog='scripts/campaign.sh',
        description='Run a Monte Carlo campaign of SIL runs (dispersions through the whole graph) '
                    'on Dask; write DIR/results.parquet and the report DIR/campaign.md. '
                    'Format of SPEC: docs/campaigns.md.')
    parser.add_argument('spec', metavar='SPEC', nargs='?', help='campaign spec (YAML)')
    parser.add_argument('--compare', nargs=2, metavar=('BASE_DIR', 'CAND_DIR'),
                        help='no run: compare two campaigns of one spec, paired run by run '
                             '(exit 0 not worse, 4 worse, 2 unpaired dispersions)')
    parser.add_argument('--baseline', metavar='BASE_DIR',
                        help='run SPEC as the candidate, then compare it with this baseline '
                             'campaign, paired run by run (exit 4 if worse)')
    parser.add_argument('--margin', type=float, default=0.05, metavar='M',
                        help='with --compare/--baseline: worse means worse beyond M at 95 %% - '
                             'the pass rate by more than M, a key metric by more than M x its '
                             'baseline mean (default: %(default)s)')
    parser.add_argument('--runs', type=int, metavar='N',
                        help="number of runs (default: the spec's)")
    parser.add_argument('--workers', type=int, metavar='N',
                        help='local cluster: worker processes, one graph each (default: the '
                             'number of CPUs)')
    parser.add_argument('--scheduler', metavar='ADDRESS',
                        help='use an existing Dask cluster instead of a local one: '
                             'tls://HOST:PORT (with --tls-ca, --tls-cert, --tls-key); '
                             'tcp:// only on a loopback address unless --insecure')
    parser.add_argument('--tls-ca', metavar='FILE',
                        help='CA certificate (PEM) that signed the cluster\'s certificates')
    parser.add_argument('--tls-cert', metavar='FILE',
                        help="this client's certificate (PEM), signed by the CA")
    parser.add_argument('--tls-key', metavar='FILE', help="this client's private key (PEM)")
    parser.add_argument('--insecure', action='store_true',
                        help='allow tcp:// to a scheduler that is not on this host: anyone '
                             'who reaches it can run code on the workers')
    parser.add_argument('--engine', choices=ENGINES, default='graph',
                        help='graph (default): every run through the four-process graph; '
                             'direct: the direct engine (model-in-the-loop, the same digest, '
                             'rows from memory, MCAPs only where kept)')
    parser.add_argument('--confirm', type=int, metavar='K',
                        help='with --engine direct: fly every failed run and the K passed '
                             'runs closest to failing (by the first criterion\'s margin) again '
                             'through the graph, into DIR/confirm/, and compare the digests')
    parser.add_argument('--out', metavar='DIR',
                        help='campaign directory (default: campaigns/<name>-<UTC timestamp>/)')
    parser.add_argument('--resume', action='store_true',
                        help='go on with the campaign in --out: skip finished runs, redo the rest')
    parser.add_argument('--until-halfwidth', type=float, metavar='W',
                        help="stop once the 95 %% Wilson interval of the pass rate has a "
                             "half-width <= W (runs in the spec's order: the runs done are the "
                             "first ones); --fail-under then judges the runs done")
    parser.add_argument('--junit', metavar='FILE',
                        help='write a JUnit XML file: one test case per run (failed criteria '
                             'as failures, runs without a result as errors)')
    parser.add_argument('--fail-under', type=float, metavar='RATE',
                        help='exit 3 when the pass rate (0..1) is below RATE')
    parser.add_argument('--keep-recordings', choices=campaign_spec.KEEP_RECORDINGS,
                        help="keep every run's MCAP (all) or only failed runs' (default: the "
                             "spec's keep_recordings, else all; with --engine direct, failed)")
    args = parser.parse_args(argv)
    if args.compare and (args.spec or args.baseline):
        parser.error('--compare BASE_DIR CAND_DIR compares two finished campaigns: no SPEC, '
                     'no --baseline')
    if not args.compare and not args.spec:
        parser.error('a campaign SPEC is required (or --compare BASE_DIR CAND_DIR)')
    if not 0.0 <= args.margin < 1.0:
        parser.error('--margin is a fraction in [0, 1)')
    problem = scheduler_problem(args)
    if problem:
        parser.error(problem)
    if args.confirm is not None and (args.engine != 'direct' or args.confirm < 0):
        parser.error('--confirm K (K >= 0) confirms a direct campaign: add --engine direct')
    if args.workers is not None and args.workers < 1:
        parser.error('--workers must be >= 1')
    if args.workers is not None and args.scheduler:
        parser.error('--workers sizes the local cluster; with --scheduler start the workers '
                     'you want with dask worker')
    if args.until_halfwidth is not None and not 0.0 < args.until_halfwidth < 0.5:
        parser.error('--until-halfwidth is a half-width in (0, 0.5)')
    if args.fail_under is not None and not 0.0 <= args.fail_under <= 1.0:
        parser.error('--fail-under is a pass rate in [0, 1]')
    if args.resume and not args.out:
        parser.error('--resume needs --out DIR (the campaign to go on with)')
    return args


def scheduler_problem(args) -> str | None:
    """Why the cluster options may not be used (None: they may), decided before any
    connection: a Dask scheduler runs whatever a client submits, so off this host it is
    reached over TLS with certificates, never over plain tcp:// unless --insecure."""
    import ipaddress
    tls_files = (args.tls_ca, args.tls_cert, args.tls_key)
    if not args.scheduler:
        if any(tls_files) or args.insecure:
            return '--tls-ca, --tls-cert, --tls-key and --insecure go with --scheduler'
        return None
    scheme, separator, rest = args.scheduler.partition('://')
    if not separator:
        scheme, rest = 'tcp', args.scheduler       # Dask's default protocol
    host = rest.rsplit(':', 1)[0].strip('[]') if ':' in rest else rest
    if scheme == 'tls':
        if not all(tls_files):
            return 'a tls:// scheduler needs --tls-ca, --tls-cert and --tls-key'
        missing = [path for path in tls_files if not os.path.isfile(path)]
        if missing:
            return f'TLS file not found: {missing[0]}'
        return None
    if scheme != 'tcp':
        return f'--scheduler {args.scheduler}: use tls://HOST:PORT (or tcp:// on loopback)'
    if any(tls_files):
        return '--tls-ca, --tls-cert and --tls-key need a tls:// scheduler address'
    try:
        loopback = host == 'localhost' or ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = False
    if not loopback and not args.insecure:
        return (f'--scheduler {args.scheduler}: plain tcp:// to a host other than this one '
                f'lets anyone who reaches it run code on the workers; use tls:// with '
                f'--tls-ca/--tls-cert/--tls-key, or add --insecure')
    return None


def security_of(args):
    """Dask's Security for a tls:// scheduler (None otherwise)."""
    if not (args.scheduler or '').startswith('tls://'):
        return None
    from distributed.security import Security
    return Security(tls_ca_file=args.tls_ca, tls_client_cert=args.tls_cert,
                    tls_client_key=args.tls_key, require_encryption=True)


def _identity(spec: campaign_spec.CampaignSpec) -> dict:
    """What a campaign directory was made from; --resume requires the same."""
    return {'spec': spec.raw, 'runs': spec.runs, 'seed': spec.seed}


def prepare(spec, out_dir: str, resume: bool) -> dict[int, dict]:
    """Create or check the campaign directory; return the rows already there."""
    identity_path = os.path.join(out_dir, 'campaign.yaml')
    rows_dir = os.path.join(out_dir, 'rows')
    identity = _identity(spec)
    if os.path.exists(identity_path):
        with open(identity_path, encoding='utf-8') as handle:
            stored = yaml.safe_load(handle)
        if not resume:
            raise ConfigurationError(f'{out_dir} already holds a campaign; add --resume to go '
                                     f'on with it, or choose another --out')
        if stored != yaml.safe_load(yaml.safe_dump(identity)):
            raise ConfigurationError(f'--resume: {out_dir} holds a campaign of another spec, '
                                     f'run count or seed')
    os.makedirs(rows_dir, exist_ok=True)
    write_atomic(identity_path, yaml.safe_dump(identity, sort_keys=False))
    rows = {}
    for name in sorted(os.listdir(rows_dir)):
        if name.endswith('.json'):
            with open(os.path.join(rows_dir, name), encoding='utf-8') as handle:
                row = json.load(handle)
            rows[int(row['run'])] = row
    return rows


def write_results(out_dir: str, rows: dict[int, dict]) -> str:
    """DIR/results.parquet from every row so far, replaced atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    ordered = [rows[index] for index in sorted(rows)]
    columns: list[str] = []
    for row in ordered:
        columns += [name for name in row if name not in columns]
    table = pa.table({name: pa.array([row.get(name) for row in ordered]) for name in columns})
    path = os.path.join(out_dir, 'results.parquet')
    with replaced_atomically(path) as temporary:
        pq.write_table(table, temporary)
    return path


def start_cluster(args):
    """(client, closer): a local cluster on 127.0.0.1 or the --scheduler given."""
    from distributed import Client, LocalCluster
    if args.scheduler:
        try:
            client = Client(args.scheduler, timeout='20s', security=security_of(args))
        except (OSError, TimeoutError) as error:
            raise ConnectionError(f'cannot reach the Dask scheduler {args.scheduler} '
                                  f'({error})') from None
        return client, lambda: client.close(timeout=10)
    workers = args.workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host='127.0.0.1', dashboard_address=None,
                           silence_logs=logging.ERROR)
    client = Client(cluster)

    def close():
        # Bounded: a worker still stopping its graph must not hold the campaign's exit.
        client.close(timeout=10)
        cluster.close(timeout=20)
    return client, close


class Campaign:
    def __init__(self, spec, out_dir: str, keep: str, rows: dict[int, dict],
                 engine: str = 'graph'):
        self.spec, self.out_dir, self.keep, self.rows = spec, out_dir, keep, rows
        self.engine = engine
        self.until_halfwidth: float | None = None    # adaptive stopping (--until-halfwidth)
        self.stopped_early: dict | None = None
        self.samples = campaign_spec.sample(spec)
        self.scenario_texts: dict[int, str] = {}
        self.stop_event = f'rlv-campaign-stop-{os.getpid()}-{time.time_ns()}'

    def run_dir(self, index: int, confirming: bool = False) -> str:
        return os.path.join(self.out_dir, 'confirm' if confirming else 'runs', f'{index:04d}')

    def halfwidth_reached(self) -> dict | None:
        """Over the first runs of the spec that all have a result (a prefix: the runs done
        stay the first ones), is the Wilson interval's half-width at most the target?"""
        from rlv_analysis.campaign_report import wilson_interval
        prefix = 0
        while self.rows.get(prefix, {}).get('status') in RESULT_STATUSES:
            prefix += 1
        if prefix == 0:
            return None
        passed = sum(1 for index in range(prefix) if self.rows[index]['passed'])
        low, high = wilson_interval(passed, prefix)
        halfwidth = (high - low) / 2.0
        if halfwidth > self.until_halfwidth:
            return None
        return {'runs': prefix, 'passed': passed, 'halfwidth': halfwidth,
                'until_halfwidth': self.until_halfwidth}

    def to_confirm(self, closest: int) -> list[int]:
        """The runs a two-tier campaign flies again through the graph: every failed run
        and the ``closest`` passed runs nearest to failing by the first criterion's
        margin."""
        first = f'margin.{next(iter(self.spec.criteria))}'
        results = [row for row in self.rows.values() if row['status'] in RESULT_STATUSES]
        failed = [row['run'] for row in results if not row['passed']]
        passed = sorted((row for row in results if row['passed']),
                        key=lambda row: (row.get(first, float('inf')), row['run']))
        return sorted(failed + [row['run'] for row in passed[:closest]])

    def record_confirmation(self, index: int, fields: dict) -> None:
        """The graph's result beside the direct one in the run's row."""
        row = dict(self.rows[index])
        row.update({'confirm.status': fields.get('status'),
                    'confirm.passed': fields.get('passed', False),
                    'confirm.failure': fields.get('failure'),
                    'confirm.state_digest': fields.get('state_digest'),
                    'confirm.digest_equal': fields.get('state_digest') == row.get('state_digest')
                    and fields.get('state_digest') is not None})
        write_atomic(os.path.join(self.out_dir, 'rows', f'{index:04d}.json'),
                     json.dumps(row, allow_nan=True))
        self.rows[index] = row
        self.refresh_results()

    def scenario_yaml(self, index: int) -> str:
        """The run's scenario file, made once (write_scenarios writes it, submit sends it)."""
        if index not in self.scenario_texts:
            scenario = campaign_spec.apply_values(self.spec.base, self.samples[index],
                                                  f'{self.spec.name}-{index:04d}')
            self.scenario_texts[index] = yaml.dump(
                scenario.document(), sort_keys=False,
                Dumper=getattr(yaml, 'CSafeDumper', yaml.SafeDumper))   # libyaml: ~10x
        return self.scenario_texts[index]

    def write_scenarios(self) -> None:
        for index in range(self.spec.runs):
            os.makedirs(self.run_dir(index), exist_ok=True)
            write_atomic(os.path.join(self.run_dir(index), 'scenario.yaml'),
                          self.scenario_yaml(index))

    def record(self, index: int, fields: dict) -> None:
        # The values the nodes report they flew (checked equal to the sample on the worker);
        # the sample where the run gave none (no result).
        flown = {**self.samples[index], **(fields.get('effective') or {})}
        row = {'run': index, 'status': fields.get('status'), 'passed': fields.get('passed', False),
               **campaign_spec.sample_columns(self.spec, flown),
               **{k: v for k, v in fields.items() if k not in ('status', 'passed', 'effective')},
               'rerun': f'scripts/sil.sh --scenario '
                        f'{os.path.join(self.run_dir(index), "scenario.yaml")}'}
        write_atomic(os.path.join(self.out_dir, 'rows', f'{index:04d}.json'),
                      json.dumps(row, allow_nan=True))
        self.rows[index] = row
        self.refresh_results()

    def refresh_results(self) -> None:
        """results.parquet from the rows so far, at most every RESULTS_EVERY_S (rows/ holds
        each run the moment it ends; rewriting the table per run would grow as runs^2)."""
        now = time.monotonic()
        if now - getattr(self, 'results_written_s', -math.inf) >= RESULTS_EVERY_S:
            write_results(self.out_dir, self.rows)
            self.results_written_s = now

    def counts(self) -> tuple[int, int, int]:
        results = [row for row in self.rows.values() if row['status'] in RESULT_STATUSES]
        passed = sum(1 for row in results if row['passed'])
        return len(results), passed, len(results) - passed

    def run(self, client, progress: Progress, confirm: list[int] | None = None) -> bool:
        """Submit every unfinished run (``confirm``: those runs through the graph, into
        DIR/confirm/); True when it was interrupted."""
        from distributed import Event
        from distributed.client import FutureCancelledError
        confirming = confirm is not None
        todo = confirm if confirming else [
            i for i in range(self.spec.runs)
            if self.rows.get(i, {}).get('status') not in RESULT_STATUSES]
        engine = 'graph' if confirming else self.engine
        futures, attempts = {}, {}

        def tally() -> tuple[int, int, int]:
            if not confirming:
                return self.counts()
            rows = [self.rows[i] for i in todo
                    if self.rows[i].get('confirm.status') in RESULT_STATUSES]
            passed = sum(1 for row in rows if row['confirm.passed'])
            return len(rows), passed, len(rows) - passed

        def submit(index: int) -> None:
            attempts[index] = attempts.get(index, 0) + 1
            task = {'run_dir': os.path.abspath(self.run_dir(index, confirming)),
                    'scenario_yaml': self.scenario_yaml(index), 'criteria': self.spec.criteria,
                    'sample': self.samples[index],
                    'keep_recordings': self.keep, 'stop_event': self.stop_event,
                    'engine': engine}
            phase = 'confirm' if confirming else 'run'
            futures[client.submit(run_task, task, pure=False,
                                  key=f'{self.stop_event}-{phase}-{index:04d}-{attempts[index]}')
                    ] = index
        threads = max(1, sum(client.nthreads().values()))
        queue = list(todo)
        # Adaptive stopping submits in order, a few ahead: what is done is a prefix.
        window = threads + 1 if self.until_halfwidth is not None and not confirming else None

        def refill() -> None:
            while queue and (window is None or len(futures) < window):
                submit(queue.pop(0))
        refill()
        interrupted, stop_deadline, new_done = False, None, 0
        # Ctrl-C / SIGTERM only set a flag: a KeyboardInterrupt raised inside a Dask
        # callback would be swallowed there, and the campaign would run on.
        signals = []
        previous = {sig: signal.signal(sig, lambda signum, _frame: signals.append(signum))
                    for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            while futures:
                for future in [f for f in futures if f.done()]:
                    index = futures.pop(future)
                    try:
                        fields = future.result()
                    except FutureCancelledError:
                        continue
                    except Exception as error:  # noqa: BLE001 - e.g. KilledWorker
                        fields = {'status': 'infrastructure', 'passed': False,
                                  'failure': f'{type(error).__name__}: {error}'.splitlines()[0]}
                    if fields['status'] == 'interrupted':
                        continue
                    fields['attempts'] = attempts[index]
                    if confirming:
                        self.record_confirmation(index, fields)
                    else:
                        self.record(index, fields)
                    if (fields['status'] == 'infrastructure' and not signals
                            and attempts[index] <= INFRASTRUCTURE_RETRIES):
                        print(f'\ncampaign: run {index}: no result ({fields["failure"]}); '
                              f'running it again', file=sys.stderr, flush=True)
                        submit(index)
                        continue
                    new_done += 1
                if window is not None and self.stopped_early is None:
                    self.stopped_early = self.halfwidth_reached()
                    if self.stopped_early is not None:
                        queue.clear()
                        print(f"\ncampaign: stopping early: the pass rate's 95 % interval "
                              f"half-width is {self.stopped_early['halfwidth']:.3f} <= "
                              f"{self.until_halfwidth:g} after {self.stopped_early['runs']} "
                              f'runs; the runs under way finish', file=sys.stderr, flush=True)
                if not signals:
                    refill()
                done, passed, failed = tally()
                progress.update(done, passed, failed, min(len(futures), threads), new_done)
                if signals and not interrupted:
                    queue.clear()
                    interrupted = True
                    print('\ncampaign: stopping: running graphs are stopped, results so far '
                          'kept (--resume goes on)', file=sys.stderr, flush=True)
                    Event(self.stop_event, client=client).set()
                    stop_deadline = time.monotonic() + STOP_WAIT_S
                    client.cancel([f for f in futures if f.status == 'pending'])
                if stop_deadline is not None and time.monotonic() > stop_deadline:
                    client.cancel(list(futures))
                    break
                time.sleep(POLL_S)
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
        done, passed, failed = tally()
        progress.update(done, passed, failed, 0, new_done, final=True)
        return interrupted


def compare_with_baseline(base_dir: str, candidate_dir: str, margin: float) -> int:
    """The paired verdict, printed and written into the candidate's campaign.md (its
    comparison.json); EXIT_WORSE, EXIT_OK, or EXIT_USAGE for unpaired campaigns."""
    from rlv_analysis.campaign_compare import UnpairedError, compare_campaigns
    from rlv_analysis.campaign_report import COMPARISON_FILE, write_campaign_report
    try:
        result = compare_campaigns(base_dir, candidate_dir, margin)
    except (UnpairedError, OSError) as error:
        print(f'campaign: error: cannot compare: {error}', file=sys.stderr)
        return EXIT_USAGE
    write_atomic(os.path.join(candidate_dir, COMPARISON_FILE),
                 json.dumps(result, indent=2, allow_nan=True))
    report = write_campaign_report(candidate_dir)
    rate = result['pass_rate']
    worse = [row['label'] for row in result['metrics'] if row['worse']]
    print(f"campaign: against {base_dir}: {'WORSE' if result['worse'] else 'not worse'} over "
          f"{result['pairs']} paired runs; pass rate {rate['base_rate']:.3f} -> "
          f"{rate['candidate_rate']:.3f} (exact McNemar p = {rate['p_worse']:.3g} that it is "
          f"worse)"
          + (f"; worse: {', '.join(worse)}" if worse else '') + f'; {report}', flush=True)
    return EXIT_WORSE if result['worse'] else EXIT_OK


def run(args) -> int:
    if args.compare:
        return compare_with_baseline(*args.compare, args.margin)
    if args.baseline and not os.path.isfile(os.path.join(args.baseline, 'campaign.json')):
        raise ConfigurationError(f'--baseline: {args.baseline} holds no campaign '
                                 f'(campaign.json missing)')
    code = run_campaign(args)
    if args.baseline and code in (EXIT_OK, EXIT_FAIL_UNDER):
        verdict = compare_with_baseline(args.baseline, args.out_dir, args.margin)
        return verdict if verdict != EXIT_OK else code
    return code


def run_campaign(args) -> int:
    spec = campaign_spec.load_spec(args.spec, args.runs)
    if args.baseline:
        from rlv_analysis.campaign_compare import UnpairedError, check_baseline
        samples = campaign_spec.sample(spec)
        try:
            check_baseline(args.baseline, spec.columns(distinct=True), {
                index: campaign_spec.sample_columns(spec, values)
                for index, values in enumerate(samples)})
        except (UnpairedError, OSError) as error:
            raise ConfigurationError(f'--baseline: {error}') from None
    stamp = time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())
    out_dir = args.out_dir = args.out or os.path.join('campaigns', f'{spec.name}-{stamp}')
    rows = prepare(spec, out_dir, args.resume)
    # A direct campaign is for many runs: it keeps the MCAPs of failed runs unless told.
    keep = args.keep_recordings or (spec.keep_recordings if 'keep_recordings' in spec.raw
                                    or args.engine == 'graph' else 'failed')
    campaign = Campaign(spec, out_dir, keep, rows, args.engine)
    campaign.until_halfwidth = args.until_halfwidth
    campaign.write_scenarios()
    started = time.monotonic()
    try:
        client, close = start_cluster(args)
    except (ConnectionError, OSError) as error:
        print(f'campaign: error: {error}', file=sys.stderr)
        return EXIT_FAILED
    if args.engine == 'direct':
        # numba's cache loads once per worker process: part of starting the cluster.
        client.run(prepare_direct_worker)
    cluster_s = time.monotonic() - started
    workers = len(client.nthreads())
    workers_text = f'{workers} worker{"" if workers == 1 else "s"}'
    previous = campaign.counts()[0]
    print(f'campaign: {spec.name}: {spec.runs} runs ({spec.runs - previous} to do) -> {out_dir} '
          f'on {args.scheduler or "a local cluster (127.0.0.1)"}, {workers_text}, '
          f'{sum(client.nthreads().values())} '
          f'{"graphs" if args.engine == "graph" else "runs"} at a time', flush=True)
    confirm_s = 0.0
    try:
        interrupted = campaign.run(client, Progress(spec.runs))
        wall_s = time.monotonic() - started     # to the last result: closing is not the runs'
        if args.confirm is not None and not interrupted:
            confirm = campaign.to_confirm(args.confirm)
            print(f'campaign: confirming {len(confirm)} runs through the graph', flush=True)
            interrupted = campaign.run(client, Progress(len(confirm)), confirm=confirm)
            confirm_s = time.monotonic() - started - wall_s
    finally:
        close()
    session = {'runs_done': campaign.counts()[0] - previous, 'wall_s': wall_s,
               'engine': args.engine, 'confirm_wall_s': confirm_s,
               'stopped_early': campaign.stopped_early,
               'cluster_start_s': cluster_s, 'workers': workers,
               'scheduler': args.scheduler or 'local', 'interrupted': interrupted,
               'finished_utc': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())}
    _append_session(out_dir, spec, session)
    write_results(out_dir, campaign.rows)
    from rlv_analysis.campaign_report import write_campaign_report
    report = write_campaign_report(out_dir)
    done, passed, _ = campaign.counts()
    rate = passed / done if done else 0.0
    per_hour = session['runs_done'] * 3600.0 / wall_s if wall_s > 0 else 0.0
    print(f'campaign: {done}/{spec.runs} runs with a result, pass rate {rate:.3f}; this session '
          f'{session["runs_done"]} runs in {wall_s:.1f} s ({per_hour:.0f} runs/hour, '
          f'{workers_text}); report {report}', flush=True)
    confirmed = [row for row in campaign.rows.values() if 'confirm.digest_equal' in row]
    if confirmed:
        equal = sum(1 for row in confirmed if row['confirm.digest_equal'])
        print(f'campaign: confirmed through the graph: {equal} of {len(confirmed)} digests '
              f'equal the direct ones', flush=True)
    if interrupted:
        return EXIT_INTERRUPTED
    if confirmed and equal < len(confirmed):
        print('campaign: the graph and the direct engine disagree on '
              f'{len(confirmed) - equal} runs (confirm.digest_equal false in '
              f'{os.path.join(out_dir, "results.parquet")})', file=sys.stderr)
        return EXIT_FAILED
    # Stopped early: the runs submitted are the ones the campaign has to give results for.
    expected = spec.runs if campaign.stopped_early is None else 1 + max(campaign.rows)
    if args.junit:
        write_junit(args.junit, spec, campaign.rows)
    if done < expected:
        print(f'campaign: {expected - done} runs without a result (infrastructure failure); '
              f'see the failure column of {os.path.join(out_dir, "results.parquet")}; '
              f'--resume redoes them', file=sys.stderr)
        return EXIT_FAILED
    if args.fail_under is not None and rate < args.fail_under:
        print(f'campaign: pass rate {rate:.3f} is below --fail-under {args.fail_under:g}',
              file=sys.stderr)
        return EXIT_FAIL_UNDER
    return EXIT_OK


def write_junit(path: str, spec, rows: dict[int, dict]) -> None:
    """One JUnit test case per run of the spec: a failed criterion (or a run the plant
    aborted) is a failure, a run without a result an error, a run not flown a skip."""
    import xml.etree.ElementTree as ET
    suite = ET.Element('testsuite', name=f'campaign {spec.name}', tests=str(spec.runs))
    counts = {'failures': 0, 'errors': 0, 'skipped': 0}
    for index in range(spec.runs):
        row = rows.get(index)
        case = ET.SubElement(suite, 'testcase', classname=f'campaign.{spec.name}',
                             name=f'run {index:04d}')
        if row is None or row['status'] not in (*RESULT_STATUSES, 'infrastructure'):
            counts['skipped'] += 1
            ET.SubElement(case, 'skipped', message='not flown (stopped or interrupted)')
            continue
        case.set('time', f"{row.get('wall_s') or 0.0:.3f}")
        if row['status'] == 'infrastructure':
            counts['errors'] += 1
            ET.SubElement(case, 'error', message=f"no result: {row.get('failure')}")
        elif not row['passed']:
            counts['failures'] += 1
            failed = [f"{name} {row.get(f'value.{name}')!r} (limit {row.get(f'limit.{name}')!r})"
                      for name in spec.criteria if row.get(f'pass.{name}') is False]
            message = '; '.join(([f"aborted: {row.get('failure')}"]
                                 if row['status'] == 'aborted' else []) + failed)
            ET.SubElement(case, 'failure', message=message or 'failed')
        ET.SubElement(case, 'system-out').text = str(row.get('rerun', ''))
    for key, value in counts.items():
        suite.set(key, str(value))
    write_atomic(path, ET.tostring(suite, encoding='unicode', xml_declaration=True) + '\n')


def _append_session(out_dir: str, spec, session: dict) -> None:
    path = os.path.join(out_dir, 'campaign.json')
    meta = {'name': spec.name, 'description': spec.description, 'runs': spec.runs,
            'seed': spec.seed, 'sampling': spec.sampling, 'base': spec.raw.get('base'),
            'criteria': spec.criteria, 'dispersed': [d.path for d in spec.dispersions],
            'columns': spec.columns(distinct=True), 'out': out_dir, 'sessions': []}
    if os.path.exists(path):
        with open(path, encoding='utf-8') as handle:
            meta['sessions'] = json.load(handle).get('sessions', [])
    meta['sessions'].append(session)
    write_atomic(path, json.dumps(meta, indent=2))


def main(argv=None) -> int:
    from rlv_sil.sil_command import cli_main
    return cli_main('campaign', parse_args, run, argv)

if __name__ == '__main__':
    sys.exit(main())
