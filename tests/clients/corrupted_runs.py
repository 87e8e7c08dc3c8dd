"""Damaged copies of a recorded run through the commands, as a user runs them; the outcomes
tallied (docs/reliability.md, "Bad input files").

    python tests/clients/corrupted_runs.py bitflips RUN_DIR --copies 40 --seed 42
        issue 42's measurement: N copies, 1-16 bits flipped at random inside the bag's data
        section, each fed to scripts/report.sh and scripts/compare.sh --baseline RUN_DIR
    python tests/clients/corrupted_runs.py long RUN_DIR --cases 300 --seed 7
        every kind of damage (truncation, bit flips in each region of the MCAP, an empty or
        random file, damaged metadata.yaml / settings.json / summary.json)

A case is, per command: ``clear`` (exit 1 or 2 with one line on stderr), ``analysed`` (exit 0,
or compare's verdict "outside tolerance", from a damaged bag: nothing said), ``success`` (the
same from a damaged run file the command may read past),
``traceback``, or ``other`` (anything else: several lines, another exit code, a hang). Also
counted: a changed input file, a file written outside the copy. Copies go to --work (a fresh
temporary directory by default) and are removed unless --keep.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time

TESTS = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, TESTS)

from bag_corruption import (  # noqa: E402
    bag_file,
    copy_run,
    data_section_end,
    flip_bits,
    mcap_regions,
    tree_digest,
)

REPO = os.path.dirname(TESTS)
CASE_TIMEOUT_S = 120
RUN_FILES = ('metadata.yaml', 'settings.json', 'summary.json')
BIT_FLIP_REGIONS = ('header', 'chunk', 'chunk_records', 'message_index', 'metadata',
                    'data_end', 'schema', 'channel', 'chunk_index', 'statistics',
                    'metadata_index', 'summary_offset', 'footer')


def commands(copy: str, baseline: str) -> dict[str, list[str]]:
    return {'report': [os.path.join(REPO, 'scripts', 'report.sh'), copy],
            'compare': [os.path.join(REPO, 'scripts', 'compare.sh'), copy, '--baseline',
                        baseline, '--out', os.path.join(copy, 'compare')]}


# What scripts/preamble.sh's bootstrap may print before the command runs (another worktree
# sharing the venv left its requirements' stamp): not the command's output.
BOOTSTRAP_NOISE = ('bootstrap: ', "WARNING: Location 'file:")


def command_stderr(stderr: str) -> str:
    return '\n'.join(line for line in stderr.splitlines()
                     if line.strip() and not line.startswith(BOOTSTRAP_NOISE))


def classify(command: str, code: int | None, stderr: str, bag_damaged: bool) -> str:
    lines = stderr.splitlines()
    if 'Traceback (most recent call last)' in stderr:
        return 'traceback'
    if code == 0 or (command == 'compare' and code == 1
                     and lines and lines[0].startswith('compare: outside tolerance')):
        # A damaged settings.json, summary.json or metadata.yaml may be read past.
        return 'analysed' if bag_damaged else 'success'
    if code in (1, 2) and len(lines) == 1:
        return 'clear'
    return 'other'


def run_case(copy: str, baseline: str, env: dict, bag_damaged: bool) -> dict[str, dict]:
    results = {}
    for name, argv in commands(copy, baseline).items():
        try:
            done = subprocess.run(argv, capture_output=True, text=True, env=env,
                                  cwd=os.path.dirname(copy), timeout=CASE_TIMEOUT_S)
            code, stderr = done.returncode, command_stderr(done.stderr)
        except subprocess.TimeoutExpired:
            code, stderr = None, f'hang: no end within {CASE_TIMEOUT_S} s'
        results[name] = {'outcome': classify(name, code, stderr, bag_damaged), 'exit': code,
                         'stderr': stderr.strip().splitlines()[-3:]}
    return results


# ----------------------------------------------------------------- damages

def damage_bitflips(copy: str, rng: random.Random, max_bits: int) -> str:
    """1..max_bits bits flipped at random inside the data section (issue 42)."""
    path = bag_file(copy)
    with open(path, 'rb') as handle:
        data = handle.read()
    end = data_section_end(mcap_regions(data))
    count = rng.randint(1, max_bits)
    positions = rng.sample(range(8 * 8, 8 * end), count)     # after the magic
    regions = mcap_regions(data)
    touched = sorted({next(r.kind for r in regions if r.start <= p // 8 < r.end)
                      for p in positions})
    with open(path, 'wb') as handle:
        handle.write(flip_bits(data, positions))
    return f'{count} bits in {"+".join(touched)}'


def damage_any(copy: str, rng: random.Random) -> str:
    """One damage of any kind the long run tries."""
    path = bag_file(copy)
    with open(path, 'rb') as handle:
        data = handle.read()
    kind = rng.choice(('truncate', 'bitflip', 'bitflip', 'bitflip', 'empty', 'random',
                       *RUN_FILES))
    if kind == 'truncate':
        cut = rng.randrange(0, len(data))
        damaged = data[:cut]
        label = f'truncated at {cut}'
    elif kind == 'bitflip':
        region_kind = rng.choice(BIT_FLIP_REGIONS)
        spans = [r for r in mcap_regions(data) if r.kind == region_kind] or mcap_regions(data)
        span = rng.choice(spans)
        count = rng.randint(1, 16)
        bits = range(8 * span.start, 8 * span.end)
        damaged = flip_bits(data, rng.sample(bits, min(count, len(bits))))   # distinct bits
        label = f'{count} bits in {span.kind}'
    elif kind == 'empty':
        damaged, label = b'', 'empty bag'
    elif kind == 'random':
        damaged = rng.randbytes(rng.randrange(1, 4096))
        label = 'random bytes'
    else:
        target = (os.path.join(copy, 'bag', kind) if kind == 'metadata.yaml'
                  else os.path.join(copy, kind))
        with open(target, 'rb') as handle:
            text = handle.read()
        cut = rng.randrange(0, len(text) + 1)
        changed = bytearray(text[:cut])
        for _ in range(rng.randint(0, 8)):
            if changed:
                changed[rng.randrange(len(changed))] = rng.randrange(256)
        with open(target, 'wb') as handle:
            handle.write(bytes(changed))
        return f'{kind} cut at {cut} and bytes changed'
    with open(path, 'wb') as handle:
        handle.write(damaged)
    return label


# ----------------------------------------------------------------- driver

def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('mode', choices=('bitflips', 'long'))
    parser.add_argument('run_dir', help='an intact recorded run (the baseline too)')
    parser.add_argument('--copies', '--cases', type=int, default=40, dest='cases')
    parser.add_argument('--max-bits', type=int, default=16)
    parser.add_argument('--seed', type=int, default=42)
    parser.add_argument('--work', help='where the copies go (default: a temporary directory)')
    parser.add_argument('--keep', action='store_true', help='keep the copies')
    parser.add_argument('--json', help='write every case and the tally to this file')
    args = parser.parse_args(argv)
    baseline = os.path.abspath(args.run_dir)
    rng = random.Random(args.seed)
    work = args.work or tempfile.mkdtemp(prefix='rlv_corrupted_')
    os.makedirs(work, exist_ok=True)
    env = {**os.environ, 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'MPLBACKEND': 'Agg'}
    baseline_before = tree_digest(baseline)
    tally = collections.Counter()
    cases = []
    started = time.monotonic()
    for index in range(args.cases):
        copy = copy_run(baseline, os.path.join(work, f'case{index:05d}'))
        label = (damage_bitflips(copy, rng, args.max_bits) if args.mode == 'bitflips'
                 else damage_any(copy, rng))
        inputs = tree_digest(copy)
        around = set(os.listdir(work))
        results = run_case(copy, baseline, env, bag_damaged=not label.startswith(RUN_FILES))
        after = tree_digest(copy)
        # summary.json is the report's output too: rewritten only by a report that succeeds.
        reported = results['report']['exit'] == 0
        changed = sorted(name for name, digest in inputs.items() if after.get(name) != digest
                         and not (reported and name == 'summary.json'))
        outside = sorted(set(os.listdir(work)) - around)
        worst = max((r['outcome'] for r in results.values()),
                    key=('success', 'clear', 'analysed', 'other', 'traceback').index)
        for name, result in results.items():
            tally[f'{name}:{result["outcome"]}'] += 1
        tally[f'copy:{worst}'] += 1
        tally['changed input'] += bool(changed)
        tally['written outside'] += bool(outside)
        cases.append({'case': index, 'damage': label, 'results': results,
                      'changed_inputs': changed, 'written_outside': outside})
        print(f'{index:5d} {label:40s} ' + ' '.join(
            f'{name}={r["outcome"]}({r["exit"]})' for name, r in results.items()), flush=True)
        if not args.keep:
            shutil.rmtree(copy)
    wall_s = time.monotonic() - started
    baseline_changed = tree_digest(baseline) != baseline_before
    print(f'{args.cases} cases ({args.mode}, seed {args.seed}) in {wall_s:.0f} s; '
          f'baseline changed: {baseline_changed}')
    for key in sorted(tally):
        print(f'  {key}: {tally[key]}')
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as handle:
            json.dump({'mode': args.mode, 'seed': args.seed, 'cases': cases,
                       'tally': dict(tally), 'wall_s': wall_s,
                       'baseline_changed': baseline_changed}, handle, indent=1)
    if not args.keep and not args.work:
        shutil.rmtree(work)
    bad = sum(tally[f'copy:{outcome}'] for outcome in ('analysed', 'other', 'traceback'))
    return 1 if bad or tally['changed input'] or tally['written outside'] or baseline_changed \
        else 0


if __name__ == '__main__':
    sys.exit(main())
