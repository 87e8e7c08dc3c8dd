"""What drives a campaign's results: rank correlations and the pass/fail boundary.

Sections of ``campaign.md`` (``rlv_analysis.campaign_report``), from the results table
(``rlv_analysis.campaign_results``):

- **sensitivity**: Spearman's rank correlation of every dispersed parameter with every key
  metric and with pass (1) / fail (0), a tornado figure per metric; monotone effects of one
  parameter at a time, the others dispersed around it. A spec sampled with
  ``sampling: sobol`` adds Sobol indices (SALib, ``sobol_section``).
- **the edge**: where runs fail and pass both, the pass probability against each dispersed
  parameter in quantile bins with 95 % Wilson intervals, and the failing runs with their
  rerun commands.

No ROS.
"""

from __future__ import annotations

import os

import numpy as np

from rlv_analysis.campaign_results import cell, column_values, failed_criteria, wilson_interval
from rlv_analysis.report_figures import FIGURE_DPI

BINS = 5
FAILING_RUNS_LISTED = 20


def spearman(x: np.ndarray, y: np.ndarray) -> tuple[float, float, int]:
    """(rho, two-sided p, pairs) over the finite pairs (nan where fewer than 3 or constant)."""
    finite = np.isfinite(x) & np.isfinite(y)
    if finite.sum() < 3 or np.ptp(x[finite]) == 0 or np.ptp(y[finite]) == 0:
        return float('nan'), float('nan'), int(finite.sum())
    from scipy.stats import spearmanr
    result = spearmanr(x[finite], y[finite])
    return float(result.statistic), float(result.pvalue), int(finite.sum())


def correlations(table: dict, rows, parameters, metrics: dict) -> dict:
    """metric -> parameter -> (rho, p, pairs); 'pass' is pass (1) / fail (0)."""
    outcome = {'pass': np.array([1.0 if table['passed'][i] else 0.0 for i in rows])}
    outcome.update({name: column_values(table, name, rows) for name in metrics})
    return {name: {parameter: spearman(column_values(table, parameter, rows), values)
                   for parameter in parameters}
            for name, values in outcome.items()}


def _tornado(plt, result: dict, labels: dict, path: str) -> None:
    names = list(result)
    columns = 3
    rows = (len(names) + columns - 1) // columns
    figure, axes = plt.subplots(rows, columns, figsize=(13, 2.6 * rows), squeeze=False)
    for axis, name in zip(axes.flat, names):
        items = sorted(result[name].items(), key=lambda item: abs(np.nan_to_num(item[1][0])))
        rho = [np.nan_to_num(value[0]) for _, value in items]
        axis.barh([parameter for parameter, _ in items], rho,
                  color=['tab:red' if r > 0 else 'tab:blue' for r in rho])
        axis.axvline(0.0, color='0.3', lw=0.8)
        axis.set_xlim(-1, 1)
        axis.set_title(labels.get(name, name), fontsize=8)
        axis.tick_params(labelsize=7)
    for axis in list(axes.flat)[len(names):]:
        axis.set_visible(False)
    figure.suptitle("Spearman's rank correlation with each dispersed parameter", fontsize=10)
    figure.tight_layout()
    figure.savefig(path, dpi=FIGURE_DPI)
    plt.close(figure)


def sensitivity_section(figures, table: dict, rows, parameters, metrics: dict,
                        figures_dir: str) -> list[str]:
    if not parameters or len(rows) < 3:
        return []
    result = correlations(table, rows, parameters, metrics)
    labels = {'pass': 'pass (1) / fail (0)', **metrics}
    figures.add(_tornado, result, labels, os.path.join(figures_dir, 'sensitivity.png'))
    lines = ['## Sensitivity', '',
             "Spearman's rank correlation ρ of each dispersed parameter with each key metric "
             'and with passing (positive: the metric grows with the parameter; p two-sided; '
             'the others dispersed around it).', '',
             '| parameter | ' + ' | '.join(cell(labels[name]) for name in result) + ' |',
             '|---|' + '---|' * len(result)]
    for parameter in parameters:
        cells = []
        for name in result:
            rho, p_value, _ = result[name][parameter]
            p_text = 'p < 0.001' if p_value < 1e-3 else f'p {p_value:.2g}'
            cells.append('–' if not np.isfinite(rho) else f'{rho:+.2f} ({p_text})')
        lines.append(f'| {parameter} | ' + ' | '.join(cells) + ' |')
    lines += ['', '![sensitivity](figures/sensitivity.png)', '']
    return lines


def binned_pass_probability(x: np.ndarray, passed: np.ndarray, bins: int = BINS) -> list[dict]:
    """Quantile bins of ``x``: each bin's range, runs, passes and the Wilson interval."""
    finite = np.isfinite(x)
    x, passed = x[finite], passed[finite]
    if x.size == 0:
        return []
    edges = np.unique(np.quantile(x, np.linspace(0.0, 1.0, bins + 1)))
    if edges.size < 2:
        edges = np.array([x.min(), x.max()])
    index = np.clip(np.searchsorted(edges, x, side='right') - 1, 0, edges.size - 2)
    result = []
    for b in range(edges.size - 1):
        members = index == b
        count, ok = int(members.sum()), int(passed[members].sum())
        if count == 0:
            continue
        low, high = wilson_interval(ok, count)
        result.append({'low': float(edges[b]), 'high': float(edges[b + 1]), 'runs': count,
                       'passed': ok, 'rate': ok / count, 'ci': (low, high)})
    return result


def _pass_probability_figure(plt, bins_by_parameter: dict, path: str) -> None:
    names = list(bins_by_parameter)
    columns = min(3, len(names))
    rows = (len(names) + columns - 1) // columns
    figure, axes = plt.subplots(rows, columns, figsize=(4.3 * columns, 3.0 * rows),
                                squeeze=False)
    for axis, name in zip(axes.flat, names):
        bins = bins_by_parameter[name]
        centres = [(b['low'] + b['high']) / 2 for b in bins]
        rates = [b['rate'] for b in bins]
        errors = [[b['rate'] - b['ci'][0] for b in bins], [b['ci'][1] - b['rate'] for b in bins]]
        axis.errorbar(centres, rates, yerr=errors, fmt='o-', capsize=3)
        axis.set_ylim(-0.05, 1.05)
        axis.set_xlabel(name, fontsize=8)
        axis.set_ylabel('pass probability', fontsize=8)
        axis.grid(True, alpha=0.3)
        axis.tick_params(labelsize=7)
    for axis in list(axes.flat)[len(names):]:
        axis.set_visible(False)
    figure.suptitle('pass probability per quantile bin, 95 % Wilson intervals', fontsize=10)
    figure.tight_layout()
    figure.savefig(path, dpi=FIGURE_DPI)
    plt.close(figure)


def edge_section(figures, table: dict, rows, parameters, criteria: dict,
                 figures_dir: str) -> list[str]:
    """The boundary, where the campaign has both passing and failing runs."""
    passed = np.array([bool(table['passed'][i]) for i in rows])
    if passed.all() or not passed.any() or not parameters:
        return []
    bins_by_parameter = {parameter: binned_pass_probability(column_values(table, parameter, rows),
                                                            passed)
                         for parameter in parameters}
    figures.add(_pass_probability_figure, bins_by_parameter,
                os.path.join(figures_dir, 'pass_probability.png'))
    lines = ['## The edge: where the runs start to fail', '',
             f'{int((~passed).sum())} of {len(rows)} runs fail. The pass probability against '
             f'each dispersed parameter, in {BINS} quantile bins (the other parameters '
             'dispersed as sampled), with its 95 % Wilson interval:', '',
             '![pass probability](figures/pass_probability.png)', '']
    for parameter, bins in bins_by_parameter.items():
        lines.append(f'- `{parameter}`: ' + '; '.join(
            f"[{b['low']:.4g}, {b['high']:.4g}] {b['passed']}/{b['runs']} "
            f"({b['ci'][0]:.2f}–{b['ci'][1]:.2f})" for b in bins))
    failing = [i for i in rows if not table['passed'][i]]
    first = next(iter(criteria), None)
    if first is not None and f'margin.{first}' in table:
        failing.sort(key=lambda i: -np.nan_to_num(column_values(table, f'margin.{first}', [i])[0],
                                                  nan=-np.inf))
    listed = min(len(failing), FAILING_RUNS_LISTED)
    lines += ['', f'The failing runs (closest to passing first; {listed} of {len(failing)}):',
              '',
              '| run | ' + ' | '.join(parameters) + ' | failed criteria | rerun |',
              '|---|' + '---|' * len(parameters) + '---|---|']
    for i in failing[:FAILING_RUNS_LISTED]:
        values = ' | '.join(f'{column_values(table, p, [i])[0]:.4g}' for p in parameters)
        lines.append(f"| {table['run'][i]} | {values} | "
                     f"{failed_criteria(table, criteria, i)} | `{table['rerun'][i]}` |")
    lines.append('')
    return lines


def _sobol_figure(plt, indices: dict, names: list, labels: dict, path: str) -> None:
    figure, axes = plt.subplots(1, len(indices), figsize=(3.2 * len(indices) + 1, 3.2 +
                                0.25 * len(names)), squeeze=False)
    for axis, (name, values) in zip(axes[0], indices.items()):
        y = np.arange(len(names))
        axis.barh(y - 0.2, values['ST'], 0.4, xerr=values['ST_conf'], label='ST (total)')
        axis.barh(y + 0.2, values['S1'], 0.4, xerr=values['S1_conf'], label='S1 (first order)')
        axis.set_yticks(y, names if axis is axes[0][0] else [''] * len(names), fontsize=7)
        axis.set_title(labels[name], fontsize=8)
        axis.tick_params(labelsize=7)
    axes[0][0].legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=FIGURE_DPI)
    plt.close(figure)


def sobol_section(figures, table: dict, rows, meta: dict, metrics: dict,
                  figures_dir: str) -> list[str]:
    """Sobol indices (SALib) of a campaign sampled with ``sampling: sobol``: first-order S1
    and total ST of each dimension, for each key metric and for passing, with their 95 %
    bootstrap confidence; a metric missing in any run (no result, never settled) is left
    out, since Saltelli's estimator needs every run of the design."""
    if meta.get('sampling') != 'sobol' or len(rows) != meta['runs']:
        return []
    from SALib.analyze import sobol
    names = list(meta['columns'])
    problem = {'num_vars': len(names), 'names': names, 'bounds': [[0.0, 1.0]] * len(names)}
    order = sorted(rows, key=lambda i: table['run'][i])
    outputs = {'pass': np.array([1.0 if table['passed'][i] else 0.0 for i in order])}
    outputs.update({name: column_values(table, name, order) for name in metrics})
    labels = {'pass': 'pass (1) / fail (0)', **metrics}
    indices, skipped = {}, []
    for name, values in outputs.items():
        if not np.all(np.isfinite(values)) or np.ptp(values) == 0:
            skipped.append(labels[name])
            continue
        result = sobol.analyze(problem, values, calc_second_order=True, seed=meta['seed'],
                               print_to_console=False)
        indices[name] = {key: np.asarray(result[key]) for key in ('S1', 'S1_conf', 'ST',
                                                                   'ST_conf')}
    if not indices:
        return []
    figures.add(_sobol_figure, indices, names, labels, os.path.join(figures_dir, 'sobol.png'))
    lines = ['## Sobol indices', '',
             f"Saltelli's design ({meta['runs']} runs, {len(names)} dimensions, SALib): the "
             'share of each output\'s variance due to each dispersed dimension alone (S1) and '
             'with all its interactions (ST), ± the 95 % bootstrap confidence.', '',
             '| dimension | ' + ' | '.join(cell(f'{labels[n]} S1 / ST') for n in indices)
             + ' |',
             '|---|' + '---|' * len(indices)]
    for k, dimension in enumerate(names):
        cells = [f"{v['S1'][k]:.2f}±{v['S1_conf'][k]:.2f} / {v['ST'][k]:.2f}±"
                 f"{v['ST_conf'][k]:.2f}" for v in indices.values()]
        lines.append(f'| {dimension} | ' + ' | '.join(cells) + ' |')
    lines += ['', '![Sobol indices](figures/sobol.png)', '']
    if skipped:
        lines += [f"Not analysed (not finite in every run, or constant): {', '.join(skipped)}.",
                  '']
    return lines
