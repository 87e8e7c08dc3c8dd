"""Paired comparison of two campaigns of one spec: did the candidate make it worse?

Run i of the candidate and run i of the baseline flew the same dispersed values (checked
here, value for value: a candidate may change fixed settings - a gain, the law, a plant
setting - not the dispersions). The verdict comes from paired statistics:

- the pass/fail pairs: an exact McNemar test on the discordant pairs (b = passed before,
  fails now; c = failed before, passes now): the question is "worse?", so the verdict reads
  the one-sided p = P(X >= b), X ~ Binomial(b + c, 1/2) (the two-sided p is reported too);
  worse when that p < 0.05 and (b - c) / n exceeds ``margin``;
- each key metric (lower is better for every one: the criteria's values, settling, max
  error, peak torque, saturation time, chattering): the paired differences candidate -
  baseline, a seeded bootstrap 95 % interval of their mean and a one-sided Wilcoxon
  signed-rank test (differences greater than zero); worse when the interval lies above
  ``margin`` x the baseline's mean |value| and p < 0.05.

No ROS.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np

from rlv_analysis.campaign_results import (
    KEY_METRICS,
    RESULT_STATUSES,
    cell,
    format_value,
    read_results,
)

ALPHA = 0.05
BOOTSTRAP_SAMPLES = 4000
BOOTSTRAP_SEED = 20140101
REGRESSED_RUNS = 5


class UnpairedError(ValueError):
    """The two campaigns did not fly the same dispersed values run by run."""


def campaign_meta(out_dir: str) -> dict:
    try:
        with open(os.path.join(out_dir, 'campaign.json'), encoding='utf-8') as handle:
            return json.load(handle)
    except (OSError, ValueError) as error:
        raise UnpairedError(f'{out_dir}: not a campaign directory (campaign.json: '
                            f'{getattr(error, "strerror", None) or error})') from None


def sample_columns_of(meta: dict) -> list[str]:
    return list(meta.get('columns', []))


def paired_rows(base_dir: str, candidate_dir: str) -> tuple[list[tuple[dict, dict]], dict]:
    """(baseline row, candidate row) of every run both flew to a result, after checking the
    dispersed values are pairwise identical (UnpairedError naming the first run that
    differs)."""
    base_meta, cand_meta = campaign_meta(base_dir), campaign_meta(candidate_dir)
    base_columns, cand_columns = sample_columns_of(base_meta), sample_columns_of(cand_meta)
    if base_columns != cand_columns:
        raise UnpairedError(f'the campaigns disperse different keys (baseline: '
                            f'{", ".join(base_columns) or "none"}; candidate: '
                            f'{", ".join(cand_columns) or "none"})')
    base, cand = _rows(read_results(base_dir)), _rows(read_results(candidate_dir))
    check_pairs(base, cand, base_columns)
    pairs = [(base[i], cand[i]) for i in sorted(set(base) & set(cand))
             if base[i]['status'] in RESULT_STATUSES and cand[i]['status'] in RESULT_STATUSES]
    if not pairs:
        raise UnpairedError('no run has a result in both campaigns')
    return pairs, {'baseline': base_meta, 'candidate': cand_meta}


def check_pairs(base: dict[int, dict], cand: dict[int, dict], columns: list[str]) -> None:
    """UnpairedError naming the first run whose dispersed values differ."""
    for index in sorted(set(base) & set(cand)):
        for column in columns:
            if not _same(base[index].get(column), cand[index].get(column)):
                raise UnpairedError(
                    f'run {index} flew {column} = {cand[index].get(column)!r} in the candidate '
                    f'and {base[index].get(column)!r} in the baseline: the dispersions must be '
                    f'the same (same spec dispersions, seed and sampling)')


def check_baseline(base_dir: str, columns: list[str], samples: dict[int, dict]) -> None:
    """Before a candidate flies: its sampled values against the baseline's rows."""
    base_columns = sample_columns_of(campaign_meta(base_dir))
    if base_columns != columns:
        raise UnpairedError(f'the campaigns disperse different keys (baseline: '
                            f'{", ".join(base_columns) or "none"}; candidate: '
                            f'{", ".join(columns) or "none"})')
    check_pairs(_rows(read_results(base_dir)), samples, columns)


def _rows(table: dict) -> dict[int, dict]:
    names = list(table)
    return {int(values[names.index('run')]): dict(zip(names, values))
            for values in zip(*table.values())}


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def mcnemar_exact(base_passed, cand_passed) -> dict:
    base_passed, cand_passed = np.asarray(base_passed, bool), np.asarray(cand_passed, bool)
    worsened = int(np.sum(base_passed & ~cand_passed))
    improved = int(np.sum(~base_passed & cand_passed))
    discordant = worsened + improved
    if discordant == 0:
        p_value = p_worse = 1.0
    else:
        from scipy.stats import binom
        p_value = min(1.0, 2.0 * float(binom.cdf(min(worsened, improved), discordant, 0.5)))
        p_worse = float(binom.sf(worsened - 1, discordant, 0.5))
    return {'worsened': worsened, 'improved': improved, 'p_value': p_value,
            'p_worse': p_worse}


def bootstrap_mean_interval(differences: np.ndarray, samples: int = BOOTSTRAP_SAMPLES,
                            seed: int = BOOTSTRAP_SEED) -> tuple[float, float]:
    """Percentile 95 % interval of the mean of ``differences`` (seeded: reproducible)."""
    if differences.size == 0:
        return float('nan'), float('nan')
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, differences.size, size=(samples, differences.size))
    means = differences[draws].mean(axis=1)
    return float(np.quantile(means, ALPHA / 2)), float(np.quantile(means, 1 - ALPHA / 2))


def wilcoxon_p(differences: np.ndarray) -> float:
    """One-sided Wilcoxon signed-rank p that the differences are greater than zero (1 when
    every difference is zero)."""
    nonzero = differences[differences != 0.0]
    if nonzero.size == 0:
        return 1.0
    from scipy.stats import wilcoxon
    return float(wilcoxon(nonzero, alternative='greater').pvalue)


# The key metrics the verdict reads besides the criteria's values (lower is better in each).
VERDICT_METRICS = ('max_settling_time_s', 'max_error_after_8s_deg', 'max_peak_applied_Nm',
                   'max_time_in_saturation_s', 'max_chattering_Nmps')


def key_metrics(meta: dict) -> dict[str, str]:
    """column -> label: the criteria's values, then the key metrics of the verdict."""
    metrics = {f'value.{name}': f'criterion {name}' for name in meta.get('criteria', {})}
    metrics.update({column: KEY_METRICS[column] for column in VERDICT_METRICS})
    return metrics


def compare_pairs(pairs: list[tuple[dict, dict]], metrics: dict[str, str],
                  margin: float) -> dict:
    base_passed = [bool(base['passed']) for base, _ in pairs]
    cand_passed = [bool(cand['passed']) for _, cand in pairs]
    pass_test = mcnemar_exact(base_passed, cand_passed)
    count = len(pairs)
    pass_test.update(base_rate=sum(base_passed) / count, candidate_rate=sum(cand_passed) / count)
    pass_test['worse'] = bool(pass_test['worsened'] > pass_test['improved']
                              and pass_test['p_worse'] < ALPHA
                              and (pass_test['worsened'] - pass_test['improved']) / count > margin)
    rows = []
    for column, label in metrics.items():
        base = np.array([_number(b.get(column)) for b, _ in pairs])
        cand = np.array([_number(c.get(column)) for _, c in pairs])
        finite = np.isfinite(base) & np.isfinite(cand)
        if not finite.any():
            continue
        differences = cand[finite] - base[finite]
        low, high = bootstrap_mean_interval(differences)
        scale = float(np.mean(np.abs(base[finite])))
        p_value = wilcoxon_p(differences)
        rows.append({'column': column, 'label': label, 'pairs': int(finite.sum()),
                     'base_mean': float(np.mean(base[finite])),
                     'candidate_mean': float(np.mean(cand[finite])),
                     'mean_difference': float(np.mean(differences)), 'low': low, 'high': high,
                     'p_value': p_value,
                     'worse': bool(low > margin * scale and p_value < ALPHA)})
    worse = pass_test['worse'] or any(row['worse'] for row in rows)
    return {'pairs': count, 'margin': margin, 'pass_rate': pass_test, 'metrics': rows,
            'worse': worse}


def _number(value) -> float:
    if value is None or isinstance(value, bool):
        return float('nan')
    try:
        return float(value)
    except (TypeError, ValueError):
        return float('nan')


def regressed_runs(pairs, result: dict, count: int = REGRESSED_RUNS) -> list[dict]:
    """The runs that regressed most: passed before and fail now first, then by the largest
    relative growth of the first metric judged worse (or the first key metric)."""
    column = next((row['column'] for row in result['metrics'] if row['worse']),
                  result['metrics'][0]['column'] if result['metrics'] else None)

    def growth(pair) -> float:
        base, cand = pair
        if column is None:
            return 0.0
        before, after = _number(base.get(column)), _number(cand.get(column))
        if not (math.isfinite(before) and math.isfinite(after)):
            return float('inf') if math.isfinite(before) else 0.0
        return (after - before) / max(abs(before), 1e-12)
    ranked = sorted(pairs, key=lambda pair: (not (pair[0]['passed'] and not pair[1]['passed']),
                                             -growth(pair)))
    return [{'run': cand['run'], 'baseline_passed': base['passed'],
             'candidate_passed': cand['passed'], 'column': column,
             'baseline': base.get(column), 'candidate': cand.get(column),
             'rerun': cand.get('rerun')} for base, cand in ranked[:count]]


def compare_campaigns(base_dir: str, candidate_dir: str, margin: float) -> dict:
    pairs, metas = paired_rows(base_dir, candidate_dir)
    result = compare_pairs(pairs, key_metrics(metas['candidate']), margin)
    result.update(baseline=os.path.abspath(base_dir), candidate=os.path.abspath(candidate_dir),
                  regressed=regressed_runs(pairs, result))
    return result


def render_section(result: dict) -> list[str]:
    """The comparison as the Markdown section of the candidate's campaign.md."""
    rate = result['pass_rate']
    lines = ['## Against the baseline', '',
             f"Baseline `{result['baseline']}`, {result['pairs']} paired runs (the same "
             f"dispersed values run by run), margin {result['margin']:g}: "
             f"**{'worse' if result['worse'] else 'not worse'}**.", '',
             f"- pass rate {rate['base_rate']:.3f} → {rate['candidate_rate']:.3f}: "
             f"{rate['worsened']} runs passed before and fail now, {rate['improved']} the other "
             f"way; exact McNemar p = {rate['p_worse']:.3g} that it is worse (two-sided "
             f"{rate['p_value']:.3g})"
             f"{' (worse)' if rate['worse'] else ''}", '',
             '| metric | pairs | baseline mean | candidate mean | mean difference | 95 % '
             'bootstrap interval | Wilcoxon p (greater) | worse |',
             '|---|---|---|---|---|---|---|---|']
    for row in result['metrics']:
        lines.append(f"| {cell(row['label'])} | {row['pairs']} | "
                     f"{format_value(row['base_mean'])} | {format_value(row['candidate_mean'])} | "
                     f"{format_value(row['mean_difference'])} | [{format_value(row['low'])}, "
                     f"{format_value(row['high'])}] | {format_value(row['p_value'])} | "
                     f"{'**yes**' if row['worse'] else 'no'} |")
    if result['regressed']:
        lines += ['', 'The runs that regressed most:', '',
                  '| run | passed before | passes now | metric | before | now | rerun |',
                  '|---|---|---|---|---|---|---|']
        for run in result['regressed']:
            lines.append(f"| {run['run']} | {run['baseline_passed']} | "
                         f"{run['candidate_passed']} | {run['column']} | "
                         f"{format_value(run['baseline'])} | "
                         f"{format_value(run['candidate'])} | "
                         f"`{run['rerun']}` |")
    lines.append('')
    return lines
