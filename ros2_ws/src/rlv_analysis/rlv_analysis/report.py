"""Report of one recorded run: summary.json, report.md and figures (no ROS graph).

``python -m rlv_analysis.report RUN_DIR`` (or ``scripts/report.sh RUN_DIR``) reads
RUN_DIR/bag/ through :mod:`rlv_analysis.run_data`, computes the metrics with
:func:`rlv_analysis.metrics.compute_metrics` (their only definition), updates
``metrics`` in RUN_DIR/summary.json (every other key the runner wrote is
kept), and writes RUN_DIR/report.md and PNG figures in RUN_DIR/figures/
(:mod:`rlv_analysis.report_figures`). Metric definitions: docs/design.md §7 (Metrics).

Exit codes: 0 report written; 1 the run cannot be read (one line on stderr);
2 bad usage.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

from rlv_recording.bag_reader import CorruptRecording
from rlv_recording.run_layout import RunDataError

from rlv_analysis import metrics as metrics_mod
from rlv_analysis import run_summary
from rlv_analysis.metrics import AXES, CHANNELS
from rlv_analysis.report_figures import CHANNEL_SYMBOLS, TORQUE_SYMBOLS, write_figures
from rlv_analysis.run_record import RunRecord, load_run, run_directory
from rlv_common.exit_codes import EXIT_FAILED, EXIT_OK, EXIT_USAGE
from rlv_common.files import write_atomic

FIGURE_DIR = 'figures'
# Run-time bookkeeping parameters that say nothing about the experiment.
HIDDEN_PARAMETERS = {'graph_roles', 'lockstep_peers', 'use_sim_time', 'startup_timeout_s',
                     'plant_timeout_s', 'peer_timeout_s', 'progress_period_s', 'output_dir',
                     'bag_name', 'chunk_size_bytes', 'ack_every_steps', 'finish_timeout_s',
                     'recorder_window_steps'}


# --------------------------------------------------------------------------- markdown

def fmt(value, spec: str = '.3f', none: str = '—') -> str:
    if value is None:
        return none
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return format(value, spec)


def settling_text(value) -> str:
    return fmt(value, '.2f', none='not settled')


def yes_no(flag: bool) -> str:
    return 'PASS' if flag else 'FAIL'


def metrics_tables(run_metrics: dict) -> list[str]:
    """The per-channel and per-axis tables of one run's metrics, Markdown lines."""
    lines = ['### Attitude channels', '',
             '| channel | settling time [s] | max \\|e\\| [deg] | max \\|e\\| after '
             f"{run_metrics['tracking']['from_s']:g} s [deg] | same, outside maneuvers [deg] | "
             'steady RMS [deg] | steady max [deg] |',
             '|---|---:|---:|---:|---:|---:|---:|']
    for name in CHANNELS:
        c = run_metrics['channels'][name]
        steady = c['steady_error'] or {}
        lines.append(f"| {name} ({CHANNEL_SYMBOLS[name]}) | {settling_text(c['settling_time_s'])} "
                     f"| {fmt(c['max_abs_error_deg'])} | {fmt(c['max_abs_error_after_8s_deg'])} "
                     f"| {fmt(c['max_abs_error_after_8s_outside_maneuvers_deg'])} "
                     f"| {fmt(steady.get('rms_deg'), '.4f')} "
                     f"| {fmt(steady.get('max_deg'), '.4f')} |")
    lines += ['', '### Torque axes', '',
              '| axis | peak command [N m] | peak applied [N m] | time in saturation [s] | '
              'last saturated [s] | chattering index [N m/s] | steady-state oscillation [N m] | '
              '[% of limit] | at [Hz] |',
              '|---|---:|---:|---:|---:|---:|---:|---:|---:|']
    for symbol, axis in zip(TORQUE_SYMBOLS, AXES):
        t = run_metrics['torque'][axis]
        lines.append(f"| {axis} ({symbol}) | {fmt(t['peak_command_Nm'], '.4g')} "
                     f"| {fmt(t['peak_applied_Nm'], '.4g')} "
                     f"| {fmt(t['time_in_saturation_s'], '.2f')} "
                     f"| {fmt(t['last_saturated_s'], '.2f')} "
                     f"| {fmt(t['total_variation_per_s_Nm'], '.4g')} "
                     f"| {fmt(t['steady_oscillation_pp_Nm'], '.4g')} "
                     f"| {fmt(t['steady_oscillation_percent_of_limit'], '.2f')} "
                     f"| {fmt(t['steady_oscillation_frequency_Hz'], '.1f')} |")
    energy = fmt(run_metrics['control_energy_N2m2s'], '.4g')
    lines += ['', f"Control energy ∫‖u‖² dt = {energy} "
                  'N² m² s (applied torque). Chattering index = total variation of the '
                  'commanded torque per second. Steady-state oscillation = peak-to-peak of the '
                  'commanded torque less its content below '
                  f"{run_metrics['steady_oscillation']['cutoff_Hz']:g} Hz, from settling + 1 s to "
                  'the first maneuver and between maneuvers (2 s after each left out): '
                  + (', '.join(f'{a:.1f}–{b:.1f} s' for a, b in
                               run_metrics['steady_oscillation']['windows_s']) or 'no window')
                  + '.']
    return lines


def _value_text(value) -> str:
    if isinstance(value, list):
        return '[' + ', '.join(_value_text(v) for v in value) + ']'
    if isinstance(value, float):
        return f'{value:g}'
    return str(value)


def render_markdown(run: RunRecord, summary: dict, figures: list[tuple[str, str]]) -> str:
    settings, m = run.settings, run.metrics
    tracking = m['tracking']
    plant = settings.nodes.get('plant', {})
    guidance = settings.nodes.get('guidance', {})
    lines = [f'# Run report: {settings.scenario} ({settings.controller})', '',
             f'- run directory: `{os.path.abspath(run.run_dir)}`',
             f'- recording: `{os.path.relpath(run.mcap, run.run_dir)}` '
             f'({m["samples"]} control steps, '
             f'{m["duration_s"]:.2f} s simulated, period {m["control_period_s"] * 1e3:.3g} ms)',
             f'- scenario: **{settings.scenario}**; controller: **{settings.controller}**; '
             f'mode: {settings.mode or "—"}; '
             f'control rate: {fmt(settings.control_rate_hz, "g")} Hz; '
             f'duration: {fmt(settings.duration_s, "g")} s',
             f'- torque limit: {settings.torque_limits.text}'
             + ('' if settings.torque_limits.upper_Nm is None else
                f' ({settings.torque_limits.mode}; '
                f'upper {_value_text(settings.torque_limits.upper_Nm)}'
                f', lower {_value_text(settings.torque_limits.lower_Nm)} N m)'),
             f'- guidance profile: {guidance.get("profile_file", "—")}; '
             f'disturbance: {plant.get("disturbance_model", "—")} '
             f'(amplitude {_value_text(plant.get("disturbance_amplitude_Nm", "—"))} N m); '
             f'inertia error scale: {_value_text(plant.get("inertia_error_scale", "—"))}',
             f'- run result: {summary.get("result", "—")}; plant final status: '
             f'{summary.get("plant_final_status", "—")}', '']
    if run.recovery is not None:
        lines[-1:-1] = [f'- **read with --recover, incomplete**: `{run.recovery}`']
    lines += ['## Tracking', '',
              f"- |e| < {tracking['bound_deg']:g} deg on every channel after "
              f"{tracking['from_s']:g} s: **{yes_no(tracking['ok_everywhere'])}**",
              f"- same, outside maneuvers (command changing or changed < "
              f"{metrics_mod.MANEUVER_MARGIN_S:g} s ago): "
              f"**{yes_no(tracking['ok_outside_maneuvers'])}**",
              f"- settling: last exit from the ±{metrics_mod.SETTLING_BAND_DEG:g}° band "
              f"before the "
              f"first maneuver at {m['settling_window_end_s']:.2f} s: "
              + ', '.join(f"{name} {fmt(m['channels'][name]['settling_time_s'], '.2f')} s"
                          if m['channels'][name]['settling_time_s'] is not None
                          else f'{name} not settled'
                          for name in CHANNELS), '']
    lines += ['## Metrics', ''] + metrics_tables(m) + ['']
    lines += ['## Figures', '']
    for name, caption in figures:
        lines += [f'### {caption}', '', f'![{caption}]({FIGURE_DIR}/{name})', '']
    lines += ['## Settings', '', 'From `params/` (the parameter files the nodes were started '
              'with); start-up bookkeeping omitted.', '']
    for node in sorted(settings.nodes):
        shown = {k: v for k, v in settings.nodes[node].items() if k not in HIDDEN_PARAMETERS}
        if not shown:
            continue
        lines += [f'**{node}**', '', '| parameter | value |', '|---|---|']
        lines += [f'| {key} | {_value_text(value)} |' for key, value in shown.items()]
        lines.append('')
    lines += ['Open `bag/bag_0.mcap` in Foxglove Studio with `docs/foxglove-layout.json` for '
              'the interactive plots.', '']
    return '\n'.join(lines)


def write_report(run_dir: str, figures: bool = True, recover: bool = False,
                 figure_workers: int | None = None) -> dict:
    """Write summary.json, report.md and figures/ of a run directory; return the summary.
    ``figure_workers``: processes rendering the figures (default one per core)."""
    run = load_run(run_dir, recover)
    directory = run.run_dir
    written = (write_figures(run, os.path.join(directory, FIGURE_DIR), figure_workers)
               if figures else [])
    summary = run_summary.refreshed(directory, run.settings, run.series, run.statuses,
                                    run.summary, recover)
    if run.recovery is not None:
        summary['recovery'] = run.recovery      # what --recover could not read
    summary['report'] = {'markdown': 'report.md',
                         'figures': [f'{FIGURE_DIR}/{name}' for name, _ in written]}
    run_summary.write(directory, summary)
    write_atomic(os.path.join(directory, 'report.md'), render_markdown(run, summary, written))
    return summary


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog='scripts/report.sh',
        description='Write report.md, figures/*.png and the metrics in summary.json of a '
                    'recorded SIL run directory.')
    parser.add_argument('run_dir', metavar='RUN_DIR', help='run directory (or its .mcap file)')
    parser.add_argument('--no-figures', action='store_true', help='metrics and report.md only')
    parser.add_argument('--figure-workers', type=int, metavar='N',
                        help='processes rendering the figures (default: one per core; 1: in '
                             'this process, one by one)')
    parser.add_argument('--recover', action='store_true',
                        help='report an unfinalized recording (the recorder was killed) from '
                             'its complete chunks')
    return parser.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if args.figure_workers is not None and args.figure_workers < 1:
        print('report: error: --figure-workers must be at least 1', file=sys.stderr)
        return EXIT_USAGE
    try:
        summary = write_report(args.run_dir, figures=not args.no_figures, recover=args.recover,
                               figure_workers=args.figure_workers)
    except (RunDataError, OSError) as error:
        hint = ('; --recover reports from its intact chunks'
                if isinstance(error, CorruptRecording) and not args.recover else '')
        print(f'report: error: {error}{hint}', file=sys.stderr)
        return EXIT_FAILED
    run_dir = run_directory(args.run_dir)
    tracking = summary['metrics']['tracking']
    channels = summary['metrics']['channels']
    settle = ', '.join(f"{name} {settling_text(channels[name]['settling_time_s'])}"
                       for name in CHANNELS)
    print(f"report: {summary.get('scenario')} ({summary.get('controller')}): "
          f"settling [s] {settle}; "
          f"tracking {yes_no(tracking['ok_everywhere'])} "
          f"(outside maneuvers {yes_no(tracking['ok_outside_maneuvers'])})")
    print(f"report: wrote {os.path.join(run_dir, 'report.md')}, "
          f"{len(summary['report']['figures'])} figures in {os.path.join(run_dir, FIGURE_DIR)}")
    return EXIT_OK


if __name__ == '__main__':
    sys.exit(main())
