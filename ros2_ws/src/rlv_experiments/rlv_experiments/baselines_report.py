"""docs/baselines.md from docs/baselines/results.json (``baselines``): the tables, the paired
campaigns' verdicts and the verdict in words, every sentence chosen by the numbers."""

from __future__ import annotations

import math
import os

import numpy as np

# (row key, column heading, format) of a metric table; lower is better in each
METRICS = (('max_error_after_8s_deg', 'max |e| after 8 s [deg]', '.3f'),
           ('settling_s', 'slowest settling [s]', '.2f'),
           ('steady_error_deg', 'steady error: max |e| after 8 s outside manoeuvres [deg]',
            '.3g'),
           ('peak_command_Nm', 'peak command [N m]', '.3g'),
           ('saturation_s', 'time in saturation [s]', '.2f'),
           ('steady_oscillation_Nm', 'steady torque oscillation after 5 s [N m pp]', '.3g'),
           ('chattering_Nmps', 'chattering [N m/s]', '.3g'))
LABELS = {key: label for key, label, _ in METRICS}
# An element of CABFTSMC earns its place when taking it out loses a tracked run or makes a
# Case 2 metric worse by more than this fraction (fixed before the numbers).
EARNS_FRACTION = 0.10
EQUAL_FRACTION = 0.05       # two values closer than this are called equal in the words


def noise_group(condition: str) -> str:
    return 'noise' if condition.startswith('noise_seed_') else condition


def cells(results: dict) -> dict:
    """(profile, variant, condition group) -> the runs of that cell."""
    table: dict = {}
    for row in results['runs']:
        request = row['request']
        key = (request['profile'], request['variant'], noise_group(request['condition']))
        table.setdefault(key, []).append(row)
    return table


def mean_of(rows, key):
    values = [row.get(key) for row in rows]
    if not values or any(value is None for value in values):
        return None
    return float(np.mean(values))


def groups(results: dict) -> list[str]:
    return list(dict.fromkeys(noise_group(name) for name in results['conditions']))


def shown(value, form: str) -> str:
    return '—' if value is None else format(value, form)


def tracked(rows) -> str:
    count = sum(row['tracks'] for row in rows)
    return ('yes' if count == len(rows) else 'no') if len(rows) == 1 else f'{count}/{len(rows)}'


def metric_table(results, table, profile, group) -> list[str]:
    head = '| variant | tracks | ' + ' | '.join(label.replace('|', '\\|')
                                              for _, label, _ in METRICS) + ' |'
    lines = [head, '|' + '---|' * (len(METRICS) + 2)]
    for variant in results['variants']:
        rows = table[(profile, variant['label'], group)]
        lines.append(f"| {variant['label']} | {tracked(rows)} | " + ' | '.join(
            shown(mean_of(rows, key), form) for key, _, form in METRICS) + ' |')
    return lines


def tracking_matrix(results, table, profile) -> list[str]:
    names = groups(results)
    lines = ['| variant | ' + ' | '.join(names) + ' |', '|' + '---|' * (len(names) + 1)]
    for variant in results['variants']:
        entries = []
        for group in names:
            rows = table[(profile, variant['label'], group)]
            error = mean_of(rows, 'max_error_after_8s_deg')
            mark = tracked(rows)
            entries.append(f"{mark} {shown(error, '.3f')}")
        lines.append(f"| {variant['label']} | " + ' | '.join(entries) + ' |')
    return lines


def condition_matrix(results, table, profile, key, form) -> list[str]:
    names = groups(results)
    lines = ['| variant | ' + ' | '.join(names) + ' |', '|' + '---|' * (len(names) + 1)]
    for variant in results['variants']:
        lines.append(f"| {variant['label']} | " + ' | '.join(
            shown(mean_of(table[(profile, variant['label'], group)], key), form)
            for group in names) + ' |')
    return lines


def tracked_count(results, label) -> tuple[int, int]:
    rows = [row for row in results['runs'] if row['request']['variant'] == label]
    return sum(row['tracks'] for row in rows), len(rows)


def compare_words(name_a, a, name_b, b, label) -> str:
    """'a better than b' in words, lower being better; None: not measured."""
    if a is None or b is None:
        missing = [name for name, value in ((name_a, a), (name_b, b)) if value is None]
        return f'{label}: not measured for {" and ".join(missing)}'
    if abs(a - b) <= EQUAL_FRACTION * max(abs(a), abs(b), 1e-12):
        return f'{label}: equal within 5 % ({a:.3g} and {b:.3g})'
    better, worse = ((name_a, a), (name_b, b)) if a < b else ((name_b, b), (name_a, a))
    return f'{label}: {better[0]} better ({better[1]:.3g} against {worse[1]:.3g})'


def worse_metrics(verdict: dict) -> list[str]:
    """What ``--compare`` judged worse in the candidate (its exit 4)."""
    comparison = verdict['comparison']
    names = [metric['label'] for metric in comparison['metrics'] if metric['worse']]
    if comparison['pass_rate']['worse']:
        names.insert(0, 'pass rate')
    return names


def better_metrics(verdict: dict) -> list[str]:
    """Where the candidate is better, read from the same comparison: the 95 % interval of the
    mean difference wholly below -margin x the baseline's mean (the mirror of the worse
    rule's interval), or the pass rate with more runs improved than worsened beyond the
    margin."""
    comparison = verdict['comparison']
    margin = comparison['margin']
    names = [metric['label'] for metric in comparison['metrics']
             if metric['high'] < -margin * abs(metric['base_mean'])]
    rate = comparison['pass_rate']
    if (rate['improved'] - rate['worsened']) / comparison['pairs'] > margin:
        names.insert(0, 'pass rate')
    return names


def campaign_section(results) -> list[str]:
    campaigns = results.get('campaigns')
    if not campaigns:
        return ['No paired campaigns in this document (made with `--stage matrix`).', '']
    lines = [f"Each law flies the envelope spec (`{campaigns['spec']}`, its dispersions "
             f"unchanged, the law its `controller`) for {campaigns['runs']} runs in the direct "
             'engine; `scripts/campaign.sh --compare CABFTSMC_DIR BASELINE_DIR` pairs the runs '
             'and answers "is the baseline worse than CABFTSMC?" (exit 0 not worse, 4 worse; '
             'docs/campaigns.md, "Verdicts"). Where the baseline is better is read from the same '
             'table: the interval wholly below minus the margin times CABFTSMC\'s mean. Pass '
             'rates: ' + ', '.join(f'{law} {rate:.3f}' for law, rate in
                                  campaigns['pass_rates'].items()) + '.', '']
    for law, verdict in campaigns['verdicts'].items():
        comparison = verdict['comparison']
        rate = comparison['pass_rate']
        called = 'worse' if verdict['exit_code'] == 4 else 'not worse'
        lines += [f"### {law} against {verdict['baseline']}: exit {verdict['exit_code']} "
                  f"({called})", '',
                  f"`scripts/campaign.sh --compare campaign-{verdict['baseline']} "
                  f"campaign-{law}`; pass rate {rate['base_rate']:.3f} -> "
                  f"{rate['candidate_rate']:.3f} ({rate['worsened']} runs worsened, "
                  f"{rate['improved']} improved; one-sided McNemar p = {rate['p_worse']:.3g}).",
                  '', f'| metric | {verdict["baseline"]} mean | {law} mean | 95 % interval of '
                  'the mean difference | Wilcoxon p (worse) | worse | better |',
                  '|---|---|---|---|---|---|---|']
        better = better_metrics(verdict)
        for metric in comparison['metrics']:
            lines.append(f"| {metric['label'].replace('|', chr(92) + '|')} | "
                         f"{metric['base_mean']:.4g} | {metric['candidate_mean']:.4g} | "
                         f"[{metric['low']:.3g}, {metric['high']:.3g}] | "
                         f"{metric['p_value']:.3g} | {'**yes**' if metric['worse'] else 'no'} | "
                         f"{'**yes**' if metric['label'] in better else 'no'} |")
        lines.append('')
    return lines


def campaign_words(results, law) -> str:
    campaigns = results.get('campaigns')
    if not campaigns:
        return 'No paired campaign was flown.'
    verdict = campaigns['verdicts'][law]
    law_worse, law_better = worse_metrics(verdict), better_metrics(verdict)
    codes = (f"(`campaign.sh --compare` exit {verdict['exit_code']}, "
             f"{campaigns['runs']} paired envelope runs)")
    if law_worse and not law_better:
        return (f'On the envelope CABFTSMC beats {law} {codes}: {law} is worse on '
                f'{", ".join(law_worse)} and better on nothing.')
    if law_better and not law_worse:
        return (f'On the envelope {law} beats CABFTSMC {codes}: {law} is better on '
                f'{", ".join(law_better)} and worse on nothing.')
    if law_worse and law_better:
        return (f'On the envelope neither wins outright {codes}: {law} is worse on '
                f'{", ".join(law_worse)} and better on {", ".join(law_better)}.')
    return f'On the envelope neither is worse than the other at the 5 % margin {codes}.'


def baseline_words(results, table, law) -> list[str]:
    reference = results['reference']
    ours, theirs = tracked_count(results, reference), tracked_count(results, law)
    case2_ref = table[('case2', reference, 'ideal')]
    case2_law = table[('case2', law, 'ideal')]
    words = [f"**{law} against CABFTSMC.** Over every profile and condition of the matrix "
             f"CABFTSMC tracks {ours[0]} of {ours[1]} runs, {law} {theirs[0]} of {theirs[1]}."]
    only_law = [f"{profile}/{group}" for (profile, variant, group), rows in table.items()
                if variant == law and all(r['tracks'] for r in rows)
                and not all(r['tracks'] for r in table[(profile, reference, group)])]
    only_ref = [f"{profile}/{group}" for (profile, variant, group), rows in table.items()
                if variant == reference and all(r['tracks'] for r in rows)
                and not all(r['tracks'] for r in table[(profile, law, group)])]
    if only_ref:
        words.append(f"Only CABFTSMC tracks in: {', '.join(only_ref)}.")
    if only_law:
        words.append(f"Only {law} tracks in: {', '.join(only_law)}.")
    if not only_ref and not only_law:
        words.append('They track in the same cells.')
    words.append('Case 2, ideal: ' + '; '.join(
        compare_words('CABFTSMC', mean_of(case2_ref, key), law, mean_of(case2_law, key), label)
        for key, label in LABELS.items()) + '.')
    noise_ref, noise_law = table[('case2', reference, 'noise')], table[('case2', law, 'noise')]
    words.append('Case 2 with the nominal sensor noise (mean of the seeds): ' + '; '.join(
        compare_words('CABFTSMC', mean_of(noise_ref, key), law, mean_of(noise_law, key), label)
        for key, label in LABELS.items() if key in ('max_error_after_8s_deg',
                                                    'steady_oscillation_Nm', 'chattering_Nmps'))
        + '.')
    words.append(campaign_words(results, law))
    return [' '.join(words), '']


def ablation_words(results, table) -> list[str]:
    reference = results['reference']
    full = tracked_count(results, reference)
    lines = []
    for variant in results['variants']:
        if not variant['ablate'] or variant['controller'] != reference:
            continue
        label = variant['label']
        count = tracked_count(results, label)
        worse = []
        for key, metric_label in LABELS.items():
            if key == 'peak_command_Nm':
                continue          # the command's peak is not what the vehicle feels
            for profile, group in (('case2', 'ideal'), ('case2', 'noise')):
                a = mean_of(table[(profile, reference, group)], key)
                b = mean_of(table[(profile, label, group)], key)
                if a is not None and b is not None and b > a * (1.0 + EARNS_FRACTION) and (
                        b - a) > 1e-9 * max(abs(a), 1.0):
                    worse.append(f'{metric_label} on Case 2 {group} {b:.3g} against {a:.3g}')
                elif a is not None and b is None:
                    worse.append(f'{metric_label} on Case 2 {group}: none without it')
        lost = full[0] - count[0]
        if lost > 0 or worse:
            reasons = ([f'without it {lost} fewer runs track ({count[0]} of {count[1]})']
                       if lost > 0 else []) + worse
            verdict = f"**{variant['ablate']}** earns its place: " + '; '.join(reasons) + '.'
        else:
            verdict = (f"**{variant['ablate']}** does not earn its place on this bench: without "
                       f"it {count[0]} of {count[1]} runs track ({full[0]} with it) and no Case "
                       f'2 metric is more than {EARNS_FRACTION:.0%} worse.')
        if lost < 0:
            verdict += f' Taking it out even gains {-lost} tracked runs.'
        lines += [verdict, '']
    return lines


def render(results: dict) -> str:
    table = cells(results)
    runs = results['runs']
    lines = ['# CABFTSMC against industry baselines, and its ablations', '',
             f"Made by `scripts/baselines.sh` at commit {results['commit']} on {results['date']}"
             f" ({len(runs)} runs in the direct engine, whose state digests are the graph's, "
             'docs/design.md §11; results in `docs/baselines/results.json`). The baselines are '
             'the registry\'s laws that are not the paper\'s (`ndi_pi`: nonlinear dynamic '
             'inversion with J0 and a PI outer loop; `indi`: incremental NDI; '
             '`rlv_controller/laws/ndi.py`, docs/design.md §6), with the gains of the same '
             "closed-loop bandwidth as CABFTSMC's linear part; the ablations take one of "
             "CABFTSMC's own elements out (`--ablate`: `terminal` q/p = 1, `adaptive` "
             'gamma1 = gamma3 = 0, `beta` gamma4 = 0).', '',
             'Conditions, one at a time over each profile\'s scenario: ' + '; '.join(
                 f'`{name}` {plant or "as shipped"}' for name, plant in
                 results['conditions'].items() if not name.startswith('noise_seed_')
                 or name == 'noise_seed_0') + f" (noise: seeds {results['noise_seeds']}; the "
             'noise rows give how many seeds track and the mean of the seeds). "Tracks" is '
             "`scripts/sil.sh`'s verdict, |e| < 0.5 deg after 8 s on every channel. Lower is "
             'better in every metric (docs/design.md §7); — where a metric does not exist '
             '(a channel that never settles, no steady window).', '',
             'What the baselines are not: their gains come from the bandwidth rule, not from '
             'tuning to the tracking bound; their integral runs whenever the command neither '
             'saturates nor is rate-limited (no engagement band near the command), so it '
             'integrates the approach after the saturated transient; INDI\'s nominal actuator '
             'is the ideal one in every condition, the 2 Hz actuator included (its '
             '`actuator_model_bandwidth_hz` is not set to the plant\'s). A baseline tuned to '
             'the bound could do better than the rows below.', '',
             '## The verdict', '']
    for law in results['baselines']:
        lines += baseline_words(results, table, law)
    lines += ["**CABFTSMC's elements** (an element earns its place when taking it out loses a "
              f'tracked run of the matrix or makes a Case 2 metric, ideal or noisy, more than '
              f'{EARNS_FRACTION:.0%} worse; the rule was fixed before the numbers):', '']
    lines += ablation_words(results, table)
    lines += ['## Case 2, ideal', '', *metric_table(results, table, 'case2', 'ideal'), '',
              '## Case 2 with the nominal sensor noise (mean of the seeds)', '',
              *metric_table(results, table, 'case2', 'noise'), '',
              '![Case 2 error](baselines/figures/case2_error.png)', '',
              '![Case 2 conditions](baselines/figures/case2_conditions.png)', '']
    for profile, text in results['profiles'].items():
        lines += [f'## {text}: tracking and max |e| after 8 s [deg]', '',
                  *tracking_matrix(results, table, profile), '']
    for key, label, form in METRICS[1:]:
        lines += [f'## Case 2: {label} by condition', '',
                  *condition_matrix(results, table, 'case2', key, form), '']
    lines += ['## Paired campaigns on the envelope', '']
    campaigns = results.get('campaigns') or {}
    if campaigns.get('commit') and campaigns['commit'] != results['commit']:
        lines += [f"(The campaigns were flown and compared at commit {campaigns['commit']}.)",
                  '']
    lines += campaign_section(results)
    return '\n'.join(lines).rstrip() + '\n'


def draw_figures(results: dict, out_dir: str) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from rlv_common.reference_vehicle import TORQUE_LIMIT_NM
    from rlv_sil.engines.direct import simulate
    figure, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for law in (results['reference'], *results['baselines']):
        run = simulate(law, TORQUE_LIMIT_NM)
        error = np.degrees(run['attitude'] - run['command'])
        for channel, axis in enumerate(axes):
            axis.plot(run['t'], error[:, channel], label=law, linewidth=1.0)
    for axis, name in zip(axes, ('alpha', 'beta', 'sigma')):
        axis.set_ylabel(f'{name} error [deg]')
        axis.set_ylim(-1.0, 1.0)
        axis.grid(True, alpha=0.3)
    axes[0].legend(loc='upper right')
    axes[-1].set_xlabel('time [s]')
    figure.suptitle('Case 2 (ideal): attitude error, CABFTSMC and the baselines')
    figure.tight_layout()
    figure.savefig(os.path.join(out_dir, 'case2_error.png'), dpi=90)
    plt.close(figure)

    table = cells(results)
    names = groups(results)
    labels = [variant['label'] for variant in results['variants']]
    values = np.array([[mean_of(table[('case2', label, group)], 'max_error_after_8s_deg')
                        or math.nan for group in names] for label in labels])
    figure, axis = plt.subplots(figsize=(11, 4.5))
    image = axis.imshow(np.log10(np.clip(values, 1e-3, 1e3)), cmap='viridis', aspect='auto')
    axis.set_xticks(range(len(names)), names, rotation=40, ha='right')
    axis.set_yticks(range(len(labels)), labels)
    for row, label in enumerate(labels):
        for column, group in enumerate(names):
            if not all(r['tracks'] for r in table[('case2', label, group)]):
                axis.text(column, row, 'x', ha='center', va='center', color='red')
    figure.colorbar(image, label='log10 max |e| after 8 s [deg]')
    axis.set_title('Case 2: max |e| after 8 s by condition (x: does not track)')
    figure.tight_layout()
    figure.savefig(os.path.join(out_dir, 'case2_conditions.png'), dpi=90)
    plt.close(figure)
