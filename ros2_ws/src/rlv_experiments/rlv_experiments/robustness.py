"""``scripts/robustness.sh``: the robustness margins non-ideal sensors and actuators reveal.

For each law in each of its presets (``paper``: every addition of the bench off, the seed's
law; ``bench``: as shipped; a law with no additions flies once), on the scenario of each
row (CABFTSMC and BOSMC on Case 2, the torque limit; ABFTSMC on Case 1, no limit, where it
tracks, and on Case 2), through the SIL engines (``rlv_sil.engines``; ``--engine direct``:
the direct engine, the same digests), the edge of tracking (``scripts/sil.sh``'s verdict)
along four axes, one non-ideality at a time:

- the largest measurement delay, to the step (``measurement_delay_steps``);
- the lowest actuator bandwidth, to 10 % (``actuator_bandwidth_hz``, every axis);
- the largest sensor noise, to 10 % (a factor on 0.05 deg of attitude and 0.2 deg/s of
  body-rate noise), one edge per ``sensor_seed``;
- the lowest actuator effectiveness, to 10 % (``actuator_effectiveness`` from t = 0);

under the reference disturbance and beside it a band-limited random one and a step
(``DISTURBANCES``), found by a bracketing search then bisection (tracking is taken as
monotonic along each axis: the search reports the edge it brackets), plus the steady-state
torque oscillation (the report's metric) against the noise level, every seed. Writes
docs/robustness.md (or ``--out``, the text: ``robustness_report``) and a JSON of every run.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

from rlv_experiments import robustness_report

LAWS = ('cabftsmc', 'abftsmc', 'bosmc')
# CABFTSMC and BOSMC on the limit they are compared under; ABFTSMC, which does not know the
# limit, where it tracks (Case 1) and on Case 2 too, to show what the limit does to it.
# Any other registered law (--laws, e.g. the baselines ndi_pi, indi) flies Case 2.
LAW_SCENARIOS = {'cabftsmc': ('case2',), 'abftsmc': ('case1', 'case2'), 'bosmc': ('case2',)}
OTHER_LAW_SCENARIOS = ('case2',)
DISTURBANCE_SCENARIO = 'case2'          # whose plant the disturbances' ranges are drawn for
NOISE_BASE = {'attitude_noise_std_deg': 0.05, 'body_rate_noise_std_degps': 0.2}
NOISE_LEVELS = (0.0, 0.5, 1.0, 2.0, 4.0)
NOISE_START = 0.5           # the noise search's first factor: its doublings are NOISE_LEVELS
SENSOR_SEEDS = 5
RESOLUTION = 1.1            # the continuous edges, to 10 %
SEARCH_BOUNDS = {'delay_steps': 40, 'bandwidth_hz': 0.05, 'noise_factor': 256.0,
                 'effectiveness': 0.01}
REFERENCE = 'reference_sinusoid'
# Plant overrides of each disturbance; magnitudes of the reference's order (robustness_report
# says why). The step comes after 8 s, where the verdict starts, before the first maneuver.
DISTURBANCES = {
    REFERENCE: {},
    'band_limited_random': {'disturbance_model': 'band_limited_random',
                            'disturbance_random_std_Nm': 1.0e4,
                            'disturbance_random_bandwidth_hz': 1.0,
                            'disturbance_random_seed': 0},
    'step': {'disturbance_model': 'step', 'disturbance_constant_Nm': [3.0e4] * 3,
             'disturbance_step_time_s': 9.0},
}


@dataclasses.dataclass(frozen=True)
class Subject:
    """One row: a law, its preset, the scenario it flies."""
    law: str
    preset: str
    scenario: str
    label: str
    additions: bool = True          # False: no additions, one law in every preset


def subjects(laws) -> list[Subject]:
    """Every (law, preset, scenario) row; a law without additions is one law in any preset."""
    from rlv_controller.laws import DEFAULT_PRESET, PRESETS, law_class
    rows = []
    for law in laws:
        with_additions = bool(law_class(law).ADDITIONS)
        for scenario in LAW_SCENARIOS.get(law, OTHER_LAW_SCENARIOS):
            for preset in PRESETS if with_additions else (DEFAULT_PRESET,):
                kind = f'{preset} preset' if with_additions else 'no additions: one law'
                rows.append(Subject(law, preset, scenario, f'{law.upper()} ({kind})',
                                    with_additions))
    return rows


def max_error_after_start(metrics: dict) -> float | None:
    """The largest |e| over channels from the verdict's start (deg)."""
    values = [channel.get('max_abs_error_after_8s_deg')
              for channel in metrics.get('channels', {}).values()]
    return max((v for v in values if v is not None), default=None)


class Flights:
    """Flies (subject, plant overrides) once each; remembers the verdicts."""

    def __init__(self, work_dir: str, duration_s: float, log, engine: str = 'graph'):
        self.work_dir, self.duration_s, self.log = work_dir, duration_s, log
        self.engine = engine
        self.flown: list[dict] = []
        self.by_key: dict[tuple, dict] = {}

    def fly(self, subject: Subject, plant: dict) -> dict:
        key = (subject, json.dumps(plant, sort_keys=True))
        if key in self.by_key:
            return self.by_key[key]
        from rlv_sil import engines
        from rlv_sil import scenario as scenarios
        scenario = scenarios.apply_overrides(
            scenarios.load_scenario(subject.scenario), controller=subject.law,
            duration_s=self.duration_s, plant=plant, preset=subject.preset)
        run_dir = os.path.join(self.work_dir, f'run_{len(self.flown):04d}')
        outcome = engines.fly_scenario(scenario, run_dir, report=False, engine=self.engine,
                                       record=self.engine == engines.GRAPH)
        metrics = (outcome.summary or {}).get('metrics') or {}
        tracking = metrics.get('tracking', {})
        result = {'law': subject.law, 'preset': subject.preset,
                  'scenario': subject.scenario, 'plant': plant,
                  'completed': outcome.failure is None,
                  'tracks': bool(outcome.failure is None and tracking.get('ok_everywhere')),
                  'failure': outcome.failure,
                  'max_error_after_8s_deg': max_error_after_start(metrics),
                  'steady_oscillation_pp_Nm': [
                      metrics['torque'][axis].get('steady_oscillation_pp_Nm')
                      for axis in metrics.get('torque', {})],
                  'torque_limit_Nm': metrics.get('torque_limit_Nm'),
                  'control_period_s': metrics.get('control_period_s'),
                  'first_maneuver_s': metrics.get('settling_window_end_s'),
                  'digest': (outcome.summary or {}).get('state_digest_sha256')}
        self.flown.append(result)
        self.by_key[key] = result
        shutil.rmtree(run_dir, ignore_errors=True)
        self.log(f'robustness: {subject.label} {subject.scenario} {plant}: '
                 f'{"tracks" if result["tracks"] else "does not"}'
                 f'{"" if result["completed"] else " (" + str(outcome.failure) + ")"}')
        return result


def largest_delay(tracks, limit: int = SEARCH_BOUNDS['delay_steps']) -> int:
    """The largest measurement delay (steps) that still tracks, the ideal (0) tracking."""
    good, bad = 0, 1
    while bad <= limit and tracks({'measurement_delay_steps': bad}):
        good, bad = bad, bad * 2
    if bad > limit:
        return limit
    while bad - good > 1:
        middle = (good + bad) // 2
        good, bad = (middle, bad) if tracks({'measurement_delay_steps': middle}) else (
            good, middle)
    return good


def edge(tracks, plant_of, start: float, towards_larger: bool, bound: float):
    """The last value of ``plant_of(value)`` that tracks, moving from ``start`` (near the
    ideal, which tracks) by factors of 2 towards ``bound``, then bisected (geometrically) to
    10 %; a text when ``start`` does not track."""
    if not tracks(plant_of(start)):
        return f'{"<" if towards_larger else ">"} {start:g}'
    factor = 2.0 if towards_larger else 0.5
    good, bad = start, start * factor
    while (bad <= bound if towards_larger else bad >= bound):
        if not tracks(plant_of(bad)):
            break
        good, bad = bad, bad * factor
    else:
        return good
    while max(good, bad) / min(good, bad) > RESOLUTION:
        middle = float(f'{math.sqrt(good * bad):.3g}')
        if middle in (good, bad):
            break
        good, bad = (middle, bad) if tracks(plant_of(middle)) else (good, middle)
    return good


def noise(level: float, seed: int) -> dict:
    """The sensor noise of ``level`` times the nominal, drawn with ``seed`` (none at 0)."""
    if not level:
        return {}
    return {**{name: value * level for name, value in NOISE_BASE.items()},
            'sensor_seed': seed}


def ideal_of(result: dict) -> dict:
    return {key: result.get(key) for key in (
        'tracks', 'completed', 'failure', 'max_error_after_8s_deg', 'torque_limit_Nm',
        'control_period_s', 'first_maneuver_s')}


def margins(flights, subject: Subject, disturbance: str, seeds: int) -> dict:
    """One row of a margin table: the ideal flight and the four edges (None: the ideal
    does not track); the noise edge once per seed."""
    base = DISTURBANCES[disturbance]

    def tracks(plant: dict) -> bool:
        return flights.fly(subject, {**base, **plant})['tracks']

    ideal = flights.fly(subject, dict(base))
    row = {'subject': dataclasses.asdict(subject), 'disturbance': disturbance,
           'ideal': ideal_of(ideal)}
    if not ideal['tracks']:
        return {**row, **{name: None for name in SEARCH_BOUNDS}}
    return {
        **row,
        'delay_steps': largest_delay(tracks),
        'bandwidth_hz': edge(tracks, lambda f: {'actuator_bandwidth_hz': f}, 200.0,
                             towards_larger=False, bound=SEARCH_BOUNDS['bandwidth_hz']),
        'noise_factor': [edge(tracks, lambda f, seed=seed: noise(f, seed), NOISE_START,
                              towards_larger=True, bound=SEARCH_BOUNDS['noise_factor'])
                         for seed in range(seeds)],
        'effectiveness': edge(tracks, lambda e: {'actuator_effectiveness': e}, 0.9,
                              towards_larger=False, bound=SEARCH_BOUNDS['effectiveness']),
    }


def oscillation(flights, subject: Subject, seeds: int) -> dict:
    """The steady torque oscillation (per axis) and the verdict at each noise level, each
    seed (one flight without noise), under the reference disturbance; nothing to measure
    when the ideal does not track."""
    row = {'subject': dataclasses.asdict(subject), 'by_level': None}
    if not flights.fly(subject, {})['tracks']:
        return row
    row['by_level'] = {}
    for level in NOISE_LEVELS:
        flown = [flights.fly(subject, noise(level, seed))
                 for seed in (range(seeds) if level else (0,))]
        row['by_level'][str(level)] = [{'pp_Nm': result['steady_oscillation_pp_Nm'],
                                        'tracks': result['tracks']} for result in flown]
    return row


def disturbance_ranges(duration_s: float) -> dict:
    """Each disturbance's parameters and per-axis values over the run (1 ms grid): at the
    start and end, least and largest, and whether it only rises."""
    from rlv_common.params import defaults
    from rlv_plant.plant_parameters import PARAMETERS, disturbance_of
    from rlv_sil import scenario as scenarios
    plant = {**defaults(PARAMETERS), **scenarios.load_scenario(DISTURBANCE_SCENARIO).plant}
    ranges = {}
    steps = int(round(duration_s * 1000.0))
    for name, overrides in DISTURBANCES.items():
        values = {**plant, **overrides}
        model = disturbance_of(values)
        samples = [[float(v) for v in model.torque_Nm(k * 1e-3)] for k in range(steps + 1)]
        axes = list(zip(*samples))
        ranges[name] = {
            'parameters': {key: value for key, value in values.items()
                           if key.startswith('disturbance_')},
            'start_Nm': samples[0], 'end_Nm': samples[-1],
            'min_Nm': [min(axis) for axis in axes], 'max_Nm': [max(axis) for axis in axes],
            'only_rises': all(b >= a for axis in axes for a, b in zip(axis, axis[1:]))}
    return ranges


def commit_of_tree() -> str:
    try:
        head = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(['git', 'status', '--porcelain', '--', 'ros2_ws'],
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return 'unknown'
    return head + (' with uncommitted changes' if dirty else '')


def measure(flights, laws, seeds: int) -> dict:
    """Every table's rows: margins per disturbance, oscillation per subject."""
    rows = subjects(laws)
    return {'margins': [margins(flights, subject, disturbance, seeds)
                        for disturbance in DISTURBANCES for subject in rows],
            'oscillation': [oscillation(flights, subject, seeds) for subject in rows]}


def json_text(saved: dict) -> str:
    """The saved results as JSON, a line per key and per element of a list (a run, a row)."""
    lines = []
    for key, value in saved.items():
        if isinstance(value, list):
            body = ',\n'.join('  ' + json.dumps(item, default=str) for item in value)
            lines.append(f' {json.dumps(key)}: [\n{body}\n ]')
        else:
            lines.append(f' {json.dumps(key)}: {json.dumps(value, default=str)}')
    return '{\n' + ',\n'.join(lines) + '\n}\n'


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='scripts/robustness.sh', description=__doc__
                                     .split('\n')[0])
    parser.add_argument('--out', default=os.path.join('docs', 'robustness.md'))
    parser.add_argument('--laws', default=','.join(LAWS))
    parser.add_argument('--duration', type=float, default=20.0, metavar='S')
    parser.add_argument('--seeds', type=int, default=SENSOR_SEEDS, metavar='N',
                        help=f'sensor-noise seeds 0..N-1 (default {SENSOR_SEEDS})')
    parser.add_argument('--engine', choices=sorted(robustness_report.ENGINE_WORDS),
                        default='graph',
                        help='graph (default) or direct: the same digests, ~50x faster')
    parser.add_argument('--render-only', action='store_true',
                        help="rewrite the report from OUT's JSON (the runs it holds), flying "
                             "nothing")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.seeds < 1:
        parser.error('--seeds: at least 1')
    json_path = os.path.splitext(args.out)[0] + '.json'
    if args.render_only:
        with open(json_path, encoding='utf-8') as handle:
            saved = json.load(handle)
    else:
        from rlv_controller.laws import law_names
        laws = [law for law in args.laws.split(',') if law]
        unknown = sorted(set(laws) - set(law_names()))
        if unknown:
            parser.error(f'--laws: unknown {", ".join(unknown)}; known: '
                         f'{", ".join(law_names())}')
        work_dir = tempfile.mkdtemp(prefix='robustness-')
        flights = Flights(work_dir, args.duration, lambda line: print(line, flush=True),
                          args.engine)
        started = time.monotonic()
        try:
            results = measure(flights, laws, args.seeds)
        finally:
            shutil.rmtree(work_dir, ignore_errors=True)
        words = sys.argv[1:] if argv is None else list(argv)
        saved = {'command': ' '.join(['scripts/robustness.sh', *words]),
                 'commit': commit_of_tree(), 'duration_s': args.duration,
                 'engine': args.engine, 'seeds': args.seeds,
                 'wall_s': time.monotonic() - started,
                 'date': f'{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d}',
                 'scenarios': scenario_descriptions(laws),
                 'disturbances': disturbance_ranges(args.duration),
                 'noise_base': NOISE_BASE, 'search_bounds': SEARCH_BOUNDS,
                 'resolution': RESOLUTION,
                 **results, 'runs': flights.flown}
        with open(json_path, 'w', encoding='utf-8') as handle:
            handle.write(json_text(saved))
    with open(args.out, 'w', encoding='utf-8') as handle:
        handle.write(robustness_report.render(saved))
    print(f'robustness: wrote {args.out} ({len(saved["runs"])} runs)', flush=True)
    return 0


def scenario_descriptions(laws) -> dict:
    from rlv_sil import scenario as scenarios
    names = sorted({name for law in laws for name in LAW_SCENARIOS[law]})
    return {name: scenarios.load_scenario(name).description for name in names}


if __name__ == '__main__':
    sys.exit(main())
