"""``scripts/margins.sh --document``: docs/margins.md, the shipped laws' margins measured
through the loop on the reference trajectory, beside docs/robustness.md's simulated edges.

Each law of Case 2 at two flight conditions of the reference guidance (``CONDITIONS``:
each window inside a hold of the command, after the transient), three amplitudes over a
decade, one run per axis (``rlv_experiments.margins``); the added-delay check (one step
of measurement delay, then one of actuator delay, on CABFTSMC and BOSMC); the edges of
docs/robustness.json set beside the delay margin and the lower gain margin. Writes OUT
(default docs/margins.md) and its JSON, which holds one run's request and state digest
for tests/unit/test_generated_docs_are_fresh.py.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shutil
import sys
import tempfile

from rlv_analysis.margins import AXES
from rlv_analysis.margins_report import text
from rlv_experiments import margins as command
from rlv_experiments import robustness
from rlv_experiments.robustness import commit_of_tree
from rlv_plant.non_ideal.actuator import MAX_EFFECTIVENESS
from rlv_sil import engines

LAWS = ('cabftsmc', 'bosmc', 'abftsmc')
AMPLITUDES_NM = ('1e4', '3.16e4', '1e5')
# (name, what it is, scripts/margins.sh window options): the reference guidance holds
# alpha_c 10 deg, sigma_c 20 deg until 10 s and alpha_c 8 deg, sigma_c -20 deg from 16 s.
CONDITIONS = (
    ('first hold', 'alpha_c 10 deg, sigma_c 20 deg, 4-10 s (periods of 1.5 s: lines from '
     '0.67 Hz)', ['--at', '4', '--period', '1.5', '--periods', '4', '--min-hz', '0.6667']),
    ('after the reversals', 'alpha_c 8 deg, sigma_c -20 deg, 20-40 s (the run lengthened to '
     '40 s; periods of 5 s: lines from 0.2 Hz)', ['--at', '20']),
)
DELAY_LAWS = ('cabftsmc', 'bosmc')
DELAY_AMPLITUDE = '3.16e4'
# one step each way; two steps of measurement delay is the configuration where
# docs/robustness.md found CABFTSMC and BOSMC still tracking (3 do not)
DELAY_CHECKS = (('measurement_delay_steps', 1), ('actuator_delay_steps', 1),
                ('measurement_delay_steps', 2))
DELAY_TOLERANCE = 0.05


def flown(law: str, options: list[str], out: str, engine: str, plant=()) -> dict:
    """One scripts/margins.sh measurement in this process; its margins.json content."""
    words = ['--controller', law, '--engine', engine, '--out', out, *options,
             *(['--plant', *plant] if plant else [])]
    args = command.parser().parse_args(words)
    args.plant_overrides = command.parse_plant(args.plant)
    report = command.measure(args, lambda line: print(line, flush=True))
    report['command'] = ' '.join(['scripts/margins.sh', *words])
    return report


def upper_effectiveness_edges(engine: str, work_dir: str) -> dict:
    """The largest actuator effectiveness (> 1, from t = 0) with which each law still
    tracks Case 2, found as docs/robustness.md finds the lowest (robustness.edge: doubling
    from 1.25, then bisection to 10 %; at most MAX_EFFECTIVENESS): the simulated edge the
    upper gain margin stands beside."""
    flights = robustness.Flights(work_dir, 20.0, lambda line: print(line, flush=True), engine)
    return {law: robustness.edge(flights, law, lambda e: {'actuator_effectiveness': e}, 1.25,
                                 towards_larger=True, bound=MAX_EFFECTIVENESS)
            for law in LAWS}


def digest_of(run_dir: str) -> str:
    with open(os.path.join(run_dir, 'summary.json'), encoding='utf-8') as handle:
        return json.load(handle)['state_digest_sha256']


def measure_all(engine: str, work_dir: str) -> dict:
    laws = {}
    freshness = None
    for law in LAWS:
        laws[law] = []
        for number, (name, what, options) in enumerate(CONDITIONS):
            out = os.path.join(work_dir, f'{law}_{number}')
            try:
                report = flown(law, [*options, '--amplitude', *AMPLITUDES_NM], out, engine)
            except RuntimeError as error:
                # A law that loses the vehicle under the excitation has no margins to show.
                laws[law].append({'condition': name, 'what': what, 'failure': str(error)})
                continue
            laws[law].append({'condition': name, 'what': what, 'report': report})
            if freshness is None:
                freshness = {'controller': law, 'options': options,
                             'amplitude_Nm': float(AMPLITUDES_NM[0]), 'axis': AXES[0],
                             'state_digest_sha256': digest_of(
                                 os.path.join(out, 'runs', 'a0', AXES[0]))}
    delays = {}
    for law in DELAY_LAWS:
        options = [*CONDITIONS[1][2], '--amplitude', DELAY_AMPLITUDE]
        base = next((entry['report'] for entry in laws[law]
                     if entry['condition'] == CONDITIONS[1][0] and 'report' in entry), None)
        if base is None:
            continue
        delays[law] = {'base': base['results'][AMPLITUDES_NM.index(DELAY_AMPLITUDE)]['axes'],
                       'added': {}}
        for key, steps in DELAY_CHECKS:
            out = os.path.join(work_dir, f'{law}_{key}_{steps}')
            report = flown(law, options, out, engine, [f'{key}={steps}'])
            delays[law]['added'][f'{key} = {steps}'] = {
                'steps': steps, 'axes': report['results'][0]['axes']}
    return {'laws': laws, 'delays': delays, 'freshness': freshness}


def worst(report_result: dict, key: str, pick=min):
    values = [m[key] for m in report_result['axes'].values() if m[key] is not None]
    return pick(values) if values else None


def law_section(law: str, entries: list[dict]) -> list[str]:
    lines = [f'### {law.upper()}', '']
    for entry in entries:
        if 'failure' in entry:
            lines += [f'**{entry["condition"]}** ({entry["what"]}): no margins: '
                      f'{entry["failure"]}.', '']
            continue
        report = entry['report']
        condition = report['condition']
        lines += [f'**{entry["condition"]}** ({entry["what"]}; at {report["at_s"]:g} s: Mach '
                  f'{condition["mach"]:.2f}, dynamic pressure '
                  f'{condition["dynamic_pressure_Pa"]:.0f} Pa)', '',
                  '| amplitude N m | axis | lower GM dB | upper GM dB | PM deg | delay margin '
                  'steps | disk alpha | disk GM dB / PM deg | lines left out |',
                  '|---|---|---|---|---|---|---|---|---|']
        for result in report['results']:
            for axis, m in result['axes'].items():
                lines.append(
                    f'| {result["amplitude_Nm"]:g} | {axis} | {text(m["lower_gain_margin_db"])}'
                    f' | {text(m["upper_gain_margin_db"])} | {text(m["phase_margin_deg"])} | '
                    f'{text(m["delay_margin_steps"], 2, "-")} | {m["disk_margin"]:.3f} | '
                    f'{text(m["disk_gain_margin_db"])} / {text(m["disk_phase_margin_deg"])} | '
                    f'{m["lines_left_out"]} |')
        moved = report['amplitude_dependence']
        lines += ['', ('Moves with the amplitude (> 3 dB / 10 deg): ' + '; '.join(moved) + '.')
                  if moved else 'No margin moves by more than 3 dB / 10 deg with the '
                                'amplitude.',
                  f'Requirement 6 dB / 45 deg: {report["verdict"]["line"]}.', '']
    return lines


def delay_section(delays: dict, period_s: float) -> tuple[list[str], list[str]]:
    lines = ['## Added delay: the delay margin should fall by N T', '',
             f'{DELAY_AMPLITUDE} N m, after the reversals; one step (T = {period_s * 1e3:g} ms) '
             f'added, delay margin in s, and its fall as a fraction of N T (1: the loop moved '
             f'by exactly the delay; the check asks 1 within {DELAY_TOLERANCE:.0%}).', '',
             '| law | added | roll | pitch | yaw |', '|---|---|---|---|---|']
    verdicts = []
    for law, check in delays.items():
        base = check['base']
        lines.append(f'| {law.upper()} | none | ' + ' | '.join(
            text(base[axis]['delay_margin_s'], 4) for axis in AXES) + ' |')
        for key, added in check['added'].items():
            cells = []
            for axis in AXES:
                before, after = base[axis]['delay_margin_s'], added['axes'][axis][
                    'delay_margin_s']
                fall = (before - after) / (added['steps'] * period_s)
                cells.append(f'{after:.4f} ({fall:.2f})')
                verdicts.append(abs(fall - 1.0) <= DELAY_TOLERANCE)
            lines.append(f'| {law.upper()} | {key} | ' + ' | '.join(cells) + ' |')
    return lines, verdicts


def upper_edge_text(edge) -> str:
    if edge == MAX_EFFECTIVENESS:
        return f'>= {MAX_EFFECTIVENESS:g} (tracks at every factor tried)'
    return text(edge, 3, 'does not track')


def edges_section(laws: dict, robustness: dict, upper_edges: dict) -> list[str]:
    lines = ['## Beside the simulated edges of docs/robustness.md', '',
             'The delay margin (smallest over the axes) against the largest measurement delay '
             'that still tracks; the lower gain margin (smallest reduction over the axes) as '
             'a factor 10^(GM/20) against the lowest actuator effectiveness that still tracks '
             '(known to its 10 % search step). After the reversals, the three amplitudes.', '',
             'The upper gain margin likewise against the largest effectiveness above 1 that '
             f'still tracks (searched up to {MAX_EFFECTIVENESS:g}).', '',
             '| law | delay margin steps | simulated: tracks / not | lower GM as a factor | '
             'simulated effectiveness edge | upper GM as a factor | simulated upper edge |',
             '|---|---|---|---|---|---|---|']
    for law, entries in laws.items():
        edge = robustness.get(law, {})
        if 'report' not in entries[-1]:
            lines.append(f'| {law.upper()} | no margins (its run failed) | | | | | |')
            continue
        report = entries[-1]['report']
        margins_steps = [worst(result, 'delay_margin_steps') for result in report['results']]
        factors, uppers = [], []
        for result in report['results']:
            lower = worst(result, 'lower_gain_margin_db', max)
            factors.append(None if lower is None else 10 ** (lower / 20.0))
            upper = worst(result, 'upper_gain_margin_db')
            uppers.append(None if upper is None else 10 ** (upper / 20.0))
        upper_edge = upper_edges.get(law, 'not searched')
        delay_edge = edge.get('delay_steps')
        lines.append(
            f'| {law.upper()} | {" / ".join(text(v, 2, "-") for v in margins_steps)} | '
            f'{"does not track" if delay_edge is None else f"{delay_edge} / {delay_edge + 1}"}'
            f' | {" / ".join(text(v, 2, "none") for v in factors)} | '
            f'{text(edge.get("effectiveness"), 3, "does not track")} | '
            f'{" / ".join(text(v, 2, "none in band") for v in uppers)} | '
            f'{upper_edge_text(upper_edge)} |')
    return lines


def render(saved: dict) -> str:
    laws = saved['laws']
    period_s = laws['cabftsmc'][-1]['report']['control_period_s']
    cab = laws['cabftsmc'][-1]['report']['results']
    delay_lines, delay_verdicts = delay_section(saved['delays'], period_s)
    lines = ['# Stability margins measured through the loop', '',
             f'Made by `{saved["command"]}` at commit {saved["commit"]} on {saved["date"]} '
             f'({saved["engine"]} engine, whose state digests are the graph\'s). Case 2 (J = '
             f'1.2 J0, the reference disturbance, |u| <= 3e5 N m); the loop-break excitation '
             f'(a Schroeder multisine) added to the commanded torque at the plant input, one '
             f'axis per run, three peaks over a decade; L = -C/U per line, the other loops '
             f'closed (docs/design.md §14, `rlv_analysis.margins`). GM: gain margin (lower: '
             f'the reduction that destabilises, negative dB; "none in band": no phase '
             f'crossover over the lines); PM: phase margin; delay margin = PM / w_gc, in '
             f'control steps of 10 ms; disk: the balanced disk margin alpha and its gain / '
             f'phase margins from the measured S and T.', '', '## The laws', '']
    for law, entries in laws.items():
        lines += law_section(law, entries)
    lines += delay_lines
    holds = all(delay_verdicts)
    bosmc = saved['delays'].get('bosmc', {}).get('base', {})
    relay = bosmc and all((m['delay_margin_s'] or 0.0) == 0.0 for m in bosmc.values())
    lines += ['', ('The added-delay check holds on every axis.' if holds else
                   'The added-delay check does not hold within 5 %: the delay margins fall by '
                   'less (or more) than the delay added. A delay added to a linear loop moves '
                   'its phase by -w T and nothing else (the PD of the validation: the fall is '
                   'T within 0.1 %, tests/unit/test_margins.py); a sliding-mode law with '
                   'adaptive gains and Levant differentiators answers the changed loop with a '
                   'changed describing function (its phase at the crossover moves by a few '
                   'degrees, the crossover frequency does not), so the delay margin measured '
                   'at one amplitude is not the delay the loop can take.')
              + (' BOSMC has no delay margin to lower: its loop sits on the -1 point '
                 'already (phase margins within a degree or two of 0 at its gain '
                 'crossovers, several lines incoherent): a relay law in its chattering '
                 'limit cycle, whose describing function meets -1 at the oscillation by '
                 'definition; the added delay moves the limit cycle, not a margin.'
                 if relay else ''), '']
    lines += edges_section(laws, saved['robustness'], saved.get('upper_edges', {}))
    cab_delay = [v for v in (worst(result, 'delay_margin_steps') for result in cab)
                 if v is not None]
    edge = saved['robustness'].get('cabftsmc', {}).get('delay_steps')
    low, high = (min(cab_delay), max(cab_delay)) if cab_delay else (None, None)
    inside = (low is not None and edge is not None and low <= edge + 1 and high >= edge)
    two_steps = saved['delays'].get('cabftsmc', {}).get('added', {}).get(
        'measurement_delay_steps = 2')
    two = min(m['delay_margin_steps'] for m in two_steps['axes'].values()) if two_steps else None
    lines += ['', '## What the numbers mean', '',
              'The two measures answer different questions. The robustness search asks whether '
              'Case 2 still *tracks* (|e| < 0.5 deg after 8 s) with one non-ideality pushed; '
              'the margins ask how far the loop at the actuator is from *instability*, loop at '
              'a time (MIL-DTL-9490E / SAE AS94900: 6 dB and 45 deg) and for all loops at '
              'once (the disk margin). For a linear loop the delay margin in steps would sit '
              'between the largest delay that tracks and the next; here it moves with the '
              'amplitude because the laws are not linear: CABFTSMC\'s smallest delay margin '
              f'after the reversals is {text(low, 2, "-")} to {text(high, 2, "-")} steps over '
              f'the three peaks, and the simulated edge (tracks with {edge} steps, not '
              f'{"-" if edge is None else edge + 1}) {"overlaps" if inside else "lies outside"} '
              'that range.'
              + (f' With 2 steps of measurement delay added, its smallest delay margin is '
                 f'{two:.2f} steps: {"still positive, as" if two > 0 else "none left, against"} '
                 f'the simulated verdict that 2 steps track.' if two is not None else '')
              + ' The effectiveness edge is a loss the adaptive terms and the '
              'saturation-aware beta_hat fight over a whole run while the torque limit clips; '
              'the lower gain margin is a small-signal property at a steady hold, so the two '
              'need not agree, and the table says by how much they do not.',
              '',
              'BOSMC\'s gain margins of about 0 dB beside a loss edge of '
              f'{text(saved["robustness"].get("bosmc", {}).get("effectiveness"), 3)} and an '
              f'excess edge of {upper_edge_text(saved.get("upper_edges", {}).get("bosmc"))} '
              'are the relay again: its describing function already meets -1 (the limit '
              'cycle), and a relay\'s output does not grow with the gain in front of it, so a '
              'stronger or weaker actuator moves the limit cycle\'s amplitude and the law '
              'tracks on; margins of a linear reading do not describe it.',
              '',
              *(['ABFTSMC does not track Case 2 (docs/robustness.md: the torque limit clips a '
                 'law that does not know it), and under the excitation its runs lose the '
                 'vehicle (the failure lines above): there is no loop to measure.']
                if all('failure' in entry for entry in laws.get('abftsmc', [])) else
                ['ABFTSMC does not track Case 2 (docs/robustness.md: the torque limit clips a '
                 'law that does not know it), so its numbers describe a loop in saturation, '
                 'not a margin it flies with.']),
              '',
              'For the paper\'s claims: the paper shows its laws with an ideal loop and argues '
              'finite-time stability, not margins. Measured at the actuator, the laws fly with '
              'the phase and delay margins above; where they fall short of 45 deg / 6 dB the '
              'requirement of a flight-control team is not met although the ideal run tracks. '
              'These are the bench\'s measurements, not claims of the paper.', '']
    return '\n'.join(lines)


def main(argv=None) -> int:
    words = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(prog='scripts/margins.sh --document',
                                     description=__doc__.split('\n')[0])
    parser.add_argument('--out', default=os.path.join('docs', 'margins.md'))
    parser.add_argument('--engine', choices=(engines.GRAPH, engines.DIRECT),
                        default=engines.DIRECT)
    parser.add_argument('--render-only', action='store_true',
                        help="rewrite OUT from its JSON, flying nothing")
    parser.add_argument('--upper-edges-only', action='store_true',
                        help="search the upper effectiveness edges into OUT's JSON, flying "
                             "nothing else")
    args = parser.parse_args(words)
    json_path = os.path.splitext(args.out)[0] + '.json'
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    if args.render_only or args.upper_edges_only:
        with open(json_path, encoding='utf-8') as handle:
            saved = json.load(handle)
    if not args.render_only:
        work_dir = tempfile.mkdtemp(prefix='margins-document-')
        try:
            if args.upper_edges_only:
                saved['upper_edges'] = upper_effectiveness_edges(args.engine, work_dir)
                saved['command'] += f'; scripts/margins.sh --document {" ".join(words)}'
            else:
                saved = measure_all(args.engine, work_dir)
                saved['upper_edges'] = upper_effectiveness_edges(args.engine, work_dir)
        finally:
            shutil.rmtree(work_dir, ignore_errors=True)
    if not args.render_only and not args.upper_edges_only:
        with open(os.path.join('docs', 'robustness.json'), encoding='utf-8') as handle:
            saved['robustness'] = json.load(handle)['margins']
        saved.update(command=' '.join(['scripts/margins.sh --document', *words]),
                     commit=commit_of_tree(), engine=args.engine,
                     date=f'{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d}')
    if not args.render_only:
        with open(json_path, 'w', encoding='utf-8') as handle:
            json.dump(saved, handle, indent=1, default=float)
    with open(args.out, 'w', encoding='utf-8') as handle:
        handle.write(render(saved))
    print(f'margins: wrote {args.out}', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
