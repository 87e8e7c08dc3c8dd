"""``scripts/reproduce.sh``: the paper's simulation section, reproduced through the graph.

Runs, one after the other, each through the SIL runner (plant, guidance,
controller and recorder as separate processes):

- ``case1``        ABFTSMC, no torque limit (paper Case 1)
- ``case1_bosmc``  BOSMC baseline on the same plant (the chattering comparison)
- ``case1c``       ABFTSMC with the reference limit applied by clipping at the plant
- ``case2``        CABFTSMC with the limit (paper Case 2, the reference scenario)
- ``case2_long``   Case 2 on the 60 s profile with three bank reversals
- a sensitivity sweep of Case 2 (torque limit, with the law informed of it and, as
  separate rows, still designing for the reference limit; inertia error) and an
  outer-gain check of Case 1c (unless ``--skip-sweep``)

then reads every recorded MCAP (:func:`rlv_analysis.run_record.load_run`), evaluates
the paper's claims (docs/design.md §8 (Paper claims)) and writes OUT/README.md,
OUT/results.json and OUT/figures/*.png.

The runner is injected: ``main(argv, run_scenario)`` takes the SIL runner's
``run_scenario`` callable (see :mod:`rlv_analysis.reproduction.execute`), which
rlv_sil provides; this package does not depend on rlv_sil.

Exit codes: 0 report written (whatever the claims' verdicts); 1 a run could not
be recorded or read; 2 bad usage; 130 interrupted.
"""

from __future__ import annotations

import argparse
import datetime
import os
import sys
import time

from rlv_analysis.reproduction import claims as claims_mod
from rlv_analysis.reproduction import execute, figures, render
from rlv_analysis.reproduction.plan import plan_runs
from rlv_common.exit_codes import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE
from rlv_common.params import ConfigurationError

DEFAULT_OUT = 'reproduction'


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
        return execute.execute_plan(specs, work_dir, args.reuse, run_scenario)
    except KeyboardInterrupt:
        print('reproduce: interrupted', file=sys.stderr)
        return EXIT_INTERRUPTED
    except execute.RunFailed as error:
        print(f'reproduce: error: {error}', file=sys.stderr)
        return EXIT_FAILED
    except ConfigurationError as error:
        print(f'reproduce: error: {error}', file=sys.stderr)
        return EXIT_USAGE


def build_report(args, specs, out_dir, work_dir, done, dropped, started, t0) -> render.Report:
    runs, sweeps = execute.collect(specs, done)
    claims = claims_mod.evaluate_claims(runs, sweeps.get('gains', []))
    rows = {group: render.sweep_rows(members) for group, members in sweeps.items()}
    written = figures.write_figures(runs, sweeps, os.path.join(out_dir, 'figures'))
    return render.Report(argv=args.argv, quick=args.quick, out_dir=out_dir, work_dir=work_dir,
                         results=list(done.values()), runs=runs, sweeps=sweeps, claims=claims,
                         rows=rows, figures=written, dropped=dropped, started=started,
                         total_s=time.monotonic() - t0)


def main(argv=None, run_scenario=None) -> int:
    """Plan, record through ``run_scenario`` (the SIL runner's API), and report."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if run_scenario is None:
        print('reproduce: error: no SIL runner given; run scripts/reproduce.sh (rlv_sil '
              'provides run_scenario)', file=sys.stderr)
        return EXIT_USAGE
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
    print(f'reproduce: {len(unique)} runs -> {work_dir}; report -> {out_dir}', flush=True)
    recorded = record_all(args, specs, work_dir, run_scenario)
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
