"""``scripts/sil.sh``: run one scenario through the whole graph, as processes (or, with
``--engine in_process|direct``, on another engine of ``rlv_sil.engines``).

The command line of ``rlv_sil.engines.run``: options override the
scenario's values; a live progress line on a terminal, plain lines in a pipe;
the summary at the end.

Exit codes: 0 the run completed; 1 the run failed (the reason is printed on
one line); 2 bad usage, scenario or parameters; 130 interrupted by Ctrl-C.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import threading

from rlv_common import status_file
from rlv_common.exit_codes import EXIT_OK, EXIT_USAGE
from rlv_common.params import ConfigurationError
from rlv_guidance.command_profile import (
    ProfileError,
    load_profile,
    resolve_profile_path,
)
from rlv_sil import engines
from rlv_sil import scenario as scenarios
from rlv_sil.engines import ENGINES, default_run_dir
from rlv_sil.engines.processes import START_ORDER


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog='scripts/sil.sh',
        description='Run one SIL scenario through the plant, guidance, controller and recorder '
                    'nodes (separate processes), then print its summary. Options override the '
                    "scenario's values.")
    parser.add_argument('--scenario', default='case2',
                        help='shipped scenario name or a scenario YAML file (default: case2, '
                             'CABFTSMC with the 3e5 N m limit)')
    parser.add_argument('--controller', choices=scenarios.controllers(),
                        help='control law (the registered laws of rlv_controller.laws)')
    parser.add_argument('--preset', choices=scenarios.presets(),
                        help="the law's gain set: bench (as shipped, the default) or paper "
                             "(every addition of the bench off; the scenario's controller_gains "
                             'still apply over it)')
    parser.add_argument('--ablate', metavar='NAMES',
                        help="the law's own elements taken out, comma-separated (e.g. "
                             "'terminal,adaptive' for cabftsmc: docs/baselines.md)")
    parser.add_argument('--guidance', help='guidance profile: shipped name or CSV file')
    parser.add_argument('--duration', type=float, metavar='S', help='simulated duration in s')
    parser.add_argument('--rate', type=float, metavar='HZ', help='control rate in Hz')
    parser.add_argument('--torque-limit', metavar='NM|none',
                        help="symmetric per-axis torque limit in N m, or 'none'")
    parser.add_argument('--law-torque-limit', metavar='NM|plant',
                        help="the bound a saturation-aware law designs for, when it must differ "
                             "from the plant's limit (default: the plant's)")
    parser.add_argument('--mode', choices=scenarios.MODES, help='lockstep (default) or realtime')
    parser.add_argument('--out', metavar='DIR',
                        help='run directory (default: runs/<scenario>-<UTC timestamp>/)')
    parser.add_argument('--domain-id', default='auto', metavar='auto|N',
                        help='ROS_DOMAIN_ID for the graph (default: a free one, locked)')
    parser.add_argument('--guidance-replay', metavar='RUN',
                        help='use the guidance command recorded in RUN (a run directory or '
                             '.mcap) instead of the guidance node')
    parser.add_argument('--recorder-param', action='append', default=[], metavar='NAME:=VALUE',
                        help='extra recorder parameter (e.g. compression:=none); repeatable')
    parser.add_argument('--controller-command', metavar='"CMD ARGS"',
                        help='fly an external controller under test in place of ours: CMD is '
                             'split as a shell would and started with the run\'s ROS '
                             'environment and --ros-args -p use_sim_time:=true; it speaks '
                             'docs/interface.md (not with --controller or --composed)')
    parser.add_argument('--composed', action='store_true',
                        help='run the four nodes in one process under one executor (as a '
                             'component container would; same topics and recording)')
    parser.add_argument('--one-process', metavar='ROLES', type=lambda text: text.split(','),
                        default=(), help='run these nodes in one process under one executor, '
                                         'the others in their own (e.g. plant,guidance; '
                                         '--composed: all four)')
    parser.add_argument('--engine', choices=ENGINES, default=engines.GRAPH,
                        help='graph (default): the four nodes as processes over ROS topics; '
                             'in_process: the four nodes in this process under one executor; '
                             'direct: the same plant, stepping rules, guidance and law in one '
                             'Python loop (model-in-the-loop), the same run directory and '
                             'state digest, lockstep only')
    parser.add_argument('--live', action='store_true', default=None,
                        help='serve the run live to Foxglove while it flies: a WebSocket server '
                             'on 127.0.0.1 (Open connection > Foxglove WebSocket), simulated '
                             'time from /clock; the recording is unchanged')
    parser.add_argument('--live-port', type=int, metavar='PORT',
                        help="the live view's port (default 8765, as foxglove_bridge; 0: a "
                             'free one, printed)')
    parser.add_argument('--no-report', action='store_true',
                        help='skip report.md and the figures (summary.json is always written)')
    args = parser.parse_args(argv)
    if args.controller_command is not None:
        for flag, given in (('--controller', args.controller), ('--composed', args.composed)):
            if given:
                print(f'sil: error: --controller-command runs an external controller: it does '
                      f'not take {flag}', file=sys.stderr)
                raise SystemExit(EXIT_USAGE)
    if args.torque_limit is not None and args.torque_limit != 'none':
        try:
            limit = float(args.torque_limit)
        except ValueError:
            parser.error(f"--torque-limit must be a number of N m or 'none', "
                         f"got {args.torque_limit!r}")
        if not math.isfinite(limit) or limit <= 0:
            parser.error('--torque-limit must be positive')
    if args.law_torque_limit not in (None, 'plant'):
        try:
            args.law_torque_limit = float(args.law_torque_limit)
        except ValueError:
            parser.error(f"--law-torque-limit must be a number of N m or 'plant', "
                         f"got {args.law_torque_limit!r}")
    return args


class Progress:
    """A live line on a terminal, plain lines in a pipe or CI."""

    def __init__(self, stream=sys.stdout):
        self.stream = stream
        self.tty = stream.isatty()
        self.last_plain_s = -1.0
        self.closed = False
        self.lock = threading.Lock()

    def update(self, plant_status: dict) -> None:
        """From the plant's status file: sim_time_s, final_time_s, rtf."""
        if 'final_time_s' not in plant_status:
            return
        sim_s, total_s = plant_status['sim_time_s'], plant_status['final_time_s']
        with self.lock:
            text = (f'sil: t = {sim_s:7.2f} / {total_s:.2f} s simulated, real-time factor '
                    f'{plant_status["rtf"]:.2f}')
            if self.tty:
                self.stream.write('\r' + text + '   ')
                self.stream.flush()
            elif sim_s - self.last_plain_s >= 5.0 or sim_s >= total_s:
                self.last_plain_s = sim_s
                print(text, file=self.stream, flush=True)

    def done(self) -> None:
        if self.tty and not self.closed:
            self.closed = True
            self.stream.write('\n')
            self.stream.flush()


def format_summary(summary: dict) -> str:
    controller = summary['controller']
    if isinstance(controller, dict):
        controller = f"external: {controller['command']}"
    lines = [f"scenario {summary['scenario']} ({controller}, "
             f"{summary['mode']}, {summary['control_rate_hz']:g} Hz, "
             f"torque limit {summary['torque_limit']})"]
    if summary.get('law_torque_limit_differs_from_plant'):
        lines.append(f"law designs for a torque limit of {summary['law_torque_limit_Nm']:g} N m "
                     f"(differs from the plant's on purpose: law_torque_limit_Nm)")
    metrics = summary.get('metrics')
    if metrics:
        lines.append(f"{'channel':8s} {'settling [s]':>12s} {'max|e| [deg]':>13s} "
                     f"{'max|e| >8s':>11s} {'>8s quiet':>10s}")
        for name, channel in metrics['channels'].items():
            settle = channel['settling_time_s']
            settle_text = ('%.2f' % settle) if settle is not None else 'not settled'
            lines.append(f"{name:8s} {settle_text:>12s} "
                         f"{channel['max_abs_error_deg']:13.3f} "
                         f"{channel['max_abs_error_after_8s_deg'] or 0.0:11.3f} "
                         f"{channel['max_abs_error_after_8s_outside_maneuvers_deg'] or 0.0:10.3f}")
        lines.append(f"{'axis':8s} {'peak cmd [N m]':>15s} {'peak applied':>13s} "
                     f"{'saturated [s]':>14s} {'steady osc. [N m]':>18s}")
        for axis, torque in metrics['torque'].items():
            oscillation, share = (torque.get('steady_oscillation_pp_Nm'),
                                  torque.get('steady_oscillation_percent_of_limit'))
            lines.append(f"{axis:8s} {torque['peak_command_Nm']:15.4g} "
                         f"{torque['peak_applied_Nm']:13.4g} "
                         f"{torque['time_in_saturation_s']:14.2f} "
                         + (f"{'—':>18s}" if oscillation is None else f"{oscillation:18.4g}")
                         + ('' if share is None else f" ({share:.2f} % of limit)"))
        tracking = metrics['tracking']
        if metrics['duration_s'] < tracking['from_s']:
            verdict = f"n/a (the run ends before {tracking['from_s']:g} s)"
        else:
            verdict = (f"{'yes' if tracking['ok_everywhere'] else 'no'} (outside maneuvers: "
                       f"{'yes' if tracking['ok_outside_maneuvers'] else 'no'})")
        lines.append(f"tracking |e| < {tracking['bound_deg']} deg after {tracking['from_s']:g} s: "
                     f"{verdict}")
    timing = summary['timing']
    lines.append(f"wall time {timing['wall_s']:.2f} s (start-up {timing['startup_s']:.2f} s "
                 f"from launch to the first step, stepping {timing['stepping_s']:.2f} s); "
                 f"real-time factor {timing['rtf_stepping']:.2f} stepping, "
                 f"{timing['rtf_wall']:.2f} overall")
    counters = summary.get('plant_counters', {})
    quiet = ('steps', 'state', 'torque_commands_received', 'guidance_commands_received')
    notable = {k: v for k, v in counters.items() if k not in quiet and v not in ('0', 0)}
    if notable:
        lines.append('plant counters: ' + ', '.join(f'{k}={v}' for k, v in notable.items()))
    lines.append(f"recorded to {summary['mcap']} (state digest "
                 f"{summary['state_digest_sha256'][:16]})")
    return '\n'.join(lines)


def run(args) -> int:
    scenario = scenarios.apply_overrides(
        scenarios.load_scenario(args.scenario), controller=args.controller,
        guidance=args.guidance, duration_s=args.duration, rate_hz=args.rate,
        torque_limit=args.torque_limit, mode=args.mode, law_torque_limit=args.law_torque_limit,
        controller_command=args.controller_command, live=args.live, live_port=args.live_port,
        preset=args.preset, ablate=args.ablate)
    try:
        profile = load_profile(resolve_profile_path(scenario.guidance))
    except ProfileError as error:
        raise ConfigurationError(str(error)) from None
    if profile.duration_s < scenario.duration_s:
        print(f'sil: note: guidance profile ends at {profile.duration_s:g} s; the last command '
              f'is held until {scenario.duration_s:g} s', flush=True)
    run_dir = args.out or default_run_dir(scenario.name)
    progress = Progress()
    live = LiveNotice(run_dir) if scenario.live else None
    if args.engine == engines.DIRECT:
        print(f'sil: scenario {scenario.name} -> {run_dir} (direct engine)', flush=True)
    outcome = engines.fly_scenario(
        scenario, run_dir, engine=args.engine, recorder_params=args.recorder_param,
        domain_id=args.domain_id, guidance_replay=args.guidance_replay,
        report=not args.no_report,
        one_process=START_ORDER if args.composed else tuple(args.one_process),
        on_start=lambda domain: print(f'sil: scenario {scenario.name} -> {run_dir} '
                                      f'(ROS_DOMAIN_ID={domain})', flush=True),
        on_progress=progress.update if live is None else live.then(progress.update),
        on_summary=lambda summary: (progress.done(), print(format_summary(summary), flush=True)),
        log=lambda line: print(f'sil: {line}', flush=True))
    progress.done()
    if outcome.failure is not None:
        print(f'sil: FAILED: {outcome.failure} (logs in {os.path.join(run_dir, "logs")})',
              file=sys.stderr, flush=True)
        return outcome.exit_code
    print('sil: OK', flush=True)
    return EXIT_OK


class LiveNotice:
    """Says once where the recorder serves the run live (its status file's live_url)."""

    def __init__(self, run_dir: str):
        self.status_dir = os.path.join(run_dir, 'status')
        self.told = False

    def then(self, on_progress):
        def notify(status):
            if not self.told:
                url = (status_file.read(self.status_dir, 'recorder') or {}).get('live_url')
                if url:
                    self.told = True
                    print(f'sil: live view on {url} (Foxglove: Open connection, Foxglove '
                          f'WebSocket)', flush=True)
            on_progress(status)
        return notify


def _interrupt(signum, _frame):
    raise KeyboardInterrupt(f'signal {signum}')


def cli_main(program: str, parse, execute, argv=None) -> int:
    """An entry point's frame: options, SIGTERM as Ctrl-C, a ConfigurationError as one
    line and exit 2."""
    args = parse(sys.argv[1:] if argv is None else argv)
    # SIGTERM stops the graph as cleanly as Ctrl-C does (the nodes run in their own
    # sessions, so only this process can stop them).
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        return execute(args)
    except ConfigurationError as error:
        print(f'{program}: error: {error}', file=sys.stderr)
        return EXIT_USAGE


def main(argv=None) -> int:
    return cli_main('sil', parse_args, run, argv)


if __name__ == '__main__':
    sys.exit(main())
