"""A campaign's orchestration on the client: submit the runs, collect the rows, stop cleanly.

``run_campaign`` loads the spec, prepares the directory (``campaign_outputs``), starts the
cluster (``campaign_cluster``) and flies the runs (``Campaign.run``: one ``campaign_tasks``
task per run, an infrastructure failure once more, adaptive stopping on a prefix, Ctrl-C
through a Dask ``Event``), then the confirmations of a two-tier campaign, and returns the
exit code. Dask is imported where it is used (seconds): the CLI checks its options and the
spec first. docs/design.md §10, docs/campaigns.md.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import time

import yaml

from rlv_analysis.campaign_compare import UnpairedError, check_baseline
from rlv_analysis.campaign_report import write_campaign_report
from rlv_analysis.campaign_results import RESULT_STATUSES, RESULTS_FILE, wilson_interval
from rlv_common.exit_codes import EXIT_FAIL_UNDER, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK
from rlv_common.files import write_atomic
from rlv_common.params import ConfigurationError
from rlv_experiments import campaign_spec
from rlv_experiments.campaign_cluster import start_cluster
from rlv_experiments.campaign_outputs import (
    Progress,
    append_session,
    prepare,
    write_junit,
    write_results,
    write_row,
)
from rlv_experiments.campaign_sampling import sample, sample_columns
from rlv_experiments.campaign_tasks import prepare_direct_worker, run_task

INFRASTRUCTURE_RETRIES = 1             # a run the bench failed (not the controller) runs again
STOP_WAIT_S = 30.0                      # Ctrl-C: time for running graphs to stop and report
POLL_S = 0.25
RESULTS_EVERY_S = 10.0      # results.parquet during a campaign (always at its end)


class Campaign:
    def __init__(self, spec, out_dir: str, keep: str, rows: dict[int, dict],
                 engine: str = 'graph'):
        self.spec, self.out_dir, self.keep, self.rows = spec, out_dir, keep, rows
        self.engine = engine
        self.until_halfwidth: float | None = None    # adaptive stopping (--until-halfwidth)
        self.stopped_early: dict | None = None
        self.samples = sample(spec)
        self.scenario_texts: dict[int, str] = {}
        self.stop_event = f'rlv-campaign-stop-{os.getpid()}-{time.time_ns()}'
        self.results_written_s = -math.inf

    def run_dir(self, index: int, confirming: bool = False) -> str:
        return os.path.join(self.out_dir, 'confirm' if confirming else 'runs', f'{index:04d}')

    def halfwidth_reached(self) -> dict | None:
        """Over the first runs of the spec that all have a result (a prefix: the runs done
        stay the first ones), is the Wilson interval's half-width at most the target?"""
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
        write_row(self.out_dir, index, row)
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
               **sample_columns(self.spec, flown),
               **{k: v for k, v in fields.items() if k not in ('status', 'passed', 'effective')},
               'rerun': f'scripts/sil.sh --scenario '
                        f'{os.path.join(self.run_dir(index), "scenario.yaml")}'}
        write_row(self.out_dir, index, row)
        self.rows[index] = row
        self.refresh_results()

    def refresh_results(self) -> None:
        """results.parquet from the rows so far, at most every RESULTS_EVERY_S (rows/ holds
        each run the moment it ends; rewriting the table per run would grow as runs^2)."""
        now = time.monotonic()
        if now - self.results_written_s >= RESULTS_EVERY_S:
            write_results(self.out_dir, self.rows)
            self.results_written_s = now

    def counts(self) -> tuple[int, int, int]:
        results = [row for row in self.rows.values() if row['status'] in RESULT_STATUSES]
        passed = sum(1 for row in results if row['passed'])
        return len(results), passed, len(results) - passed

    def run(self, client, progress: Progress, confirm: list[int] | None = None) -> bool:
        """Submit every unfinished run (``confirm``: those runs through the graph, into
        DIR/confirm/); True when it was interrupted."""
        flight = Flight(self, client, confirm)
        flight.refill()
        interrupted, stop_deadline = False, None
        # Ctrl-C / SIGTERM only set a flag: a KeyboardInterrupt raised inside a Dask
        # callback would be swallowed there, and the campaign would run on.
        signals = []
        previous = {sig: signal.signal(sig, lambda signum, _frame: signals.append(signum))
                    for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            while flight.futures:
                flight.collect(signals)
                if flight.window is not None and self.stopped_early is None:
                    self._stop_early_if_reached(flight)
                if not signals:
                    flight.refill()
                progress.update(*flight.tally(), min(len(flight.futures), flight.threads),
                                flight.new_done)
                if signals and not interrupted:
                    interrupted = True
                    stop_deadline = flight.stop()
                if stop_deadline is not None and time.monotonic() > stop_deadline:
                    client.cancel(list(flight.futures))
                    break
                time.sleep(POLL_S)
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
        progress.update(*flight.tally(), 0, flight.new_done, final=True)
        return interrupted

    def _stop_early_if_reached(self, flight: Flight) -> None:
        self.stopped_early = self.halfwidth_reached()
        if self.stopped_early is not None:
            flight.queue.clear()
            print(f"\ncampaign: stopping early: the pass rate's 95 % interval "
                  f"half-width is {self.stopped_early['halfwidth']:.3f} <= "
                  f"{self.until_halfwidth:g} after {self.stopped_early['runs']} "
                  f'runs; the runs under way finish', file=sys.stderr, flush=True)


class Flight:
    """One pass of ``Campaign.run``: the runs to fly (the unfinished ones, or the runs to
    confirm through the graph), their futures and attempts, and what is queued."""

    def __init__(self, campaign: Campaign, client, confirm: list[int] | None):
        self.campaign, self.client = campaign, client
        self.confirming = confirm is not None
        self.todo = confirm if self.confirming else [
            i for i in range(campaign.spec.runs)
            if campaign.rows.get(i, {}).get('status') not in RESULT_STATUSES]
        self.engine = 'graph' if self.confirming else campaign.engine
        self.futures: dict = {}
        self.attempts: dict[int, int] = {}
        self.threads = max(1, sum(client.nthreads().values()))
        self.queue = list(self.todo)
        # Adaptive stopping submits in order, a few ahead: what is done is a prefix.
        self.window = (self.threads + 1 if campaign.until_halfwidth is not None
                       and not self.confirming else None)
        self.new_done = 0

    def tally(self) -> tuple[int, int, int]:
        """(runs with a result, passed, failed) of this pass."""
        if not self.confirming:
            return self.campaign.counts()
        rows = [self.campaign.rows[i] for i in self.todo
                if self.campaign.rows[i].get('confirm.status') in RESULT_STATUSES]
        passed = sum(1 for row in rows if row['confirm.passed'])
        return len(rows), passed, len(rows) - passed

    def submit(self, index: int) -> None:
        campaign = self.campaign
        self.attempts[index] = self.attempts.get(index, 0) + 1
        task = {'run_dir': os.path.abspath(campaign.run_dir(index, self.confirming)),
                'scenario_yaml': campaign.scenario_yaml(index),
                'criteria': campaign.spec.criteria, 'sample': campaign.samples[index],
                'keep_recordings': campaign.keep, 'stop_event': campaign.stop_event,
                'engine': self.engine}
        phase = 'confirm' if self.confirming else 'run'
        key = f'{campaign.stop_event}-{phase}-{index:04d}-{self.attempts[index]}'
        self.futures[self.client.submit(run_task, task, pure=False, key=key)] = index

    def refill(self) -> None:
        while self.queue and (self.window is None or len(self.futures) < self.window):
            self.submit(self.queue.pop(0))

    def collect(self, signals: list) -> None:
        """Record every finished run; one without a result flies once more (not once a
        stop was asked for)."""
        from distributed.client import FutureCancelledError
        for future in [f for f in self.futures if f.done()]:
            index = self.futures.pop(future)
            try:
                fields = future.result()
            except FutureCancelledError:
                continue
            except Exception as error:  # noqa: BLE001 - e.g. KilledWorker
                fields = {'status': 'infrastructure', 'passed': False,
                          'failure': f'{type(error).__name__}: {error}'.splitlines()[0]}
            if fields['status'] == 'interrupted':
                continue
            fields['attempts'] = self.attempts[index]
            if self.confirming:
                self.campaign.record_confirmation(index, fields)
            else:
                self.campaign.record(index, fields)
            if (fields['status'] == 'infrastructure' and not signals
                    and self.attempts[index] <= INFRASTRUCTURE_RETRIES):
                print(f'\ncampaign: run {index}: no result ({fields["failure"]}); '
                      f'running it again', file=sys.stderr, flush=True)
                self.submit(index)
                continue
            self.new_done += 1

    def stop(self) -> float:
        """Ctrl-C: nothing more is submitted, the running tasks are told to stop their
        graphs, the queued ones cancelled; the deadline after which all are cancelled."""
        from distributed import Event
        self.queue.clear()
        print('\ncampaign: stopping: running graphs are stopped, results so far '
              'kept (--resume goes on)', file=sys.stderr, flush=True)
        Event(self.campaign.stop_event, client=self.client).set()
        deadline = time.monotonic() + STOP_WAIT_S
        self.client.cancel([f for f in self.futures if f.status == 'pending'])
        return deadline


# ------------------------------------------------------------ one session
def run_campaign(args) -> int:
    """Fly the spec's runs (``args``: the parsed options of ``campaign.parse_args``), write
    the table, the session and the report; the exit code."""
    spec = campaign_spec.load_spec(args.spec, args.runs)
    if args.baseline:
        _check_baseline(spec, args.baseline)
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
    session = {'cluster_start_s': time.monotonic() - started,
               'workers': len(client.nthreads())}
    previous = campaign.counts()[0]
    print(f'campaign: {spec.name}: {spec.runs} runs ({spec.runs - previous} to do) -> {out_dir} '
          f'on {args.scheduler or "a local cluster (127.0.0.1)"}, {_workers_text(session)}, '
          f'{sum(client.nthreads().values())} '
          f'{"graphs" if args.engine == "graph" else "runs"} at a time', flush=True)
    try:
        session.update(_fly(campaign, client, args, started))
    finally:
        close()
    session = {'runs_done': campaign.counts()[0] - previous, 'wall_s': session['wall_s'],
               'engine': args.engine, 'confirm_wall_s': session['confirm_wall_s'],
               'stopped_early': campaign.stopped_early,
               'cluster_start_s': session['cluster_start_s'], 'workers': session['workers'],
               'scheduler': args.scheduler or 'local', 'interrupted': session['interrupted'],
               'finished_utc': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())}
    append_session(out_dir, spec, session)
    write_results(out_dir, campaign.rows)
    return _verdict(args, campaign, session, write_campaign_report(out_dir))


def _check_baseline(spec, baseline: str) -> None:
    """--baseline: the candidate's samples against the baseline's rows, before any run."""
    samples = sample(spec)
    try:
        check_baseline(baseline, spec.columns(distinct=True), {
            index: sample_columns(spec, values)
            for index, values in enumerate(samples)})
    except (UnpairedError, OSError) as error:
        raise ConfigurationError(f'--baseline: {error}') from None


def _workers_text(session: dict) -> str:
    return f'{session["workers"]} worker{"" if session["workers"] == 1 else "s"}'


def _fly(campaign: Campaign, client, args, started: float) -> dict:
    """The runs, then (``--confirm``) the confirmations: wall times and interrupted."""
    confirm_s = 0.0
    interrupted = campaign.run(client, Progress(campaign.spec.runs))
    wall_s = time.monotonic() - started     # to the last result: closing is not the runs'
    if args.confirm is not None and not interrupted:
        confirm = campaign.to_confirm(args.confirm)
        print(f'campaign: confirming {len(confirm)} runs through the graph', flush=True)
        interrupted = campaign.run(client, Progress(len(confirm)), confirm=confirm)
        confirm_s = time.monotonic() - started - wall_s
    return {'wall_s': wall_s, 'confirm_wall_s': confirm_s, 'interrupted': interrupted}


def _verdict(args, campaign: Campaign, session: dict, report: str) -> int:
    """The session's summary lines and the exit code (docs/campaigns.md, exit codes)."""
    spec, out_dir, wall_s = campaign.spec, campaign.out_dir, session['wall_s']
    done, passed, _ = campaign.counts()
    rate = passed / done if done else 0.0
    per_hour = session['runs_done'] * 3600.0 / wall_s if wall_s > 0 else 0.0
    print(f'campaign: {done}/{spec.runs} runs with a result, pass rate {rate:.3f}; this session '
          f'{session["runs_done"]} runs in {wall_s:.1f} s ({per_hour:.0f} runs/hour, '
          f'{_workers_text(session)}); report {report}', flush=True)
    results_path = os.path.join(out_dir, RESULTS_FILE)
    confirmed = [row for row in campaign.rows.values() if 'confirm.digest_equal' in row]
    equal = sum(1 for row in confirmed if row['confirm.digest_equal'])
    if confirmed:
        print(f'campaign: confirmed through the graph: {equal} of {len(confirmed)} digests '
              f'equal the direct ones', flush=True)
    if session['interrupted']:
        return EXIT_INTERRUPTED
    if confirmed and equal < len(confirmed):
        print('campaign: the graph and the direct engine disagree on '
              f'{len(confirmed) - equal} runs (confirm.digest_equal false in '
              f'{results_path})', file=sys.stderr)
        return EXIT_FAILED
    # Stopped early: the runs submitted are the ones the campaign has to give results for.
    expected = spec.runs if campaign.stopped_early is None else 1 + max(campaign.rows)
    if args.junit:
        write_junit(args.junit, spec, campaign.rows)
    if done < expected:
        print(f'campaign: {expected - done} runs without a result (infrastructure failure); '
              f'see the failure column of {results_path}; --resume redoes them',
              file=sys.stderr)
        return EXIT_FAILED
    if args.fail_under is not None and rate < args.fail_under:
        print(f'campaign: pass rate {rate:.3f} is below --fail-under {args.fail_under:g}',
              file=sys.stderr)
        return EXIT_FAIL_UNDER
    return EXIT_OK
