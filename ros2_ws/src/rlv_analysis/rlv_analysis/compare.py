"""Overlay several recorded runs: one figure and one metrics table (no ROS graph).

``python -m rlv_analysis.compare RUN_A RUN_B ... [--out DIR] [--label TEXT ...]``
(or ``scripts/compare.sh``) reads each run directory as :mod:`rlv_analysis.report`
does, computes every run's metrics with :func:`rlv_analysis.metrics.compute_metrics`,
prints a Markdown table, and writes DIR/compare.md and DIR/compare.png
(attitude error per channel and commanded torque per axis, all runs overlaid).
DIR defaults to ./compare-<UTC timestamp>/.

Exit codes: 0 written; 1 a run cannot be read (one line on stderr); 2 bad usage.

``scripts/compare.sh RUN --baseline BASE [--tolerances FILE] [--junit FILE]`` is the
golden-run comparison instead (:mod:`rlv_analysis.golden`): exit 0 within tolerance, 1 with
one line naming the first violation, 2 bad usage or runs that cannot be compared.
"""

from __future__ import annotations

import argparse
import datetime
import os
import sys

import numpy as np
from rlv_recording.run_layout import RunDataError

from rlv_analysis.metrics import AXES, CHANNELS
from rlv_analysis.report import fmt, settling_text, yes_no
from rlv_analysis.report_figures import (
    CHANNEL_SYMBOLS,
    FIGURE_DPI,
    TORQUE_SYMBOLS,
    pyplot,
)
from rlv_analysis.run_record import RunRecord, load_run
from rlv_common.exit_codes import EXIT_FAILED, EXIT_OK, EXIT_USAGE


def run_labels(runs: list[RunRecord], overrides=None) -> list[str]:
    """Controller and scenario of each run; the torque limit, then the directory name,
    are added where that alone would not tell runs apart."""
    overrides = list(overrides or [])
    labels = [run.settings.label for run in runs]
    for extra in (lambda r: f'limit {r.settings.torque_limits.text}',
                  lambda r: os.path.basename(os.path.normpath(os.path.abspath(r.run_dir)))):
        counts = {label: labels.count(label) for label in labels}
        labels = [f'{label}, {extra(run)}' if counts[label] > 1 else label
                  for label, run in zip(labels, runs)]
    for index, text in enumerate(overrides[:len(runs)]):
        labels[index] = text
    return labels


METRIC_ROWS = (
    [(f'settling time {name} [s]',
      lambda m, n=name: settling_text(m['channels'][n]['settling_time_s'])) for name in CHANNELS]
    + [(f'max |e| {name} after 8 s [deg]',
        lambda m, n=name: fmt(m['channels'][n]['max_abs_error_after_8s_deg']))
       for name in CHANNELS]
    + [(f'max |e| {name} after 8 s, outside maneuvers [deg]',
        lambda m, n=name: fmt(m['channels'][n]['max_abs_error_after_8s_outside_maneuvers_deg']))
       for name in CHANNELS]
    + [(f'steady RMS error {name} [deg]',
        lambda m, n=name: fmt((m['channels'][n]['steady_error'] or {}).get('rms_deg'), '.4f'))
       for name in CHANNELS]
    + [(f'peak torque command {axis} [N m]',
        lambda m, a=axis: fmt(m['torque'][a]['peak_command_Nm'], '.4g')) for axis in AXES]
    + [(f'time in saturation {axis} [s]',
        lambda m, a=axis: fmt(m['torque'][a]['time_in_saturation_s'], '.2f')) for axis in AXES]
    + [(f'chattering index {axis} [N m/s]',
        lambda m, a=axis: fmt(m['torque'][a]['total_variation_per_s_Nm'], '.4g')) for axis in AXES]
    + [(f'steady-state torque oscillation {axis} [% of limit]',
        lambda m, a=axis: fmt(m['torque'][a]['steady_oscillation_percent_of_limit'], '.2f'))
       for axis in AXES]
    + [('control energy [N² m² s]', lambda m: fmt(m['control_energy_N2m2s'], '.4g')),
       ('simulated duration [s]', lambda m: fmt(m['duration_s'], '.2f')),
       ('tracking after 8 s', lambda m: yes_no(m['tracking']['ok_everywhere'])),
       ('tracking after 8 s, outside maneuvers',
        lambda m: yes_no(m['tracking']['ok_outside_maneuvers']))]
)


def _cell(text: str) -> str:
    return text.replace('|', '\\|')


def metrics_table(runs: list[RunRecord], labels: list[str]) -> str:
    lines = ['| metric | ' + ' | '.join(_cell(label) for label in labels) + ' |',
             '|---|' + '---:|' * len(labels)]
    for title, value in METRIC_ROWS:
        lines.append(f'| {_cell(title)} | '
                     + ' | '.join(_cell(value(run.metrics)) for run in runs) + ' |')
    return '\n'.join(lines)


def plot_comparison(runs: list[RunRecord], labels: list[str], path: str) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(3, 2, figsize=(13, 8.6), squeeze=False, sharex=True)
    limits_drawn = set()
    for index, (run, label) in enumerate(zip(runs, labels)):
        s = run.series
        color = f'C{index % 10}'
        error = np.degrees(s.attitude_rad - s.command_rad)
        for i in range(3):
            axes[i, 0].plot(s.time_s, error[:, i], color=color, linewidth=1.0, label=label)
            axes[i, 1].plot(s.time_s, s.torque_command_Nm[:, i], color=color, linewidth=1.0,
                            label=label)
            upper, lower = run.settings.torque_limits.upper_Nm, run.settings.torque_limits.lower_Nm
            if upper is not None:
                for value in (upper[i], lower[i]):
                    if (i, value) not in limits_drawn:
                        limits_drawn.add((i, value))
                        axes[i, 1].axhline(value, color='k', linestyle='--', linewidth=0.9,
                                           label='limit' if value == upper[i] else None)
    for i, name in enumerate(CHANNELS):
        axes[i, 0].set_ylabel(f'e_{CHANNEL_SYMBOLS[name]} [deg]')
        axes[i, 1].set_ylabel(f'{TORQUE_SYMBOLS[i]} command ({AXES[i]}) [N m]')
        for col in range(2):
            axes[i, col].grid(True, alpha=0.3)
    axes[0, 0].set_title('attitude tracking error (attitude - command)', fontsize=10)
    axes[0, 1].set_title('commanded torque per axis (dashed: limit)', fontsize=10)
    axes[0, 0].legend(loc='best', fontsize=8)
    axes[0, 1].legend(loc='best', fontsize=8)
    for col in range(2):
        axes[2, col].set_xlabel('t [s]')
    fig.suptitle('comparison: ' + ' vs '.join(labels))
    fig.tight_layout()
    fig.savefig(path, dpi=FIGURE_DPI)
    plt.close(fig)


def render_markdown(runs: list[RunRecord], labels: list[str], table: str) -> str:
    lines = ['# Run comparison', '', '| label | run directory | scenario | controller | '
             'torque limit | samples |', '|---|---|---|---|---|---:|']
    for run, label in zip(runs, labels):
        lines.append(f'| {_cell(label)} | `{os.path.abspath(run.run_dir)}` | '
                     f'{run.settings.scenario} | {run.settings.controller} | '
                     f'{run.settings.torque_limits.text} | {run.metrics["samples"]} |')
    lines += ['', '## Metrics', '', table, '', '## Figure', '',
              '![attitude error and commanded torque, all runs](compare.png)', '']
    return '\n'.join(lines)


def default_out_dir() -> str:
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%dT%H%M%SZ')
    return os.path.join('.', f'compare-{stamp}')


def compare(run_dirs, out_dir: str | None = None, labels=None) -> dict:
    """Write out_dir/compare.md and compare.png; return labels, table and paths."""
    runs = [load_run(path) for path in run_dirs]
    names = run_labels(runs, labels)
    table = metrics_table(runs, names)
    out_dir = out_dir or default_out_dir()
    os.makedirs(out_dir, exist_ok=True)
    figure = os.path.join(out_dir, 'compare.png')
    plot_comparison(runs, names, figure)
    markdown = os.path.join(out_dir, 'compare.md')
    with open(markdown, 'w', encoding='utf-8') as handle:
        handle.write(render_markdown(runs, names, table))
    return {'labels': names, 'table': table, 'markdown': markdown, 'figure': figure,
            'metrics': [run.metrics for run in runs]}


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog='scripts/compare.sh',
        description='Overlay recorded SIL runs (e.g. ABFTSMC vs BOSMC): one figure of attitude '
                    'error and torque per axis, one metrics table.')
    parser.add_argument('runs', nargs='+', metavar='RUN_DIR', help='run directories')
    parser.add_argument('--out', metavar='DIR',
                        help='output directory (default: ./compare-<UTC timestamp>/)')
    parser.add_argument('--label', action='append', metavar='TEXT',
                        help='label of the n-th run (repeat; default: controller and scenario)')
    parser.add_argument('--baseline', metavar='BASE',
                        help='golden-run comparison of the one RUN_DIR against the run BASE: '
                             'every recorded signal within tolerance, sample by sample (exit '
                             '0), or the first violation on one line (exit 1)')
    parser.add_argument('--tolerances', metavar='FILE',
                        help='with --baseline: YAML of signal -> {abs: A, rel: R} over the '
                             'defaults (within when |run - base| <= A + R |base|)')
    parser.add_argument('--junit', metavar='FILE',
                        help='with --baseline: a JUnit XML file, one test case per signal and '
                             'axis')
    args = parser.parse_args(argv)
    if args.baseline is None and (args.tolerances or args.junit):
        parser.error('--tolerances and --junit go with --baseline BASE')
    if args.baseline is not None and len(args.runs) != 1:
        parser.error(f'--baseline compares one run against it, got {len(args.runs)}')
    if args.label and len(args.label) > len(args.runs):
        parser.error(f'{len(args.label)} --label for {len(args.runs)} runs')
    return args


def golden_main(args) -> int:
    from rlv_analysis import golden
    from rlv_common.params import ConfigurationError
    try:
        tolerances = golden.load_tolerances(args.tolerances)
        result = golden.golden_compare(args.runs[0], args.baseline, tolerances,
                                       args.out or default_out_dir(), args.junit)
    except (ConfigurationError, golden.NotComparable, RunDataError, OSError) as error:
        print(f'compare: error: {error}', file=sys.stderr)
        return EXIT_USAGE
    if result['first'] is not None:
        print(f"compare: outside tolerance: {result['first'].line(tolerances)} "
              f"({len(result['violations'])} signals or axes outside; {result['markdown']})",
              file=sys.stderr)
        return EXIT_FAILED
    print(f"compare: within tolerance: {result['samples']} samples of "
          f"{len(golden.SIGNALS)} signals; wrote {result['markdown']} and {result['figure']}")
    return EXIT_OK


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if args.baseline is not None:
        return golden_main(args)
    try:
        result = compare(args.runs, args.out, args.label)
    except (RunDataError, OSError) as error:
        print(f'compare: error: {error}', file=sys.stderr)
        return EXIT_FAILED
    print(result['table'])
    print(f"compare: wrote {result['markdown']} and {result['figure']}")
    return EXIT_OK


__all__ = ['compare', 'main', 'metrics_table', 'run_labels', 'EXIT_USAGE']

if __name__ == '__main__':
    sys.exit(main())
