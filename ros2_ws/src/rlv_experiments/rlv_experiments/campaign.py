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

This module is the command line (``parse_args``, ``main``); the rest lives beside it:
``campaign_spec`` (the spec), ``campaign_cluster`` (local, tcp, TLS), ``campaign_tasks``
(the run on a worker), ``campaign_run`` (the orchestration on the client) and
``campaign_outputs`` (rows, parquet, campaign.json, report, JUnit, progress); docs/design.md §10.

Exit codes: 0 every run completed (passed or not); 1 an infrastructure
failure (a run without a result) or a confirmation whose digest differs from the
direct one; 2 a bad spec or usage, or campaigns that cannot be paired; 3 the pass rate is
below ``--fail-under``; 4 worse than ``--baseline`` (or ``--compare``: the candidate
worse than the baseline); 130 interrupted (rows so far kept, ``--resume`` goes on).
"""

from __future__ import annotations

import argparse
import os
import sys

from rlv_common.exit_codes import EXIT_FAIL_UNDER, EXIT_OK
from rlv_common.params import ConfigurationError
from rlv_experiments import campaign_spec
from rlv_experiments.campaign_cluster import scheduler_problem
from rlv_experiments.campaign_outputs import compare_with_baseline
from rlv_experiments.campaign_run import run_campaign
from rlv_sil.engines import ENGINES
from rlv_sil.sil_command import cli_main


def _parser() -> argparse.ArgumentParser:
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
    return parser


def parse_args(argv):
    """The options, checked together before any spec is read or any connection made."""
    parser = _parser()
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


def main(argv=None) -> int:
    return cli_main('campaign', parse_args, run, argv)


if __name__ == '__main__':
    sys.exit(main())
