"""``scripts/bench.sh``: lockstep speed of the graph against the transport floor.

Measured in one run on one machine:
(a) floor: round trip of a two-process rclpy ping-pong with the project's QoS
    and message type (Vector3Stamped);
(b) lockstep cycle time of the full graph (plant, guidance, controller,
    recorder) on the reference scenario at 100 Hz and 1 kHz, from the
    publish times of consecutive recorded ``/clock`` messages (the DDS source
    timestamp: the plant's wall clock when it sent step k; the log time is
    simulated time, as rosbag2 records with --use-sim-time);
(c) cycle / floor; (d) real-time factor of the stepping phase and start-up
    time (command start to first step); (e) in-process cost of one plant step
    and one controller step without ROS; (f) recorder recorded/published
    counts at 1 kHz; (g) messages per step; (h) ``scripts/sil.sh`` end to end
    (report included) and the report's share; (i) message events per step and
    process, and the per-step budget per process (CPU = compute + messaging,
    waiting). ``--levers`` adds variants at 100 Hz, each run in turn with the
    baseline ``--pairs`` times, as the median pair-by-pair RTF ratio (issue 12's
    levers: RK4 sub-steps, compiled plant, guidance ahead, composed graph;
    earlier: executor, auxiliary topics, diagnostics, compression, recorder
    priority).
Timing targets live here, never in the tests. This module is the command and its table;
the floors are ``bench_floors`` (a, e), the graph's figures ``bench_graph`` (b, d, f-i), the
variants ``bench_levers`` (--levers, --knobs, --versus, --live).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile

from rlv_common.domain import acquire_domain_id
from rlv_controller.laws import law_names
from rlv_experiments.bench_floors import echo_main, in_process_costs, measure_floor
from rlv_experiments.bench_graph import run_graph, sil_end_to_end, step_budget
from rlv_experiments.bench_levers import (
    CHECKOUT,
    KNOBS,
    format_levers,
    format_live,
    measure_levers,
    measure_live,
)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='scripts/bench.sh', description=__doc__.split('\n')[0])
    parser.add_argument('--quick', action='store_true', help='short runs (smoke test)')
    parser.add_argument('--json', action='store_true', help='print the figures as JSON only')
    parser.add_argument('--levers', action='store_true', help='also measure the levers at 100 Hz')
    parser.add_argument('--pairs', type=int, default=3, metavar='N',
                        help='--levers: baseline/lever pairs per lever (default 3)')
    parser.add_argument('--knobs', action='store_true',
                        help="only the middleware's and executor's knobs at 100 Hz, each "
                             'against the baseline in --pairs pairs')
    parser.add_argument('--versus', metavar='CHECKOUT',
                        help='only this checkout against another one (its scripts/sil.sh, '
                             'bootstrapped), --pairs pairs at 100 Hz: real-time factor and '
                             'stepping CPU per step')
    parser.add_argument('--live', action='store_true',
                        help='only the live view\'s cost: --pairs pairs of runs without and '
                             'with --live and a subscribed client')
    parser.add_argument('--echo', action='store_true', help=argparse.SUPPRESS)
    return parser


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.echo:
        return echo_main()
    if args.pairs < 1:
        parser.error('--pairs must be at least 1')
    log = (lambda *a: None) if args.json else (lambda *a: print(*a, file=sys.stderr, flush=True))
    domain_id, lock = acquire_domain_id('auto')
    figures = {'machine': {'cores': os.cpu_count(), 'python': sys.version.split()[0],
                           'load_average_1min': os.getloadavg()[0]}}
    if args.knobs or args.versus:
        lock.close()
        return _variants_only(parser, args, figures, log)
    if args.live:
        lock.close()
        with tempfile.TemporaryDirectory(prefix='rlv_bench_') as work:
            live = measure_live(work, args.pairs, args.quick, log)
        print(json.dumps(live, indent=2) if args.json else format_live(live))
        return 0
    with tempfile.TemporaryDirectory(prefix='rlv_bench_') as work:
        log('bench: ping-pong floor ...')
        figures.update(measure_floor(200 if args.quick else 2000, domain_id))
        lock.close()
        _measure_graph(work, args, figures, log)
    figures['targets'] = targets(figures)
    if args.json:
        print(json.dumps(figures, indent=2))
    else:
        print(format_table(figures))
    return 0


def _variants_only(parser, args, figures: dict, log) -> int:
    """--knobs, --versus: only those variants against the baseline."""
    levers = KNOBS
    if args.versus:
        versus = os.path.abspath(args.versus)
        if not os.path.isfile(os.path.join(versus, 'scripts', 'sil.sh')):
            parser.error(f'--versus: {versus} is not a checkout of this project')
        levers = {'baseline (this checkout)': ({}, []),
                  f'the checkout {versus}': ({CHECKOUT: versus}, [])}
    with tempfile.TemporaryDirectory(prefix='rlv_bench_') as work:
        figures['levers_100hz'] = measure_levers(work, args.pairs, args.quick, log, levers)
    if args.json:
        print(json.dumps(figures, indent=2))
    else:
        print('\n'.join(format_levers(figures)))
    return 0


def _measure_graph(work: str, args, figures: dict, log) -> None:
    """(b)-(i): the graph at 100 Hz and 1 kHz, the in-process costs, the step budget, the
    levers if asked, and sil.sh end to end (not with --quick)."""
    quick = args.quick
    durations = {'100hz': (100.0, 2.0 if quick else 20.0),
                 '1khz': (1000.0, 0.5 if quick else 20.0)}
    runs = {}
    for label, (rate, duration) in durations.items():
        log(f'bench: graph at {label} for {duration} s simulated ...')
        run = runs[label] = run_graph(os.path.join(work, label), rate, duration)
        figures[f'cycle_median_ms_{label}'] = run['cycle_median_ms']
        figures[f'cycle_p99_ms_{label}'] = run['cycle_p99_ms']
        figures[f'ratio_{label}'] = run['cycle_median_ms'] / figures['floor_rtt_median_ms']
        figures[f'rtf_{label}'] = run['rtf']
        figures[f'steps_{label}'] = run['steps']
        figures[f'recorded_{label}'] = run['recorded']
        figures[f'published_{label}'] = run['published']
        figures[f'recorder_lost_{label}'] = run['lost']
        figures[f'mcap_bytes_per_sim_s_{label}'] = run['mcap_bytes'] / duration
        figures[f'cpu_ms_per_step_{label}'] = run['cpu_ms_per_step']
        figures[f'messages_per_step_{label}'] = run['messages_per_step']
        figures[f'message_events_per_step_{label}'] = run['message_events_per_step']
        if label == '100hz':
            figures['startup_s'] = run['startup_s']
    log('bench: in-process costs ...')
    figures.update(in_process_costs(50 if quick else 500))
    log('bench: a 1-step run (the start-up CPU to subtract) ...')
    figures['step_budget_100hz'] = step_budget(
        runs['100hz'], run_graph(os.path.join(work, 'one_step'), 100.0, 0.01), figures)
    if args.levers:
        figures['levers_100hz'] = measure_levers(work, args.pairs, quick, log)
    if not quick:
        log('bench: scripts/sil.sh end to end ...')
        figures.update(sil_end_to_end(os.path.join(work, 'sil')))


def targets(figures: dict) -> dict[str, bool]:
    """The bench's timing targets, met or not (they live here, never in the tests)."""
    return {
        'rtf_ge_10_100hz': figures['rtf_100hz'] >= 10.0,
        'rtf_ge_1_1khz': figures['rtf_1khz'] >= 1.0,
        'cycle_le_1.5x_floor_100hz': figures['ratio_100hz'] <= 1.5,
        'sil_end_to_end_le_5s': figures.get('sil_wall_s', float('inf')) <= 5.0,
        'startup_le_2s': figures['startup_s'] <= 2.0,
        'zero_recorder_loss_100hz': figures['recorder_lost_100hz'] == 0,
        'zero_recorder_loss_1khz': figures['recorder_lost_1khz'] == 0,
    }


def format_table(figures: dict) -> str:
    rows = [
        ('floor: ping-pong round trip, median / p99', 'ms',
         f"{figures['floor_rtt_median_ms']:.3f} / {figures['floor_rtt_p99_ms']:.3f}"),
    ]
    for label in ('100hz', '1khz'):
        rows += [
            (f'lockstep cycle at {label}, median / p99', 'ms',
             f"{figures[f'cycle_median_ms_{label}']:.3f} / "
             f"{figures[f'cycle_p99_ms_{label}']:.3f}"),
            (f'cycle / floor at {label}', '-', f"{figures[f'ratio_{label}']:.2f}"),
            (f'real-time factor (stepping) at {label}', '-', f"{figures[f'rtf_{label}']:.2f}"),
            (f'recorder recorded / published at {label}', 'msgs',
             f"{figures[f'recorded_{label}']} / {figures[f'published_{label}']} "
             f"(lost {figures[f'recorder_lost_{label}']})"),
            (f'MCAP size per simulated second at {label}', 'KiB',
             f"{figures[f'mcap_bytes_per_sim_s_{label}'] / 1024:.1f}"),
        ]
    for label in ('100hz', '1khz'):
        cpu = figures.get(f'cpu_ms_per_step_{label}', {})
        rows.append((f'CPU per step at {label} (whole process, incl. start-up)', 'ms',
                     ', '.join(f'{role} {value:.2f}' for role, value in cpu.items())))
    rows.append(('start-up (command start to first step)', 's', f"{figures['startup_s']:.2f}"))
    rows.append(('messages per step (100 Hz, published by the plant, controller)', 'msgs',
                 f"{sum(figures.get('messages_per_step_100hz', {}).values()):.1f}"))
    events = figures.get('message_events_per_step_100hz', {})
    rows.append(('message events per step at 100 Hz, sent/received', 'msgs',
                 ', '.join(f"{role} {count['sent']:.1f}/{count['received']:.1f}"
                           for role, count in events.items())))
    for role, part in figures.get('step_budget_100hz', {}).items():
        rows.append((f'per step at 100 Hz, {role}: CPU = compute + messaging; waiting', 'ms',
                     f"{part['cpu_ms']:.2f} = {part['compute_ms']:.2f} + "
                     f"{part['messaging_ms']:.2f}; {part['waiting_ms']:.2f}"))
    for role, part in figures.get('step_budget_100hz', {}).items():
        rows.append((f'per step at 100 Hz, {role}: CPU by thread', 'ms',
                     ', '.join(f'{kind} {ms:.2f}' for kind, ms in part['threads_ms'].items()
                               if ms >= 0.005)))
        rows.append((f'per step at 100 Hz, {role}: context switches, voluntary / involuntary',
                     '-', f"{part['voluntary_switches']:.1f} / "
                          f"{part['involuntary_switches']:.1f}"))
    for key, label in (('plant_step_ms_100hz_python_10_substeps',
                        'plant step, pure Python, 10 RK4 sub-steps (before)'),
                       ('plant_step_ms_100hz_python', 'plant step, pure Python, 1 sub-step'),
                       ('plant_step_ms_100hz', 'plant step, compiled, 1 sub-step'),
                       *((f'{name}_step_ms_100hz', f'{name} step') for name in law_names()),
                       ('guidance_command_ms', 'guidance command'),
                       ('recorder_write_ms_per_message', 'recorder bag write, one message')):
        if key in figures:       # a law registered after the figures were measured: none
            rows.append((f'in-process {label} (no ROS)', 'ms', f'{figures[key]:.3f}'))
    rows.append(('numba import + cached kernel load, fresh process', 's',
                 f"{figures['kernel_load_s']:.2f}"))
    if 'sil_wall_s' in figures:
        rows.append(('scripts/sil.sh end to end (launch to exit, report included)', 's',
                     f"{figures['sil_wall_s']:.2f}"))
        rows.append(('report alone: figures on one process per core / one by one', 's',
                     f"{figures['sil_report_s']:.2f} / "
                     f"{figures['sil_report_serial_figures_s']:.2f}"))
        rows.append(('  of which graph / start-up / stepping / report', 's',
                     f"{figures['sil_graph_wall_s']:.2f} / {figures['sil_startup_s']:.2f} / "
                     f"{figures['sil_stepping_s']:.2f} / {figures['sil_report_s']:.2f}"))
    width = max(len(row[0]) for row in rows)
    lines = [f"machine: {figures['machine']['cores']} cores, Python "
             f"{figures['machine']['python']}, load {figures['machine']['load_average_1min']:.2f}"]
    lines += [f'{name:<{width}}  {value:>28}  {unit}' for name, unit, value in rows]
    lines += format_levers(figures)
    lines.append('targets: ' + ', '.join(f'{name} {"met" if ok else "NOT met"}'
                                         for name, ok in figures['targets'].items()))
    return '\n'.join(lines)


if __name__ == '__main__':
    sys.exit(main())
