"""``scripts/margins.sh``: stability margins of the controller in the seat, measured
through the loop (docs/margins.md).

For each amplitude, three runs (one axis excited in each: the loop at a time and the 3x3
response) with the plant's loop-break excitation (``rlv_plant.non_ideal.excitation``) from
``--at`` for ``--periods`` periods; each run's MCAP gives its broken-loop response
(``rlv_analysis.margins``), the report and the verdict ``rlv_analysis.margins_report``.
Through the graph by default (any controller: a shipped law, or ``--controller-command``
an external one); ``--engine direct`` where the controller allows it.

Exit 0: the requirement (``--require-gain-db``, ``--require-phase-deg``) holds on every
axis at every amplitude; 1: it does not (one line naming the worst axis and margin) or a
run failed; 2: bad usage (nothing flown).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from dataclasses import dataclass

import numpy as np
import yaml

from rlv_analysis import margins as measured
from rlv_analysis import margins_report
from rlv_analysis.run_data import read_stamped
from rlv_common import contract
from rlv_common.exit_codes import EXIT_FAILED, EXIT_OK, EXIT_USAGE
from rlv_common.params import ConfigurationError
from rlv_plant.non_ideal.excitation import MAX_PERIOD_S, MIN_PERIODS, multisine_harmonics
from rlv_sil import engines
from rlv_sil import scenario as scenarios

DEFAULT_AMPLITUDES_NM = (1.0e4, 3.16e4, 1.0e5)     # over a decade
DEFAULT_AT_S = 20.0            # after the reference guidance's last transition (16 s)
DEFAULT_PERIODS = 4            # the first is left out: 3 averaged


class UsageError(Exception):
    """Bad options: one line, exit 2."""


def parse_plant(words: list[str]) -> dict:
    """``KEY=VALUE`` plant overrides, values read as YAML (``actuator_delay_steps=2``)."""
    plant = {}
    for word in words:
        key, sep, value = word.partition('=')
        if not sep or not key:
            raise UsageError(f'--plant takes KEY=VALUE, got {word!r}')
        plant[key] = yaml.safe_load(value)
    return plant


@dataclass(frozen=True)
class Window:
    """The excitation of a measurement: where, how long, which lines."""

    at_s: float = DEFAULT_AT_S
    period_s: float = MAX_PERIOD_S
    periods: int = DEFAULT_PERIODS
    min_hz: float = 0.2
    max_hz: float = 40.0
    lines: int = 60

    def rows(self, axis: int, amplitude_Nm: float) -> dict:
        """The plant's excitation rows of the run that excites ``axis``."""
        amplitude = [0.0] * 3
        amplitude[axis] = amplitude_Nm
        return {'excitation_signal': 'multisine', 'excitation_amplitude_Nm': amplitude,
                'excitation_start_s': self.at_s,
                'excitation_duration_s': self.periods * self.period_s,
                'excitation_period_s': self.period_s, 'excitation_min_hz': self.min_hz,
                'excitation_max_hz': self.max_hz, 'excitation_lines': self.lines}

    @property
    def end_s(self) -> float:
        return self.at_s + self.periods * self.period_s


def excitation_scenario(base, window: Window, axis: int, amplitude_Nm: float,
                        plant: dict | None = None, **overrides):
    """``base`` with the excitation on ``axis``, ending with the window (ConfigurationError:
    bad keys)."""
    return scenarios.apply_overrides(base, duration_s=window.end_s, **overrides, plant={
        **(plant or {}), **window.rows(axis, amplitude_Nm)})


def fly_responses(base, window: Window, amplitude_Nm: float, work_dir: str, engine: str,
                  axes=measured.AXES, plant: dict | None = None, log=None, **overrides):
    """One run per axis of ``axes`` (each exciting that axis), its response from its MCAP:
    [(axis index, name, response, run_dir)]; RuntimeError for a run that failed."""
    flown = []
    for name in axes:
        axis = measured.AXES.index(name)
        run_dir = os.path.join(work_dir, name)
        scenario = excitation_scenario(base, window, axis, amplitude_Nm, plant, **overrides)
        outcome = engines.fly_scenario(scenario, run_dir, engine=engine, report=False)
        if outcome.failure is not None:
            raise RuntimeError(f'margins: the {name} run at {amplitude_Nm:g} N m failed: '
                               f'{outcome.failure}')
        flown.append((axis, name, measured.recorded_response(run_dir), run_dir))
        if log is not None:
            log(f'margins: {amplitude_Nm:g} N m on {name}: flown ({run_dir})')
    return flown


def scenario_margins(base, window: Window, amplitude_Nm: float, work_dir: str,
                     engine: str = engines.DIRECT) -> dict:
    """Loop-at-a-time margins of every axis of ``base`` (a campaign's sampled scenario):
    axis name -> ``Margins.as_dict()``."""
    period_s = 1.0 / base.control_rate_hz
    return {name: measured.axis_margins(response, axis, period_s).as_dict()
            for axis, name, response, _ in fly_responses(base, window, amplitude_Nm,
                                                         work_dir, engine)}


def flight_condition(run_dir: str, at_s: float) -> dict:
    """The commanded attitude and the air data at the window's start."""
    stamped, _ = read_stamped(run_dir, (contract.GUIDANCE_COMMAND, contract.AIR_DATA))
    at_ns = round(at_s * 1e9)

    def nearest(series):
        stamp = min(series, key=lambda s: abs(s - at_ns))
        return series[stamp]

    command = nearest(stamped[contract.GUIDANCE_COMMAND.name])
    air = nearest(stamped[contract.AIR_DATA.name]) if stamped[contract.AIR_DATA.name] else (
        float('nan'),) * 3
    return {'command_deg': [float(np.degrees(value)) for value in command],
            'mach': air[0], 'dynamic_pressure_Pa': air[1]}


def lines_of(response: measured.RunResponse, axis: int) -> dict:
    loop = measured.loop_at_a_time(response, axis)
    return {'frequency_hz': response.frequency_hz.tolist(), 'loop_re': loop.real.tolist(),
            'loop_im': loop.imag.tolist(), 'coherence': response.coherence[axis].tolist()}


def measure(args, log) -> dict:
    """Fly every run; the report's content (margins.json)."""
    window = window_of(args)
    base = scenarios.load_scenario(args.scenario)
    seat = {'controller': args.controller, 'controller_command': args.controller_command}
    control_period_s = 1.0 / base.control_rate_hz
    results, condition = [], None
    for number, amplitude in enumerate(args.amplitude):
        flown = fly_responses(base, window, amplitude, os.path.join(args.out, 'runs',
                                                                   f'a{number}'),
                              args.engine, args.axes, args.plant_overrides, log, **seat)
        if condition is None:
            condition = flight_condition(flown[0][3], args.at)
        responses = [response for _, _, response, _ in flown]
        results.append({
            'amplitude_Nm': amplitude,
            'axes': {name: measured.axis_margins(response, axis, control_period_s).as_dict()
                     for axis, name, response, _ in flown},
            'multiloop': (measured.multiloop_disk_margin(measured.loop_matrix(responses))
                          if len(responses) == 3 else None),
            'lines': {name: lines_of(response, axis) for axis, name, response, _ in flown}})
    requirement = {'gain_db': args.require_gain_db, 'phase_deg': args.require_phase_deg}
    return {
        'controller': args.controller_command or args.controller or base.controller,
        'scenario': args.scenario, 'engine': args.engine, 'at_s': args.at,
        'period_s': args.period, 'periods': args.periods,
        'window_s': args.periods * args.period, 'band_hz': [args.min_hz, args.max_hz],
        'lines': len(multisine_harmonics(args.min_hz, args.max_hz, args.period, args.lines)),
        'control_period_s': control_period_s, 'plant': args.plant_overrides,
        'axes': list(args.axes), 'condition': condition, 'requirement': requirement,
        'results': results,
        'amplitude_dependence': margins_report.amplitude_dependence(results),
        'verdict': margins_report.verdict(results, args.require_gain_db,
                                          args.require_phase_deg)}


def window_of(args) -> Window:
    return Window(args.at, args.period, args.periods, args.min_hz, args.max_hz, args.lines)


def axes_word(word: str) -> list[str]:
    names = [name for name in word.split(',') if name]
    unknown = [name for name in names if name not in measured.AXES]
    if unknown or not names:
        raise argparse.ArgumentTypeError(f'axes are {",".join(measured.AXES)}, got {word!r}')
    return [name for name in measured.AXES if name in names]


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='scripts/margins.sh', description=__doc__.split('\n')[0])
    p.add_argument('--scenario', default='case2', help='shipped scenario or YAML file')
    seat = p.add_mutually_exclusive_group()
    seat.add_argument('--controller', help="a law of the registry (default: the scenario's)")
    seat.add_argument('--controller-command', metavar='CMD',
                      help='an external controller process (graph engine only)')
    p.add_argument('--at', type=float, default=DEFAULT_AT_S, metavar='T_S',
                   help=f'excitation start, s (default {DEFAULT_AT_S:g}: after the reference '
                        f'guidance\'s transitions); the run ends with the window')
    p.add_argument('--amplitude', type=float, nargs='+', default=list(DEFAULT_AMPLITUDES_NM),
                   metavar='N_M', help='excitation peaks, N m, one set of runs each (default '
                                       '1e4 3.16e4 1e5: a decade)')
    p.add_argument('--period', type=float, default=MAX_PERIOD_S, metavar='S',
                   help='multisine period, s (default 5: 0.2 Hz lines)')
    p.add_argument('--periods', type=int, default=DEFAULT_PERIODS,
                   help=f'periods in the window (>= {MIN_PERIODS}; the first is left out)')
    p.add_argument('--min-hz', type=float, default=0.2)
    p.add_argument('--max-hz', type=float, default=40.0)
    p.add_argument('--lines', type=int, default=60, help='log-spaced lines asked')
    p.add_argument('--axes', default=','.join(measured.AXES), type=axes_word,
                   help='the axes to excite, one run each (default roll,pitch,yaw; all three '
                        'give the 3x3 response)')
    p.add_argument('--plant', nargs='*', default=[], metavar='KEY=VALUE',
                   help='plant overrides (e.g. measurement_delay_steps=2)')
    p.add_argument('--require-gain-db', type=float, default=6.0)
    p.add_argument('--require-phase-deg', type=float, default=45.0)
    p.add_argument('--engine', choices=(engines.GRAPH, engines.DIRECT), default=engines.GRAPH)
    p.add_argument('--out', default='margins', metavar='DIR')
    p.add_argument('--junit', metavar='FILE')
    return p


def commit_of_tree() -> str:
    from rlv_experiments.robustness import commit_of_tree as commit
    return commit()


def main(argv=None) -> int:
    words = sys.argv[1:] if argv is None else list(argv)
    args = parser().parse_args(words)        # argparse: exit 2 on bad usage
    try:
        args.plant_overrides = parse_plant(args.plant)
        if min(args.amplitude) <= 0.0:
            raise UsageError('--amplitude: every value must be > 0 N m')
        if args.periods < MIN_PERIODS:
            raise UsageError(f'--periods must be >= {MIN_PERIODS}')
        base = scenarios.load_scenario(args.scenario)
        for name in args.axes:    # every run's scenario is valid before anything flies
            scenario = excitation_scenario(
                base, window_of(args), measured.AXES.index(name), args.amplitude[0],
                args.plant_overrides, controller=args.controller,
                controller_command=args.controller_command)
            settings = scenarios.resolve_run(scenario, '', scenarios.GRAPH_ROLES)
            if args.engine == engines.DIRECT:
                from rlv_sil.engines.direct import refusal
                reason = refusal(settings)
                if reason:
                    raise UsageError(f'--engine direct: {reason}')
            from rlv_plant.plant_parameters import build_plant_model
            build_plant_model(settings.nodes[contract.PLANT])
    except (UsageError, ConfigurationError, ValueError) as error:
        print(f'scripts/margins.sh: error: {error}', file=sys.stderr)
        return EXIT_USAGE
    shutil.rmtree(os.path.join(args.out, 'runs'), ignore_errors=True)    # ours: flown again
    os.makedirs(args.out, exist_ok=True)
    try:
        report = measure(args, lambda line: print(line, flush=True))
    except (RuntimeError, ValueError) as error:
        print(f'{error}'.splitlines()[0], file=sys.stderr)
        return EXIT_FAILED
    report['command'] = ' '.join(['scripts/margins.sh', *words])
    report['commit'] = commit_of_tree()
    with open(os.path.join(args.out, 'margins.json'), 'w', encoding='utf-8') as handle:
        json.dump(report, handle, indent=1, default=float)
    with open(os.path.join(args.out, 'margins.md'), 'w', encoding='utf-8') as handle:
        handle.write(margins_report.render(report))
    margins_report.draw_figures(report, args.out)
    if args.junit:
        margins_report.write_junit(args.junit, report)
    print(report['verdict']['line'], flush=True)
    return EXIT_OK if report['verdict']['holds'] else EXIT_FAILED


if __name__ == '__main__':
    sys.exit(main())
