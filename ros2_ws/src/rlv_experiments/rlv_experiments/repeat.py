"""``scripts/repeat.sh``: N consecutive short lockstep runs, each recorded losslessly.

Each run goes through ``rlv_sil.engines`` (the graph engine) into ``OUT/run_NNN``; a run
passes when it completes and the recording holds exactly what was published
on every counted topic (``rlv_analysis.run_data.published_and_recorded``).
Lockstep runs of one scenario must also share one state digest. Prints one
line per run and the count; exit 0 when every run passed, 1 otherwise.
A run's directory is deleted once it passed unless ``--keep``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys

from rlv_sil import engines
from rlv_sil import scenario as scenarios


def check_run(outcome) -> tuple[bool, str, str | None]:
    """(passed, one-line verdict, state digest) of one run's outcome."""
    from rlv_recording.run_layout import RunDataError

    from rlv_analysis.run_data import published_and_recorded
    if outcome.failure is not None:
        return False, f'failed: {outcome.failure}', None
    try:
        counts = published_and_recorded(outcome.run_dir)
    except RunDataError as error:
        return False, f'unreadable: {error}', None
    lost = {topic: published - recorded for topic, (published, recorded) in counts.items()
            if published != recorded}
    total = sum(recorded for _, recorded in counts.values())
    digest = outcome.summary['state_digest_sha256']
    if lost:
        return False, f'recorded != published: {lost}', digest
    return True, f'{total} messages on {len(counts)} topics, recorded = published', digest


def repeat(runs: int, duration_s: float, out_dir: str, scenario_name: str = 'case2',
           keep: bool = False, log=print) -> dict:
    scenario = scenarios.apply_overrides(scenarios.load_scenario(scenario_name),
                                         duration_s=duration_s, mode='lockstep')
    results, digests = [], set()
    for index in range(runs):
        run_dir = os.path.join(out_dir, f'run_{index:03d}')
        outcome = engines.fly_scenario(scenario, run_dir, report=False)
        passed, verdict, digest = check_run(outcome)
        if digest is not None:
            digests.add(digest)
        results.append({'run': index, 'passed': passed, 'verdict': verdict, 'digest': digest,
                        'wall_s': outcome.wall_s})
        log(f'repeat: run {index + 1}/{runs} {"ok" if passed else "FAILED"} '
            f'({outcome.wall_s:.1f} s): {verdict}')
        if passed and not keep:
            shutil.rmtree(run_dir, ignore_errors=True)
    passed = sum(result['passed'] for result in results)
    summary = {'runs': runs, 'passed': passed, 'duration_s': duration_s,
               'scenario': scenario.name, 'distinct_state_digests': sorted(digests),
               'results': results}
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, 'repeat.json'), 'w', encoding='utf-8') as handle:
        json.dump(summary, handle, indent=1)
    return summary


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='scripts/repeat.sh', description=__doc__.split('\n')[0])
    parser.add_argument('--runs', type=int, default=100, help='number of runs (default 100)')
    parser.add_argument('--duration', type=float, default=5.0, metavar='S',
                        help='simulated seconds per run (default 5)')
    parser.add_argument('--scenario', default='case2', help='scenario name or file (case2)')
    parser.add_argument('--out', metavar='DIR', help='directory (default runs/repeat-<UTC>)')
    parser.add_argument('--keep', action='store_true', help='keep the runs that passed')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.runs < 1 or not args.duration > 0:
        parser.error('--runs and --duration must be positive')
    out_dir = args.out or engines.default_run_dir('repeat')
    summary = engines.or_usage_error('repeat', lambda: repeat(args.runs, args.duration, out_dir,
                                                      args.scenario, args.keep))
    digests = summary['distinct_state_digests']
    print(f'repeat: {summary["passed"]}/{summary["runs"]} runs of {args.duration:g} s with '
          f'recorded = published on every counted topic; {len(digests)} distinct state '
          f'digest(s) -> {out_dir}')
    return 0 if summary['passed'] == summary['runs'] and len(digests) == 1 else 1


if __name__ == '__main__':
    sys.exit(main())
