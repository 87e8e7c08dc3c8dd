"""A campaign's results table and its report ``DIR/campaign.md`` with figures.

Reads ``DIR/results.parquet`` (one row per run, ``campaign_results``) and
``DIR/campaign.json`` (spec summary and sessions), both written by
``rlv_experiments.campaign_outputs``; writes the pass rate
with its 95 % Wilson interval, histograms of the key metrics, each key metric
against each dispersed parameter with failures marked, the worst runs with
their rerun command, and the wall time and runs per hour. No ROS.
"""

from __future__ import annotations

import json
import os

import numpy as np

from rlv_analysis.campaign_compare import render_section
from rlv_analysis.campaign_results import (
    COMPARISON_FILE,
    KEY_METRICS,
    RESULT_STATUSES,
    column_values,
    failed_criteria,
    format_value,
    read_results,
    wilson_interval,
)
from rlv_analysis.campaign_sensitivity import edge_section, sensitivity_section, sobol_section
from rlv_analysis.report_figures import FIGURE_DPI, FigureQueue

WORST_RUNS = 5
FAILED_RUNS_LISTED = 200


def _histograms(plt, table, rows, failed, path):
    figure, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for axis, (name, label) in zip(axes.flat, KEY_METRICS.items()):
        values = column_values(table, name, rows)
        finite = values[np.isfinite(values)]
        failures = values[np.isfinite(values) & failed]
        bins = np.histogram_bin_edges(finite, bins=15) if finite.size else 10
        axis.hist(finite, bins=bins, color='tab:blue', label='all runs')
        if failures.size:
            axis.hist(failures, bins=bins, color='tab:red', label='failed')
        axis.set_xlabel(label, fontsize=8)
        axis.set_ylabel('runs', fontsize=8)
        axis.tick_params(labelsize=7)
    axes.flat[0].legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=FIGURE_DPI)
    plt.close(figure)


def _scatter(plt, table, rows, failed, parameter, path):
    x = column_values(table, parameter, rows)
    figure, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for axis, (name, label) in zip(axes.flat, KEY_METRICS.items()):
        y = column_values(table, name, rows)
        axis.scatter(x[~failed], y[~failed], s=12, color='tab:blue', label='passed')
        axis.scatter(x[failed], y[failed], s=28, marker='x', color='tab:red', label='failed')
        axis.set_xlabel(parameter, fontsize=8)
        axis.set_ylabel(label, fontsize=8)
        axis.tick_params(labelsize=7)
    axes.flat[0].legend(fontsize=7)
    figure.suptitle(f'key metrics against {parameter}', fontsize=10)
    figure.tight_layout()
    figure.savefig(path, dpi=FIGURE_DPI)
    plt.close(figure)


def write_campaign_report(out_dir: str) -> str:
    """Write DIR/campaign.md and DIR/figures/*.png; return the report's path."""
    with open(os.path.join(out_dir, 'campaign.json'), encoding='utf-8') as handle:
        meta = json.load(handle)
    table = read_results(out_dir)
    count = len(table.get('run', []))
    status = table.get('status', [])
    results = [i for i in range(count) if status[i] in RESULT_STATUSES]
    figures_dir = os.path.join(out_dir, 'figures')
    os.makedirs(figures_dir, exist_ok=True)
    lines = _result_section(meta, table, results)
    if results:
        lines += _figure_sections(meta, table, results, figures_dir)
        lines += _worst_runs_section(meta, table, results)
    lines += _failed_runs_section(meta, table, results)
    comparison_path = os.path.join(out_dir, COMPARISON_FILE)
    if os.path.exists(comparison_path):
        with open(comparison_path, encoding='utf-8') as handle:
            lines += render_section(json.load(handle))
    lines += _confirmed_section(table)
    infrastructure = [i for i in range(count) if status[i] == 'infrastructure']
    if infrastructure:
        lines += ['## Infrastructure failures', '']
        lines += [f"- run {table['run'][i]}: {table['failure'][i]}" for i in infrastructure]
        lines.append('')
    path = os.path.join(out_dir, 'campaign.md')
    with open(path, 'w', encoding='utf-8') as handle:
        handle.write('\n'.join(lines))
    return path


def _result_section(meta: dict, table: dict, results: list[int]) -> list[str]:
    """The title, what was flown and judged, and the result: pass rate, sessions, wall time."""
    status = table.get('status', [])
    passed = sum(1 for i in results if table['passed'][i])
    infrastructure = sum(1 for value in status if value == 'infrastructure')
    low, high = wilson_interval(passed, len(results))
    sessions = meta.get('sessions', [])
    wall_s = sum(s['wall_s'] for s in sessions)
    done = sum(s['runs_done'] for s in sessions)
    lines = [f"# Campaign {meta['name']}", '']
    if meta.get('description'):
        lines += [meta['description'], '']
    engines = sorted({s.get('engine', 'graph') for s in sessions})
    lines += [f"Base scenario `{meta['base']}`, {meta['runs']} runs, seed {meta['seed']}, "
              f"engine {' and '.join(engines)}, "
              f"sampling {meta['sampling']}; dispersed: "
              + ', '.join(f'`{p}`' for p in meta['dispersed']) + '.', '',
              'Criteria (all must hold for a pass): '
              + '; '.join(f'`{name}` {settings}' for name, settings in meta['criteria'].items())
              + '.', '', '## Result', '',
              f'- runs with a result: {len(results)} of {meta["runs"]} '
              f'({infrastructure} infrastructure failures, not counted)',
              f'- passed: {passed} of {len(results)}: pass rate '
              f'{(passed / len(results)) if results else 0.0:.3f}, 95 % Wilson interval '
              f'[{low:.3f}, {high:.3f}]',
              f'- aborted by the plant (diverged or lost a peer): '
              f'{sum(1 for i in results if status[i] == "aborted")}']
    if 'recorded_equals_published' in table:
        lossless = sum(1 for i in results if table['recorded_equals_published'][i])
        lines.append(f'- recorded = published in {lossless} of {len(results)} runs')
    for session in sessions:
        stopped = session.get('stopped_early')
        if stopped:
            lines.append(f"- stopped early: the pass rate's 95 % interval reached a half-width "
                         f"of {stopped['halfwidth']:.3f} (target {stopped['until_halfwidth']:g}) "
                         f"after the first {stopped['runs']} runs of {meta['runs']} "
                         f"({stopped['passed']} passed); the runs under way then finished, and "
                         f"the result above is over the {len(results)} runs done")
    lines += [f'- wall time {wall_s:.1f} s over {len(sessions)} session(s), {done} runs: '
              f'{done * 3600.0 / wall_s if wall_s > 0 else 0.0:.0f} runs per hour '
              f'(workers: {", ".join(str(s["workers"]) for s in sessions)})', '']
    return lines


def _figure_sections(meta: dict, table: dict, results: list[int], figures_dir: str
                     ) -> list[str]:
    """Key metrics, metrics against the parameters, sensitivity, Sobol indices and the edge;
    their figures queued as the text is composed, then drawn on one process per core."""
    failed = np.array([not table['passed'][i] for i in results], dtype=bool)
    figures = FigureQueue()
    figures.add(_histograms, table, results, failed,
                os.path.join(figures_dir, 'histograms.png'))
    lines = ['## Key metrics', '', '![histograms](figures/histograms.png)', '',
             '## Metrics against the dispersed parameters', '',
             'Failures are red crosses.', '']
    for parameter in meta['columns']:
        file_name = f"scatter_{parameter.replace('[', '_').replace(']', '')}.png"
        figures.add(_scatter, table, results, failed, parameter,
                    os.path.join(figures_dir, file_name))
        lines += [f'![{parameter}](figures/{file_name})', '']
    lines += sensitivity_section(figures, table, results, meta['columns'], KEY_METRICS,
                                 figures_dir)
    lines += sobol_section(figures, table, results, meta, KEY_METRICS, figures_dir)
    lines += edge_section(figures, table, results, meta['columns'], meta['criteria'],
                          figures_dir)
    figures.draw()
    return lines


def _worst_runs_section(meta: dict, table: dict, results: list[int]) -> list[str]:
    worst = sorted(results, key=lambda i: (table['passed'][i], -np.nan_to_num(
        column_values(table, 'max_error_after_8s_deg', [i])[0], nan=np.inf)))[:WORST_RUNS]
    lines = ['## Worst runs', '', 'Ordered failed first, then by max |e| after 8 s.', '',
             '| run | status | passed | failed criteria (value / limit) | '
             'max abs e after 8 s [deg] | slowest settling [s] | rerun |',
             '|---|---|---|---|---|---|---|']
    for i in worst:
        lines.append(f"| {table['run'][i]} | {table['status'][i]} | {table['passed'][i]} | "
                     f"{failed_criteria(table, meta['criteria'], i)} | "
                     f"{format_value(table['max_error_after_8s_deg'][i])} | "
                     f"{format_value(table['max_settling_time_s'][i])} | "
                     f"`{table['rerun'][i]}` |")
    lines.append('')
    return lines


def _failed_runs_section(meta: dict, table: dict, results: list[int]) -> list[str]:
    failed_runs = [i for i in results if not table['passed'][i]]
    if not failed_runs:
        return []
    lines = ['## Failed runs', '', 'Each failed run with the criteria it failed (value / '
             'limit) or why the plant aborted it:', '']
    lines += [f"- run {table['run'][i]}: {failed_criteria(table, meta['criteria'], i)}"
              for i in failed_runs[:FAILED_RUNS_LISTED]]
    if len(failed_runs) > FAILED_RUNS_LISTED:
        lines.append(f'- … and {len(failed_runs) - FAILED_RUNS_LISTED} more (the '
                     f'`pass.*`, `value.*` and `limit.*` columns of results.parquet)')
    lines.append('')
    return lines


def _confirmed_section(table: dict) -> list[str]:
    """A two-tier campaign's runs flown again through the graph, both verdicts and digests."""
    count = len(table.get('run', []))
    confirmed = [i for i in range(count) if table.get('confirm.status', [None] * count)[i]]
    if not confirmed:
        return []
    equal = sum(1 for i in confirmed if table['confirm.digest_equal'][i])
    lines = ['## Confirmed through the graph', '',
             f'{len(confirmed)} runs (every failed run and the passed runs closest to '
             f'failing) flown again through the four-process graph: {equal} of '
             f'{len(confirmed)} state digests equal the direct engine\'s.', '',
             '| run | direct: passed | graph: status | graph: passed | direct digest | '
             'graph digest | equal |', '|---|---|---|---|---|---|---|']
    for i in confirmed:
        lines.append(f"| {table['run'][i]} | {table['passed'][i]} | "
                     f"{table['confirm.status'][i]} | {table['confirm.passed'][i]} | "
                     f"`{str(table['state_digest'][i])[:16]}` | "
                     f"`{str(table['confirm.state_digest'][i])[:16]}` | "
                     f"{table['confirm.digest_equal'][i]} |")
    lines.append('')
    return lines
