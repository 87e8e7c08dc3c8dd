"""What a campaign leaves: its directory, rows, table, sessions, report, JUnit and progress.

``DIR/campaign.yaml`` (what it was made from: ``--resume`` checks it), ``DIR/rows/NNNN.json``
(one per run, atomically), ``DIR/results.parquet`` (every row), ``DIR/campaign.json`` (spec
summary and sessions), the report (``rlv_analysis.campaign_report``), the paired verdict
against a baseline (``rlv_analysis.campaign_compare``), the JUnit file, and the live
progress on the terminal. docs/design.md §10, docs/campaigns.md.
"""

from __future__ import annotations

import json
import os
import sys
import time
import xml.etree.ElementTree as ET

import yaml

from rlv_analysis.campaign_compare import UnpairedError, compare_campaigns
from rlv_analysis.campaign_report import write_campaign_report
from rlv_analysis.campaign_results import (
    COMPARISON_FILE,
    RESULT_STATUSES,
    RESULTS_FILE,
    wilson_interval,
)
from rlv_common.exit_codes import EXIT_OK, EXIT_USAGE, EXIT_WORSE
from rlv_common.files import replaced_atomically, write_atomic
from rlv_common.owned_paths import PathRefused, check_owned_directory
from rlv_common.params import ConfigurationError
from rlv_experiments.campaign_spec import CampaignSpec

PLAIN_PROGRESS_EVERY_S = 10.0


# ------------------------------------------------------------ the campaign directory
def _identity(spec: CampaignSpec) -> dict:
    """What a campaign directory was made from; --resume requires the same."""
    return {'spec': spec.raw, 'runs': spec.runs, 'seed': spec.seed}


def prepare(spec: CampaignSpec, out_dir: str, resume: bool) -> dict[int, dict]:
    """Create or check the campaign directory; return the rows already there. A directory
    holding a link out of itself is refused (its runs and rows would be written there)."""
    try:
        check_owned_directory(out_dir, 'campaign directory')
    except PathRefused as error:
        raise ConfigurationError(str(error)) from None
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


def write_row(out_dir: str, index: int, row: dict) -> None:
    """DIR/rows/NNNN.json, written the moment the run ends."""
    write_atomic(os.path.join(out_dir, 'rows', f'{index:04d}.json'),
                 json.dumps(row, allow_nan=True))


def write_results(out_dir: str, rows: dict[int, dict]) -> str:
    """DIR/results.parquet from every row so far, replaced atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    ordered = [rows[index] for index in sorted(rows)]
    columns: list[str] = []
    for row in ordered:
        columns += [name for name in row if name not in columns]
    table = pa.table({name: pa.array([row.get(name) for row in ordered]) for name in columns})
    path = os.path.join(out_dir, RESULTS_FILE)
    with replaced_atomically(path) as temporary:
        pq.write_table(table, temporary)
    return path


def append_session(out_dir: str, spec: CampaignSpec, session: dict) -> None:
    """DIR/campaign.json: the spec's summary, with this session added to the earlier ones."""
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


def write_junit(path: str, spec: CampaignSpec, rows: dict[int, dict]) -> None:
    """One JUnit test case per run of the spec: a failed criterion (or a run the plant
    aborted) is a failure, a run without a result an error, a run not flown a skip."""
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


def compare_with_baseline(base_dir: str, candidate_dir: str, margin: float) -> int:
    """The paired verdict, printed and written into the candidate's campaign.md (its
    comparison.json); EXIT_WORSE, EXIT_OK, or EXIT_USAGE for unpaired campaigns."""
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


# ------------------------------------------------------------ on the terminal
class Progress:
    """A live bar on a terminal (rich), plain lines every 10 s in a pipe or CI; both with the
    pass rate so far and its Wilson 95 % interval."""

    def __init__(self, total: int, stream=sys.stdout):
        self.total, self.stream = total, stream
        self.started = time.monotonic()
        self.last_plain = -PLAIN_PROGRESS_EVERY_S
        self.bar = None
        if stream.isatty():
            self._start_bar(total, stream)

    def _start_bar(self, total: int, stream) -> None:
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
    if not judged:
        return 'pass rate --'
    low, high = wilson_interval(passed, judged)
    return f'pass rate {passed / judged:.2f} [{low:.2f}, {high:.2f}]'
