"""``scripts/robustness.sh``: the robustness margins non-ideal sensors and actuators reveal.

For each law (CABFTSMC, ABFTSMC, BOSMC) on Case 2, through the whole graph
(``rlv_sil.engines``; ``--engine direct``: the direct engine, the same digests), the edge
of tracking (``scripts/sil.sh``'s verdict: |e| < 0.5 deg after 8 s on every channel) along
four axes, one non-ideality at a time:

- the largest measurement delay, to the step (``measurement_delay_steps``);
- the lowest actuator bandwidth, to 10 % (``actuator_bandwidth_hz``, every axis);
- the largest sensor noise, to 10 % (a factor on 0.05 deg of attitude and 0.2 deg/s of
  body-rate noise, ``sensor_seed`` 0);
- the lowest actuator effectiveness, to 10 % (``actuator_effectiveness`` from t = 0);

found by a bracketing search then bisection (tracking is taken as monotonic along each
axis: the search reports the edge it brackets), plus the steady-state torque oscillation
(the report's metric, peak to peak after 8 s outside maneuvers) against the noise level.
Writes docs/robustness.md (or ``--out``) and a JSON of every run flown.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

from rlv_sil import engines
from rlv_sil import scenario as scenarios

LAWS = ('cabftsmc', 'abftsmc', 'bosmc')
NOISE_BASE = {'attitude_noise_std_deg': 0.05, 'body_rate_noise_std_degps': 0.2}
NOISE_LEVELS = (0.0, 0.5, 1.0, 2.0, 4.0)
RESOLUTION = 1.1            # the continuous edges, to 10 %


class Flights:
    """Flies (law, plant overrides) through the graph once each; remembers the verdicts."""

    def __init__(self, work_dir: str, duration_s: float, log, engine: str = 'graph'):
        self.work_dir, self.duration_s, self.log = work_dir, duration_s, log
        self.engine = engine
        self.flown: list[dict] = []

    def fly(self, law: str, plant: dict) -> dict:
        for done in self.flown:
            if done['law'] == law and done['plant'] == plant:
                return done
        scenario = scenarios.apply_overrides(scenarios.load_scenario('case2'), controller=law,
                                             duration_s=self.duration_s, plant=plant)
        run_dir = os.path.join(self.work_dir, f'run_{len(self.flown):03d}')
        outcome = engines.fly_scenario(scenario, run_dir, report=False, engine=self.engine,
                                       record=self.engine == engines.GRAPH)
        metrics = (outcome.summary or {}).get('metrics') or {}
        tracking = metrics.get('tracking', {})
        oscillation = [metrics['torque'][axis].get('steady_oscillation_pp_Nm')
                       for axis in metrics.get('torque', {})]
        result = {'law': law, 'plant': plant, 'completed': outcome.failure is None,
                  'tracks': bool(outcome.failure is None and tracking.get('ok_everywhere')),
                  'failure': outcome.failure,
                  'steady_oscillation_pp_Nm': oscillation,
                  'digest': (outcome.summary or {}).get('state_digest_sha256')}
        self.flown.append(result)
        shutil.rmtree(run_dir, ignore_errors=True)
        self.log(f'robustness: {law} {plant}: {"tracks" if result["tracks"] else "does not"}'
                 f'{"" if result["completed"] else " (" + str(outcome.failure) + ")"}')
        return result


def largest_delay(flights: Flights, law: str, limit: int = 40) -> int | None:
    """The largest measurement delay (steps) that still tracks (None: not even 0)."""
    if not flights.fly(law, {})['tracks']:
        return None
    good, bad = 0, 1
    while bad <= limit and flights.fly(law, {'measurement_delay_steps': bad})['tracks']:
        good, bad = bad, bad * 2
    if bad > limit:
        return limit
    while bad - good > 1:
        middle = (good + bad) // 2
        good, bad = (middle, bad) if flights.fly(
            law, {'measurement_delay_steps': middle})['tracks'] else (good, middle)
    return good


def edge(flights: Flights, law: str, plant_of, start: float, towards_larger: bool,
         bound: float):
    """The last value of ``plant_of(value)`` that tracks, moving from ``start`` (near the
    ideal) by factors of 2 towards ``bound``, then bisected (geometrically) to 10 %; None
    when not even the ideal tracks, a text when ``start`` does not."""
    if not flights.fly(law, {})['tracks']:
        return None
    if not flights.fly(law, plant_of(start))['tracks']:
        return f'{"<" if towards_larger else ">"} {start:g}'
    factor = 2.0 if towards_larger else 0.5
    good, bad = start, start * factor
    while (bad <= bound if towards_larger else bad >= bound):
        if not flights.fly(law, plant_of(bad))['tracks']:
            break
        good, bad = bad, bad * factor
    else:
        return good
    while max(good, bad) / min(good, bad) > RESOLUTION:
        middle = math.sqrt(good * bad)
        middle = float(f'{middle:.3g}')
        if middle in (good, bad):
            break
        good, bad = (middle, bad) if flights.fly(law, plant_of(middle))['tracks'] else (
            good, middle)
    return good


def noise(level: float) -> dict:
    return {name: value * level for name, value in NOISE_BASE.items()} if level else {}


def margins(flights: Flights, law: str) -> dict:
    return {
        'delay_steps': largest_delay(flights, law),
        'bandwidth_hz': edge(flights, law, lambda f: {'actuator_bandwidth_hz': f}, 200.0,
                             towards_larger=False, bound=0.05),
        'noise_factor': edge(flights, law, noise, 0.125, towards_larger=True, bound=256.0),
        'effectiveness': edge(flights, law, lambda e: {'actuator_effectiveness': e}, 0.9,
                              towards_larger=False, bound=0.01),
        'oscillation_vs_noise': {level: flights.fly(law, noise(level))
                                 ['steady_oscillation_pp_Nm'] for level in NOISE_LEVELS},
    }


def text(value, unit: str = '', none: str = 'does not track even ideal') -> str:
    if value is None:
        return none
    if isinstance(value, str):
        return f'{value}{unit}'
    return f'{value:g}{unit}'


def commit_of_tree() -> str:
    try:
        head = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(['git', 'status', '--porcelain', '--', 'ros2_ws'],
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return 'unknown'
    return head + (' with uncommitted changes' if dirty else '')


ENGINE_WORDS = {'graph': 'each through the whole graph: plant, guidance, controller, recorder',
                'direct': 'each in the direct engine, whose state digests are the graph\'s '
                          '(docs/design.md §11)'}


def render(results: dict, command: str, flown: int, duration_s: float, commit: str,
           date: str, engine: str = 'graph') -> str:
    lines = [
        '# Robustness margins: non-ideal sensors and actuators on Case 2', '',
        f'Made by `{command}` at commit {commit} on {date} ({flown} runs of '
        f'{duration_s:g} s, {ENGINE_WORDS[engine]}). One non-ideality at a time; '
        f'everything else is the reference scenario '
        f'(J = 1.2 J0, the reference disturbance, |u| <= 3e5 N m). "Tracks" is '
        f'`scripts/sil.sh`\'s verdict: |e| < 0.5 deg after 8 s on every channel.', '',
        '| law | largest measurement delay | lowest actuator bandwidth | largest noise '
        '(factor on 0.05 deg, 0.2 deg/s) | lowest actuator effectiveness |',
        '|---|---|---|---|---|']
    for law, margin in results.items():
        lines.append(f"| {law.upper()} | {text(margin['delay_steps'], ' steps')} | "
                     f"{text(margin['bandwidth_hz'], ' Hz')} | "
                     f"{text(margin['noise_factor'], '×')} | "
                     f"{text(margin['effectiveness'])} |")
    lines += ['', 'Delay to the step; bandwidth, noise and effectiveness to 10 % (the value '
              'shown tracks; 10 % beyond it does not, or the search bound was reached: 40 '
              'steps, 0.05 Hz, 256×, 0.01).', '',
              '## Steady-state torque oscillation against sensor noise', '',
              'Peak to peak after 8 s outside maneuvers, N m, roll / pitch / yaw (the metric '
              'of every report, `rlv_analysis.metrics`).', '',
              '| law | ' + ' | '.join(f'noise ×{level:g}' for level in NOISE_LEVELS) + ' |',
              '|---|' + '---|' * len(NOISE_LEVELS)]
    for law, margin in results.items():
        cells = []
        for level in NOISE_LEVELS:
            values = {float(key): value for key, value in
                      margin['oscillation_vs_noise'].items()}[level]
            cells.append(' / '.join('—' if v is None else f'{v:.3g}' for v in values)
                         if values else '—')
        lines.append(f'| {law.upper()} | ' + ' | '.join(cells) + ' |')
    lines += ['', '## What it means for the paper\'s claims', '',
              meaning(results), '']
    return '\n'.join(lines)


def meaning(results: dict) -> str:
    cab = results.get('cabftsmc', {})
    parts = ['The paper shows its laws with an ideal measurement and an instant actuator. '
             'The table puts numbers on what that assumption hides.']
    if cab.get('delay_steps') is not None:
        parts.append(f"CABFTSMC, the paper's Case 2 law, still tracks with "
                     f"{cab['delay_steps']} steps ({cab['delay_steps'] * 10} ms) of "
                     f"measurement delay, an actuator as slow as "
                     f"{text(cab['bandwidth_hz'], ' Hz')}, "
                     f"{text(cab['noise_factor'], '×')} the nominal noise and "
                     f"{text(cab['effectiveness'])} of its torque.")
    failing = [law.upper() for law, margin in results.items() if margin['delay_steps'] is None]
    if failing:
        parts.append(f"{' and '.join(failing)} {'does' if len(failing) == 1 else 'do'} not "
                     f"track Case 2 even with ideal sensors and actuators (the torque limit "
                     f"clips a law that does not know it: the paper's Case 1c point), so no "
                     f"margin exists to measure.")
    oscillation = {law: {float(level): max((v for v in values if v is not None), default=None)
                         for level, values in margin['oscillation_vs_noise'].items()}
                   for law, margin in results.items()}
    cab_osc, bo_osc = oscillation.get('cabftsmc', {}), oscillation.get('bosmc', {})
    if cab_osc.get(0.0) and cab_osc.get(1.0):
        parts.append(f"The paper's smoothness claim does not survive the sensors: CABFTSMC's "
                     f"steady torque oscillation (largest axis) grows from {cab_osc[0.0]:.3g} "
                     f"N m without noise to {cab_osc[1.0]:.3g} N m at the nominal noise "
                     f"({cab_osc[1.0] / cab_osc[0.0]:.0f}×)"
                     + (f", {cab_osc[1.0] / bo_osc[0.0]:.0%} of BOSMC's noise-free chattering "
                        f"({bo_osc[0.0]:.3g} N m), the paper's example of a chattering law: "
                        f"the Levant differentiators and the switching terms turn measurement "
                        f"noise into torque; it still tracks." if bo_osc.get(0.0) else '.'))
    parts.append('The finite-time and saturation claims are about the ideal loop; the margins '
                 'above are the bench\'s measurement, not a claim of the paper.')
    return ' '.join(parts)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='scripts/robustness.sh', description=__doc__
                                     .split('\n')[0])
    parser.add_argument('--out', default=os.path.join('docs', 'robustness.md'))
    parser.add_argument('--laws', default=','.join(LAWS))
    parser.add_argument('--duration', type=float, default=20.0, metavar='S')
    parser.add_argument('--engine', choices=sorted(ENGINE_WORDS), default='graph',
                        help='graph (default) or direct: the same digests, ~50x faster')
    parser.add_argument('--render-only', action='store_true',
                        help="rewrite the report from OUT's JSON (the runs it holds), flying "
                             "nothing")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    json_path = os.path.splitext(args.out)[0] + '.json'
    if args.render_only:
        with open(json_path, encoding='utf-8') as handle:
            saved = json.load(handle)
    else:
        laws = [law for law in args.laws.split(',') if law]
        work_dir = tempfile.mkdtemp(prefix='robustness-')
        flights = Flights(work_dir, args.duration, lambda line: print(line, flush=True),
                          args.engine)
        try:
            results = {law: margins(flights, law) for law in laws}
        finally:
            shutil.rmtree(work_dir, ignore_errors=True)
        words = sys.argv[1:] if argv is None else list(argv)
        saved = {'command': ' '.join(['scripts/robustness.sh', *words]),
                 'commit': commit_of_tree(), 'duration_s': args.duration,
                 'engine': args.engine,
                 'date': f'{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d}',
                 'margins': results, 'runs': flights.flown}
        with open(json_path, 'w', encoding='utf-8') as handle:
            json.dump(saved, handle, indent=1, default=str)
    with open(args.out, 'w', encoding='utf-8') as handle:
        handle.write(render(saved['margins'], saved['command'], len(saved['runs']),
                            saved['duration_s'], saved['commit'], saved['date'],
                            saved.get('engine', 'graph')))
    print(f'robustness: wrote {args.out} ({len(saved["runs"])} runs)', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
