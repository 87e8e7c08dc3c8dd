"""``scripts/reproduce.sh``: the paper's simulation section, reproduced through the graph.

Runs, one after the other, each through the SIL runner (plant, guidance,
controller and recorder as separate processes; ``--engine direct``: the direct engine,
the same recorded states in one process):

- ``case1``        ABFTSMC, no torque limit (paper Case 1)
- ``case1_bosmc``  BOSMC baseline on the same plant (the chattering comparison)
- ``case1c``       ABFTSMC with the reference limit applied by clipping at the plant
- ``case2``        CABFTSMC with the limit (paper Case 2, the reference scenario)
- ``case2_long``   Case 2 on the 60 s profile with three bank reversals
- ``paper_case1``, ``paper_case1c``, ``paper_case2``, ``paper_case2_long``: the same with the
  paper preset (every addition of the bench off; BOSMC has none)
- a sensitivity sweep of Case 2 (torque limit, with the law informed of it and, as
  separate rows, still designing for the reference limit; inertia error) and an
  outer-gain check of Case 1c (unless ``--skip-sweep``)

then reads every recorded MCAP (:func:`rlv_analysis.run_record.load_run`), evaluates
the paper's claims (docs/design.md §8 (Paper claims)) and writes OUT/README.md,
OUT/results.json and OUT/figures/*.png.

This is the reproduction's driver: it plans (``rlv_analysis.reproduction.plan``), records
through the SIL engines (``rlv_sil.engines``), and hands the results to the analysis (claims,
figures, the report in ``rlv_analysis.reproduction``). A run that fails outside the control
loop (a peer lost, a start-up timeout) is recorded again, up to ``RETRIES`` times; a plant
validity abort is a result and is kept. With ``--reuse``, a run directory that already
holds a recording is read, not run again.

Exit codes: 0 report written (whatever the claims' verdicts); 1 a run could not
be recorded or read; 2 bad usage; 130 interrupted.
"""

from __future__ import annotations

import argparse
import datetime
import functools
import json
import os
import shutil
import sys
import time

from rlv_recording.run_layout import RunDataError, find_mcap

from rlv_analysis.reproduction import claims as claims_mod
from rlv_analysis.reproduction import figures, render
from rlv_analysis.reproduction.plan import GAIN_GROUPS, RunSpec, plan_runs
from rlv_analysis.reproduction.results import RunResult, collect, load_record
from rlv_common.exit_codes import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE
from rlv_common.params import ConfigurationError
from rlv_sil import engines
from rlv_sil import scenario as scenarios
from rlv_sil.engines import ENGINES

DEFAULT_OUT = 'reproduction'
RETRIES = 2                       # a run failing outside the control loop is run again
RESULT_FAILURE = 'plant state invalid'   # the plant stopped on a validity limit: a result
SAVED_OUTCOME = 'reproduce_run.json'




class RunFailed(RuntimeError):
    """A case run that could not be recorded or read: no report without it."""


def is_result(exit_code, failure) -> bool:
    """True for a completed run or a plant validity abort (nothing to repeat)."""
    return exit_code in (0, None) or RESULT_FAILURE in (failure or '')


def saved_outcome(run_dir: str) -> dict | None:
    """The outcome saved beside a reusable recording; None: record the run (again)."""
    try:
        find_mcap(run_dir)
    except RunDataError:
        return None
    try:
        with open(os.path.join(run_dir, SAVED_OUTCOME), encoding='utf-8') as handle:
            saved = json.load(handle)
    except (OSError, ValueError):
        saved = {}
    if not isinstance(saved, dict):
        saved = {}
    if not is_result(saved.get('exit_code'), saved.get('failure')):
        shutil.rmtree(run_dir)    # failed outside the control loop: record it again
        return None
    return saved


def set_aside(run_dir: str, attempt: int) -> None:
    aside = f'{run_dir}.failed-{attempt}'
    if os.path.isdir(run_dir):
        if os.path.exists(aside):
            shutil.rmtree(aside)
        os.replace(run_dir, aside)


def call_runner(run_scenario, spec: RunSpec, run_dir: str, log_path: str):
    """One attempt; exit code 130 (the runner was interrupted) stops everything."""
    outcome = run_scenario(spec.base, run_dir, duration_s=float(spec.duration_s),
                           plant=dict(spec.plant), controller_gains=dict(spec.controller_gains),
                           law_torque_limit_Nm=spec.law_torque_limit_Nm, preset=spec.preset,
                           log_path=log_path)
    if outcome.exit_code == EXIT_INTERRUPTED:
        raise KeyboardInterrupt
    return outcome


def record_run(run_scenario, result: RunResult, log_path: str) -> None:
    """Run the spec, repeating a failure outside the control loop; save the outcome."""
    spec, run_dir = result.spec, result.run_dir
    for attempt in range(1 + RETRIES):
        outcome = call_runner(run_scenario, spec, run_dir, log_path)
        result.exit_code, result.wall_s = outcome.exit_code, outcome.wall_s
        result.failure = (outcome.failure or '').split(' (logs in ')[0].strip() or None
        if is_result(result.exit_code, result.failure) or attempt == RETRIES:
            break
        result.retried_after = result.failure
        print(f'reproduce:     {spec.key} failed outside the control loop '
              f'({result.failure}); recording it again', flush=True)
        set_aside(run_dir, attempt + 1)
    if os.path.isdir(run_dir):
        with open(os.path.join(run_dir, SAVED_OUTCOME), 'w', encoding='utf-8') as handle:
            json.dump({'request': result.request, 'exit_code': result.exit_code,
                       'wall_s': result.wall_s, 'failure': result.failure,
                       'retried_after': result.retried_after}, handle, indent=2)


def run_one(run_scenario, spec: RunSpec, work_dir: str, reuse: bool) -> RunResult:
    run_dir = os.path.join(work_dir, spec.key)
    log_path = os.path.join(work_dir, f'{spec.key}.sil.log')
    result = RunResult(spec=spec, run_dir=run_dir, request=spec.request(run_dir, log_path))
    saved = saved_outcome(run_dir) if reuse else None
    if saved is not None:
        result.reused = True
        result.exit_code, result.wall_s = saved.get('exit_code'), saved.get('wall_s')
        result.failure = saved.get('failure')
        result.retried_after = saved.get('retried_after')
    else:
        record_run(run_scenario, result, log_path)
    load_record(result)
    return result


def state_text(result: RunResult) -> str:
    state = ('reused' if result.reused else
             f'exit {result.exit_code}, {result.wall_s or 0.0:.1f} s wall')
    if result.failure:
        state += f'; sil: {result.failure}'
    return state


def execute_plan(specs: list[RunSpec], work_dir: str, reuse: bool,
                 run_scenario) -> tuple[dict[str, RunResult], list[str]]:
    """Record (or reuse) every distinct run, one after the other.

    Returns the results by key and the sweep points dropped for want of a readable
    recording; raises :class:`RunFailed` for an unreadable case run and
    KeyboardInterrupt when a run was interrupted.
    """
    unique = [s for s in specs if s.same_as is None]
    done: dict[str, RunResult] = {}
    dropped: list[str] = []
    for index, spec in enumerate(unique, 1):
        print(f'reproduce: [{index}/{len(unique)}] {spec.key}: {spec.title} '
              f'({spec.duration_s:g} s)', flush=True)
        result = run_one(run_scenario, spec, work_dir, reuse)
        print(f'reproduce:     {state_text(result)}', flush=True)
        if result.record is not None:
            done[spec.key] = result
            continue
        message = f'{spec.key}: cannot read the recording: {result.read_error}'
        if spec.group == 'case':
            raise RunFailed(message)
        print(f'reproduce: error: {message}', file=sys.stderr, flush=True)
        dropped.append(f'{spec.key} ({result.failure or result.read_error})')
    return done, dropped




def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog='scripts/reproduce.sh',
        description="Reproduce the paper's simulation section through the SIL graph: Case 1 "
                    '(ABFTSMC), BOSMC, Case 1c, Case 2 (CABFTSMC), Case 2 on the long profile '
                    'and a sensitivity sweep, one run after the other; then a Markdown report '
                    'with figures and a claims table.')
    parser.add_argument('--out', metavar='DIR', default=DEFAULT_OUT,
                        help=f'report directory (default: ./{DEFAULT_OUT}/)')
    parser.add_argument('--work-dir', metavar='DIR',
                        help='where the runs are recorded (default: OUT/runs/reproduce-<UTC>/)')
    parser.add_argument('--quick', action='store_true',
                        help='short runs (10 s cases, 16 s long profile) and fewer sweep points')
    parser.add_argument('--skip-sweep', action='store_true',
                        help='no sensitivity sweep and no Case 1c gain check')
    parser.add_argument('--reuse', action='store_true',
                        help='keep runs already recorded in --work-dir (re-report only)')
    parser.add_argument('--engine', choices=ENGINES, default='graph',
                        help='graph (default): each run through the four node processes; '
                             "direct: the plant node's stepper and the law in one process, "
                             'the same recorded states bit for bit, many times faster')
    args = parser.parse_args(argv)
    if args.reuse and not args.work_dir:
        parser.error('--reuse needs --work-dir')
    args.argv = list(argv)
    return args


def directories(args, now: datetime.datetime) -> tuple[str, str]:
    out_dir = os.path.abspath(args.out)
    work_dir = os.path.abspath(args.work_dir or os.path.join(
        out_dir, 'runs', f'reproduce-{now.strftime("%Y%m%dT%H%M%SZ")}'))
    return out_dir, work_dir


def record_all(args, specs, work_dir: str, run_scenario):
    """(done, dropped), or an exit code when the runs cannot all be had."""
    try:
        return execute_plan(specs, work_dir, args.reuse, run_scenario)
    except KeyboardInterrupt:
        print('reproduce: interrupted', file=sys.stderr)
        return EXIT_INTERRUPTED
    except RunFailed as error:
        print(f'reproduce: error: {error}', file=sys.stderr)
        return EXIT_FAILED
    except ConfigurationError as error:
        print(f'reproduce: error: {error}', file=sys.stderr)
        return EXIT_USAGE


def build_report(args, specs, out_dir, work_dir, done, dropped, started, t0) -> render.Report:
    runs, sweeps = collect(specs, done)
    claims = claims_mod.evaluate_claims(runs, {preset: sweeps.get(group, [])
                                               for preset, group in GAIN_GROUPS.items()})
    rows = {group: render.sweep_rows(members) for group, members in sweeps.items()}
    written = figures.write_figures(runs, sweeps, os.path.join(out_dir, 'figures'))
    return render.Report(argv=args.argv, quick=args.quick, engine=args.engine,
                         out_dir=out_dir, work_dir=work_dir,
                         results=list(done.values()), runs=runs, sweeps=sweeps, claims=claims,
                         rows=rows, figures=written, dropped=dropped, started=started,
                         total_s=time.monotonic() - t0,
                         conditions=render.evaluate_conditions(runs))


def run_scenario(base: str, run_dir: str, *, duration_s: float, plant: dict,
                 controller_gains: dict, law_torque_limit_Nm: float | None, log_path: str,
                 preset: str = 'bench', engine: str = 'graph'):
    """One reproduction run: ``base`` with overrides, through the four-process graph or
    the direct engine (``rlv_sil.engines.ENGINES``)."""
    scenario = scenarios.apply_overrides(
        scenarios.load_scenario(base), duration_s=duration_s, plant=plant,
        controller_gains=controller_gains, preset=preset,
        law_torque_limit='plant' if law_torque_limit_Nm is None else law_torque_limit_Nm)
    with open(log_path, 'w', encoding='utf-8') as log:
        def write(line: str) -> None:
            log.write(line + '\n')
            log.flush()
        outcome = engines.fly_scenario(
            scenario, run_dir, engine=engine, report=False, log=write,
            on_start=lambda domain: write(f'ROS_DOMAIN_ID={domain}'))
        if outcome.failure:
            write(f'FAILED: {outcome.failure}')
    return outcome


def main(argv=None, run_scenario=run_scenario) -> int:
    """Plan, record through ``run_scenario`` (the SIL runner's API, a stand-in in tests),
    and report."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    now = datetime.datetime.now(datetime.timezone.utc)
    out_dir, work_dir = directories(args, now)
    t0 = time.monotonic()
    try:
        specs = plan_runs(args.quick, args.skip_sweep)
    except (OSError, KeyError, ValueError) as error:
        print(f'reproduce: error: cannot plan the runs: {error}', file=sys.stderr)
        return EXIT_USAGE
    os.makedirs(work_dir, exist_ok=True)
    unique = [s for s in specs if s.same_as is None]
    print(f'reproduce: {len(unique)} runs ({args.engine} engine) -> {work_dir}; '
          f'report -> {out_dir}', flush=True)
    recorded = record_all(args, specs, work_dir,
                          functools.partial(run_scenario, engine=args.engine))
    if isinstance(recorded, int):
        return recorded
    done, dropped = recorded
    report = build_report(args, specs, out_dir, work_dir, done, dropped,
                          now.strftime('%Y-%m-%d %H:%M:%S'), t0)
    render.write_report(report)
    print('\n'.join(claims_mod.claims_table(report.claims)), flush=True)
    print(f'reproduce: wrote {os.path.join(out_dir, "README.md")}, results.json and '
          f'{sum(len(v) for v in report.figures.values())} figures in {report.total_s:.0f} s',
          flush=True)
    return EXIT_OK
