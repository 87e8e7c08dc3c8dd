"""A campaign's results table and its report ``DIR/campaign.md`` with figures.

Reads ``DIR/results.parquet`` (one row per run, written by ``rlv_experiments.campaign``)
and ``DIR/campaign.json`` (spec summary and sessions); writes the pass rate
with its 95 % Wilson interval, histograms of the key metrics, each key metric
against each dispersed parameter with failures marked, the worst runs with
their rerun command, and the wall time and runs per hour. No ROS.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np

from rlv_analysis.metrics import AXES, CHANNELS
from rlv_analysis.report_figures import FIGURE_DPI, FigureQueue

WILSON_Z_95 = 1.959963984540054
WORST_RUNS = 5
FAILED_RUNS_LISTED = 200
COMPARISON_FILE = 'comparison.json'   # a paired comparison against a baseline campaign
# Key metrics of the figures: column -> (label, how it is made from the per-channel columns).
KEY_METRICS = {
    'max_error_after_8s_deg': 'max |e| after 8 s over channels [deg]',
    'max_settling_time_s': 'slowest settling time [s]',
    'max_peak_applied_Nm': 'peak applied torque over axes [N m]',
    'max_time_in_saturation_s': 'longest time in saturation over axes [s]',
    'max_chattering_Nmps': 'chattering index, largest axis [N m/s]',
    'control_energy_N2m2s': 'control energy [N² m² s]',
}


def metric_columns(metrics: dict) -> dict:
    """summary.json ``metrics`` as flat results-table columns (names carry their units)."""
    columns = {}
    for name in CHANNELS:
        channel = metrics['channels'][name]
        for key in ('settling_time_s', 'max_abs_error_deg', 'max_abs_error_after_8s_deg',
                    'max_abs_error_after_8s_outside_maneuvers_deg'):
            columns[f'{key}.{name}'] = channel[key]
    for axis in AXES:
        torque = metrics['torque'][axis]
        columns[f'peak_command_Nm.{axis}'] = torque['peak_command_Nm']
        columns[f'peak_applied_Nm.{axis}'] = torque['peak_applied_Nm']
        columns[f'time_in_saturation_s.{axis}'] = torque['time_in_saturation_s']
        columns[f'chattering_Nmps.{axis}'] = torque['total_variation_per_s_Nm']
    columns['control_energy_N2m2s'] = metrics['control_energy_N2m2s']
    after = [columns[f'max_abs_error_after_8s_deg.{c}'] for c in CHANNELS]
    settle = [columns[f'settling_time_s.{c}'] for c in CHANNELS]
    columns['max_error_after_8s_deg'] = None if None in after else max(after)
    columns['max_settling_time_s'] = None if None in settle else max(settle)
    columns['max_peak_applied_Nm'] = max(columns[f'peak_applied_Nm.{a}'] for a in AXES)
    columns['max_time_in_saturation_s'] = max(columns[f'time_in_saturation_s.{a}'] for a in AXES)
    columns['max_chattering_Nmps'] = max(columns[f'chattering_Nmps.{a}'] for a in AXES)
    return columns


def wilson_interval(passed: int, total: int, z: float = WILSON_Z_95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (0, 1 when total is 0)."""
    if total == 0:
        return 0.0, 1.0
    p = passed / total
    denominator = 1.0 + z * z / total
    centre = (p + z * z / (2 * total)) / denominator
    half = z * math.sqrt(p * (1 - p) / total + z * z / (4 * total * total)) / denominator
    # The score interval holds p; at p = 0 or 1 the rounding of centre -/+ half may not.
    return max(0.0, min(p, centre - half)), min(1.0, max(p, centre + half))


def read_results(out_dir: str) -> dict[str, list]:
    """The results table as column name -> list of values (pyarrow)."""
    import pyarrow.parquet as pq
    return pq.read_table(os.path.join(out_dir, 'results.parquet')).to_pydict()


def _values(table: dict, name: str, rows) -> np.ndarray:
    column = table.get(name, [None] * len(table['run']))
    return np.array([np.nan if column[i] is None else float(column[i]) for i in rows])


def _histograms(plt, table, rows, failed, path):
    figure, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for axis, (name, label) in zip(axes.flat, KEY_METRICS.items()):
        values = _values(table, name, rows)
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
    x = _values(table, parameter, rows)
    figure, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for axis, (name, label) in zip(axes.flat, KEY_METRICS.items()):
        y = _values(table, name, rows)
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


def _format(value) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return '–'
    return f'{value:.4g}' if isinstance(value, float) else str(value)


def failed_criteria(table: dict, criteria: dict, index: int) -> str:
    """The criteria run ``index`` failed, each with its value and limit ('—': none)."""
    failed = [f"{name} {_format(table[f'value.{name}'][index])} / "
              f"{_format(table[f'limit.{name}'][index])}"
              for name in criteria if table.get(f'pass.{name}', [True] * (index + 1))[index]
              is False and f'value.{name}' in table]
    if table['status'][index] == 'aborted':
        reason = (table.get('failure') or [None] * (index + 1))[index]
        failed.insert(0, f'aborted: {reason}' if reason else 'aborted')
    return '; '.join(failed).replace('|', '/') or '—'


def write_campaign_report(out_dir: str) -> str:
    """Write DIR/campaign.md and DIR/figures/*.png; return the report's path."""
    with open(os.path.join(out_dir, 'campaign.json'), encoding='utf-8') as handle:
        meta = json.load(handle)
    table = read_results(out_dir)
    count = len(table.get('run', []))
    status = table.get('status', [])
    results = [i for i in range(count) if status[i] in ('ok', 'aborted')]
    passed = sum(1 for i in results if table['passed'][i])
    infrastructure = [i for i in range(count) if status[i] == 'infrastructure']
    low, high = wilson_interval(passed, len(results))
    failed = np.array([not table['passed'][i] for i in results], dtype=bool)
    figures_dir = os.path.join(out_dir, 'figures')
    os.makedirs(figures_dir, exist_ok=True)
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
              f'({len(infrastructure)} infrastructure failures, not counted)',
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
    if results:
        figures = FigureQueue()
        figures.add(_histograms, table, results, failed,
                    os.path.join(figures_dir, 'histograms.png'))
        lines += ['## Key metrics', '', '![histograms](figures/histograms.png)', '',
                  '## Metrics against the dispersed parameters', '',
                  'Failures are red crosses.', '']
        for parameter in meta['columns']:
            file_name = f"scatter_{parameter.replace('[', '_').replace(']', '')}.png"
            figures.add(_scatter, table, results, failed, parameter,
                        os.path.join(figures_dir, file_name))
            lines += [f'![{parameter}](figures/{file_name})', '']
        from rlv_analysis.campaign_sensitivity import (
            edge_section,
            sensitivity_section,
            sobol_section,
        )
        lines += sensitivity_section(figures, table, results, meta['columns'], KEY_METRICS,
                                     figures_dir)
        lines += sobol_section(figures, table, results, meta, KEY_METRICS, figures_dir)
        lines += edge_section(figures, table, results, meta['columns'], meta['criteria'],
                              figures_dir)
        figures.draw()
        worst = sorted(results, key=lambda i: (table['passed'][i], -np.nan_to_num(
            _values(table, 'max_error_after_8s_deg', [i])[0], nan=np.inf)))[:WORST_RUNS]
        lines += ['## Worst runs', '', 'Ordered failed first, then by max |e| after 8 s.', '',
                  '| run | status | passed | failed criteria (value / limit) | '
                  'max abs e after 8 s [deg] | slowest settling [s] | rerun |',
                  '|---|---|---|---|---|---|---|']
        for i in worst:
            lines.append(f"| {table['run'][i]} | {status[i]} | {table['passed'][i]} | "
                         f"{failed_criteria(table, meta['criteria'], i)} | "
                         f"{_format(table['max_error_after_8s_deg'][i])} | "
                         f"{_format(table['max_settling_time_s'][i])} | "
                         f"`{table['rerun'][i]}` |")
        lines.append('')
    failed_runs = [i for i in results if not table['passed'][i]]
    if failed_runs:
        lines += ['## Failed runs', '', 'Each failed run with the criteria it failed (value / '
                  'limit) or why the plant aborted it:', '']
        lines += [f"- run {table['run'][i]}: {failed_criteria(table, meta['criteria'], i)}"
                  for i in failed_runs[:FAILED_RUNS_LISTED]]
        if len(failed_runs) > FAILED_RUNS_LISTED:
            lines.append(f'- … and {len(failed_runs) - FAILED_RUNS_LISTED} more (the '
                         f'`pass.*`, `value.*` and `limit.*` columns of results.parquet)')
        lines.append('')
    comparison_path = os.path.join(out_dir, COMPARISON_FILE)
    if os.path.exists(comparison_path):
        from rlv_analysis.campaign_compare import render_section
        with open(comparison_path, encoding='utf-8') as handle:
            lines += render_section(json.load(handle))
    confirmed = [i for i in range(count) if table.get('confirm.status', [None] * count)[i]]
    if confirmed:
        equal = sum(1 for i in confirmed if table['confirm.digest_equal'][i])
        lines += ['## Confirmed through the graph', '',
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
    if infrastructure:
        lines += ['## Infrastructure failures', '']
        lines += [f"- run {table['run'][i]}: {table['failure'][i]}" for i in infrastructure]
        lines.append('')
    path = os.path.join(out_dir, 'campaign.md')
    with open(path, 'w', encoding='utf-8') as handle:
        handle.write('\n'.join(lines))
    return path
