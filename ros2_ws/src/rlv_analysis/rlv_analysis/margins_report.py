"""The margins report: the requirement judged, the amplitude dependence, margins.md, the
Bode and Nyquist figures and the JUnit file (no ROS; docs/margins.md).

Input: per amplitude the measured loops and margins of ``rlv_analysis.margins`` (as the
driver ``rlv_experiments.margins`` collects them, the dict written as margins.json).
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ElementTree

import numpy as np

from rlv_analysis.margins import MIN_COHERENCE

# Where the margins move with the amplitude by more than this, the report says so (a
# sliding-mode or saturating law is not linear: its describing function moves).
AMPLITUDE_GAIN_DB = 3.0
AMPLITUDE_PHASE_DEG = 10.0
GAIN_KEYS = ('lower_gain_margin_db', 'upper_gain_margin_db', 'disk_gain_margin_db')
PHASE_KEYS = ('phase_margin_deg', 'disk_phase_margin_deg')


def shortfalls(axis_margins: dict, gain_db: float, phase_deg: float) -> list[tuple]:
    """(how far short, what) of one loop's margins against the requirement: the lower gain
    margin (a reduction of at least ``gain_db``), the upper one, the phase margin. A gain
    margin with no crossing in the band holds; a phase margin without a gain crossover in
    the band cannot be judged and fails."""
    found = []
    lower, upper = axis_margins['lower_gain_margin_db'], axis_margins['upper_gain_margin_db']
    if lower is not None and -lower < gain_db:
        found.append((gain_db - (-lower), f'lower gain margin {lower:.1f} dB > -{gain_db:g} dB'))
    if upper is not None and upper < gain_db:
        found.append((gain_db - upper, f'upper gain margin {upper:.1f} dB < {gain_db:g} dB'))
    phase = axis_margins['phase_margin_deg']
    if phase is None:
        found.append((math.inf, 'no gain crossover in the band (phase margin not measured)'))
    elif phase < phase_deg:
        found.append((phase_deg - phase, f'phase margin {phase:.1f} deg < {phase_deg:g} deg'))
    return found


def verdict(results: list[dict], gain_db: float, phase_deg: float) -> dict:
    """Holds on every axis at every amplitude? The worst shortfall named in one line."""
    worst = None
    failing: dict[str, list[str]] = {}
    for result in results:
        for axis in result['axes']:
            for short, what in shortfalls(result['axes'][axis], gain_db, phase_deg):
                failing.setdefault(axis, []).append(f'{what} at {result["amplitude_Nm"]:g} N m')
                if worst is None or short > worst[0]:
                    worst = (short, f'{axis} {what} (amplitude {result["amplitude_Nm"]:g} N m)')
    return {'holds': worst is None, 'failing': failing,
            'line': (f'margins: the requirement ({gain_db:g} dB, {phase_deg:g} deg) holds on '
                     f'every axis' if worst is None else
                     f'margins: requirement not met: worst {worst[1]}')}


def amplitude_dependence(results: list[dict]) -> list[str]:
    """Where a margin moves across the amplitudes by more than 3 dB / 10 deg, one line each."""
    lines = []
    if len(results) < 2:
        return lines
    for axis in results[0]['axes']:
        for key in GAIN_KEYS + PHASE_KEYS:
            values = [(result['amplitude_Nm'], result['axes'][axis][key]) for result in results]
            present = [value for _, value in values if value is not None and math.isfinite(value)]
            limit = AMPLITUDE_GAIN_DB if key in GAIN_KEYS else AMPLITUDE_PHASE_DEG
            appears = 0 < len(present) < len(values)
            if appears or (present and max(present) - min(present) > limit):
                unit = 'dB' if key in GAIN_KEYS else 'deg'
                shown = ', '.join(f'{value:.1f}' if value is not None else 'none'
                                  for _, value in values)
                lines.append(f'{axis} {key.replace("_", " ")}: {shown} {unit} at '
                             f'{", ".join(f"{a:g}" for a, _ in values)} N m')
    return lines


def text(value, digits: int = 1, none: str = 'none in band') -> str:
    if value is None:
        return none
    if isinstance(value, str):          # a search's bound ('< 1.25')
        return value
    if isinstance(value, float) and math.isinf(value):
        return 'inf'
    return f'{value:.{digits}f}'


def axis_table(result: dict) -> list[str]:
    rows = ['| axis | lower GM dB (Hz) | upper GM dB (Hz) | PM deg (crossover Hz) | delay margin '
            's (steps) | disk margin alpha | disk GM dB | disk PM deg | lines used / left out |',
            '|---|---|---|---|---|---|---|---|---|']
    for axis in result['axes']:
        m = result['axes'][axis]

        def gm(key, hz_key):
            if m[key] is None:
                return 'none in band'
            return f'{m[key]:.1f} ({m[hz_key]:.2f})'

        rows.append(
            f'| {axis} | {gm("lower_gain_margin_db", "lower_gain_crossover_hz")} | '
            f'{gm("upper_gain_margin_db", "upper_gain_crossover_hz")} | '
            f'{text(m["phase_margin_deg"])} ({text(m["gain_crossover_hz"], 2, "-")}) | '
            f'{text(m["delay_margin_s"], 4)} ({text(m["delay_margin_steps"], 2, "-")}) | '
            f'{m["disk_margin"]:.3f} | {text(m["disk_gain_margin_db"])} | '
            f'{text(m["disk_phase_margin_deg"])} | {m["lines_used"]} / {m["lines_left_out"]} |')
    multi = result['multiloop']
    if multi is None:
        return rows
    rows.append(f'| all three at once | | | | | {multi["disk_margin"]:.3f} | '
                f'{text(multi["disk_gain_margin_db"])} | {text(multi["disk_phase_margin_deg"])} '
                f'| |')
    return rows


def render(report: dict) -> str:
    """margins.md of one measurement (``report``: margins.json's content)."""
    requirement = report['requirement']
    lines = [f'# Stability margins at the plant input: {report["controller"]}', '',
             f'Made by `{report["command"]}` at commit {report["commit"]} ({report["engine"]} '
             f'engine). Scenario `{report["scenario"]}`; the excitation (a Schroeder multisine '
             f'of {report["lines"]} lines over {report["band_hz"][0]:g}-{report["band_hz"][1]:g}'
             f' Hz, period {report["period_s"]:g} s) from {report["at_s"]:g} s for '
             f'{report["window_s"]:g} s, one axis per run; the first period left out, '
             f'the others averaged; lines with coherence < {MIN_COHERENCE} left out.', '']
    condition = report.get('condition')
    if condition:
        lines += [f'Flight condition at {report["at_s"]:g} s: commanded alpha, beta, sigma '
                  f'{condition["command_deg"][0]:.2f}, {condition["command_deg"][1]:.2f}, '
                  f'{condition["command_deg"][2]:.2f} deg; Mach {condition["mach"]:.2f}, '
                  f'dynamic pressure {condition["dynamic_pressure_Pa"]:.0f} Pa.', '']
    for result in report['results']:
        lines += [f'## Amplitude {result["amplitude_Nm"]:g} N m', '',
                  *axis_table(result), '']
    lines += ['## Amplitude dependence', '']
    moved = report['amplitude_dependence']
    lines += ([f'- {line}' for line in moved] if moved else
              [f'No margin moves by more than {AMPLITUDE_GAIN_DB:g} dB / '
               f'{AMPLITUDE_PHASE_DEG:g} deg across the amplitudes.'])
    lines += ['', '## Requirement', '',
              f'Gain margin {requirement["gain_db"]:g} dB (both ways), phase margin '
              f'{requirement["phase_deg"]:g} deg, loop at a time at every amplitude: '
              f'{"holds" if report["verdict"]["holds"] else "not met"}. '
              f'{report["verdict"]["line"]}.', '']
    lines += ['Lower GM: the gain reduction that destabilises the loop (negative dB); '
              '"none in band": no phase crossover between the lowest and the highest line. '
              'Delay margin = PM / w_gc. Disk margins: balanced (skew 0), from the measured S '
              'and T; "all three at once" bounds the simultaneous one by the largest singular '
              'value of (S - T)/2 (a lower bound on the structured margin).', '']
    return '\n'.join(lines)


def write_junit(path: str, report: dict) -> None:
    requirement = report['requirement']
    suite = ElementTree.Element('testsuite', name='margins')
    failures = 0
    for axis in report['axes']:
        case = ElementTree.SubElement(suite, 'testcase', classname='margins',
                                      name=f'{report["controller"]}.{axis}')
        found = [f'{what} at {result["amplitude_Nm"]:g} N m' for result in report['results']
                 for _, what in shortfalls(result['axes'][axis], requirement['gain_db'],
                                           requirement['phase_deg'])]
        if found:
            failures += 1
            ElementTree.SubElement(case, 'failure', message=found[0]).text = '\n'.join(found)
    suite.set('tests', str(len(report['axes'])))
    suite.set('failures', str(failures))
    ElementTree.ElementTree(suite).write(path, encoding='utf-8', xml_declaration=True)


def draw_figures(report: dict, out_dir: str) -> list[str]:
    """A Bode figure per axis (the margins of each amplitude marked) and one Nyquist figure."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    paths = []
    colours = plt.rcParams['axes.prop_cycle'].by_key()['color']
    flown = report['axes']
    nyquist, nyquist_axes = plt.subplots(1, len(flown), figsize=(4.4 * len(flown), 4.5),
                                         squeeze=False)
    nyquist_axes = nyquist_axes[0]
    for index, axis in enumerate(flown):
        figure, (magnitude, phase) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
        for number, result in enumerate(report['results']):
            colour = colours[number % len(colours)]
            line = result['lines'][axis]
            f = np.array(line['frequency_hz'])
            loop = np.array(line['loop_re']) + 1j * np.array(line['loop_im'])
            used = np.array(line['coherence']) >= MIN_COHERENCE
            label = f'{result["amplitude_Nm"]:g} N m'
            magnitude.semilogx(f[used], 20 * np.log10(np.abs(loop[used])), '.-', color=colour,
                               label=label)
            phase.semilogx(f[used], np.degrees(np.unwrap(np.angle(loop[used]))), '.-',
                           color=colour)
            m = result['axes'][axis]
            if m['gain_crossover_hz'] is not None:
                magnitude.axvline(m['gain_crossover_hz'], color=colour, ls=':', lw=0.8)
                phase.annotate(f'PM {m["phase_margin_deg"]:.1f} deg',
                               (m['gain_crossover_hz'], -180 + m['phase_margin_deg']),
                               color=colour, fontsize=8)
            for key, hz_key in (('lower_gain_margin_db', 'lower_gain_crossover_hz'),
                                ('upper_gain_margin_db', 'upper_gain_crossover_hz')):
                if m[key] is not None:
                    phase.axvline(m[hz_key], color=colour, ls='--', lw=0.8)
                    magnitude.annotate(f'GM {m[key]:.1f} dB', (m[hz_key], -m[key]),
                                       color=colour, fontsize=8)
            nyquist_axes[index].plot(loop[used].real, loop[used].imag, '.-', color=colour,
                                     label=label)
        magnitude.axhline(0.0, color='k', lw=0.6)
        phase.axhline(-180.0, color='k', lw=0.6)
        magnitude.set_ylabel('|L| dB')
        phase.set_ylabel('phase of L, deg (unwrapped)')
        phase.set_xlabel('frequency, Hz')
        magnitude.legend(fontsize=8)
        magnitude.set_title(f'{report["controller"]}: loop at the plant input, {axis} '
                            f'(the other loops closed)')
        path = os.path.join(out_dir, f'bode_{axis}.png')
        figure.tight_layout()
        figure.savefig(path, dpi=110)
        plt.close(figure)
        paths.append(path)
        circle = np.exp(1j * np.linspace(0, 2 * np.pi, 200))
        nyquist_axes[index].plot(circle.real, circle.imag, 'k:', lw=0.6)
        nyquist_axes[index].plot([-1], [0], 'r+', ms=10)
        nyquist_axes[index].set_xlim(-3, 1.5)
        nyquist_axes[index].set_ylim(-3, 3)
        nyquist_axes[index].set_title(axis)
        nyquist_axes[index].set_aspect('equal')
    nyquist_axes[0].legend(fontsize=8)
    nyquist.suptitle(f'{report["controller"]}: Nyquist of the measured loops (near -1)')
    path = os.path.join(out_dir, 'nyquist.png')
    nyquist.tight_layout()
    nyquist.savefig(path, dpi=110)
    plt.close(nyquist)
    return paths + [path]
