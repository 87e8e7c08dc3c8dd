"""``scripts/engine_bench.sh``: campaign throughput of the graph against the direct engine.

One measurement, both engines on the same machine and cluster size: the envelope spec
(20 s reference runs) as a campaign through the four-process graph, then in the direct
engine, each on a fresh local cluster of ``--workers`` processes, the pair repeated
``--pairs`` times; prints runs per hour of each and their ratio (the median of the
pairs). Speed figures live here, never in a timed test (docs/campaigns.md).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

DEFAULT_SPEC = os.path.join('campaigns', 'envelope.yaml')


def runs_per_hour(spec: str, engine: str, runs: int, workers: int, work: str) -> float:
    """One campaign of ``runs`` runs; runs per hour over its wall time (cluster start and
    report not counted: the campaign's own session figure)."""
    out = os.path.join(work, f'{engine}-{len(os.listdir(work))}')
    result = subprocess.run([sys.executable, '-m', 'rlv_experiments.campaign', spec, '--runs',
                             str(runs), '--workers', str(workers), '--engine', engine,
                             '--out', out], capture_output=True, text=True,
                            stdin=subprocess.DEVNULL)
    if result.returncode not in (0, 3):
        raise SystemExit(f'engine_bench: the {engine} campaign failed: '
                         f'{result.stderr.strip().splitlines()[-1:]}')
    with open(os.path.join(out, 'campaign.json'), encoding='utf-8') as handle:
        session = json.load(handle)['sessions'][-1]
    return session['runs_done'] * 3600.0 / session['wall_s']


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='scripts/engine_bench.sh', description=__doc__)
    parser.add_argument('--spec', default=DEFAULT_SPEC,
                        help='campaign spec (default: %(default)s)')
    parser.add_argument('--workers', type=int, default=os.cpu_count() or 1,
                        help='worker processes of each local cluster (default: the CPUs)')
    parser.add_argument('--graph-runs', type=int, default=8, help='runs per graph campaign')
    parser.add_argument('--direct-runs', type=int, default=40,
                        help='runs per direct campaign')
    parser.add_argument('--pairs', type=int, default=2, help='graph/direct pairs')
    args = parser.parse_args(argv)
    graph, direct = [], []
    with tempfile.TemporaryDirectory(prefix='rlv_engine_bench_') as work:
        for pair in range(args.pairs):
            graph.append(runs_per_hour(args.spec, 'graph', args.graph_runs, args.workers, work))
            direct.append(runs_per_hour(args.spec, 'direct', args.direct_runs, args.workers,
                                        work))
            print(f'engine_bench: pair {pair + 1}: graph {graph[-1]:.0f}, direct '
                  f'{direct[-1]:.0f} runs/hour ({direct[-1] / graph[-1]:.1f} x)', flush=True)
    ratios = [d / g for d, g in zip(direct, graph)]
    print(f'machine: {os.cpu_count()} cores, {args.workers} workers, spec {args.spec}')
    print(f'graph runs per hour (median of {args.pairs})      {statistics.median(graph):8.0f}')
    print(f'direct runs per hour (median of {args.pairs})     {statistics.median(direct):8.0f}')
    print(f'direct / graph, median of the pair ratios        {statistics.median(ratios):8.1f} x')
    print(f'targets: direct >= 10000 runs/hour '
          f'{"met" if statistics.median(direct) >= 10000 else "NOT met"}, direct >= 15 x graph '
          f'{"met" if statistics.median(ratios) >= 15 else "NOT met"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
