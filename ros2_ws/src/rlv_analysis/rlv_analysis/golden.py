"""Golden-run comparison: is a run, signal by signal, within tolerance of a baseline run?

``scripts/compare.sh RUN --baseline BASE [--tolerances FILE] [--out DIR] [--junit FILE]``.
The recorded signals (the true attitude, body rate, commanded and applied torque) are
aligned by stamp; a sample is within when |run - base| <= abs + rel * |base| (numpy's
``isclose``), with each signal's abs and rel from the tolerance file over ``DEFAULTS``. The
first violation (the earliest, over every signal and axis) is named on one line. Writes
DIR/golden.md (per signal and axis: the largest difference, where, its tolerance) and
DIR/golden.png (the differences against their tolerance bands). No ROS graph.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from rlv_analysis.metrics import AXES, CHANNELS, RunSeries
from rlv_common.params import ConfigurationError

# signal -> (RunSeries attribute, axis names, unit); the digest's signals.
SIGNALS = {
    'attitude_rad': ('attitude_rad', CHANNELS, 'rad'),
    'body_rate_radps': ('body_rate_radps', ('p', 'q', 'r'), 'rad/s'),
    'torque_command_Nm': ('torque_command_Nm', AXES, 'N m'),
    'applied_torque_Nm': ('applied_torque_Nm', AXES, 'N m'),
}
# A regression check of the same scenario: far below what a GNC engineer reads off a plot
# (1e-5 rad is 0.0006 deg), far above the last bits a changed summation order moves.
DEFAULTS = {
    'attitude_rad': {'abs': 1.0e-5, 'rel': 0.0},
    'body_rate_radps': {'abs': 1.0e-5, 'rel': 0.0},
    'torque_command_Nm': {'abs': 1.0, 'rel': 1.0e-4},
    'applied_torque_Nm': {'abs': 1.0, 'rel': 1.0e-4},
}


class NotComparable(ValueError):
    """Two runs that cannot be compared sample by sample (another control rate)."""


@dataclass
class Violation:
    signal: str
    axis: str
    time_s: float
    value: float
    baseline: float
    tolerance: float

    def line(self, tolerances: dict) -> str:
        if self.signal == 'time':
            return (f'the run has no sample stamped t={self.time_s:.3f} s, which the '
                    f'baseline has (it ends earlier or lost steps)')
        settings = tolerances[self.signal]
        return (f'{self.signal}[{self.axis}] at t={self.time_s:.3f} s: {self.value:.9g} vs '
                f'baseline {self.baseline:.9g}, |difference| {abs(self.value - self.baseline):.3g}'
                f' beyond the tolerance {self.tolerance:.3g} (abs {settings["abs"]:g} + rel '
                f'{settings["rel"]:g} x |baseline|)')


def parse_tolerances(document) -> dict:
    """``DEFAULTS`` with a tolerance file's values over them; ConfigurationError naming the
    key for an unknown signal or setting or a value that is not a number >= 0."""
    tolerances = {name: dict(values) for name, values in DEFAULTS.items()}
    if document is None:
        return tolerances
    if not isinstance(document, dict):
        raise ConfigurationError('tolerances: a mapping of signal -> {abs: A, rel: R}')
    for signal, settings in document.items():
        if signal not in DEFAULTS:
            raise ConfigurationError(f'tolerances.{signal}: unknown signal; known: '
                                     f'{", ".join(DEFAULTS)}')
        if not isinstance(settings, dict) or not settings or set(settings) - {'abs', 'rel'}:
            raise ConfigurationError(f'tolerances.{signal}: give abs and/or rel')
        for key, value in settings.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value >= 0):
                raise ConfigurationError(f'tolerances.{signal}.{key}: a number >= 0, got '
                                         f'{value!r}')
            tolerances[signal][key] = float(value)
    return tolerances


def load_tolerances(path: str | None) -> dict:
    if path is None:
        return parse_tolerances(None)
    import yaml

    from rlv_common import yaml_documents
    try:
        with open(path, encoding='utf-8') as handle:
            document = yaml_documents.load(handle)
    except OSError as error:
        raise ConfigurationError(f'--tolerances: cannot read {path} ({error.strerror})'
                                 ) from None
    except yaml.YAMLError as error:
        raise ConfigurationError(f'--tolerances: {path} is not valid YAML '
                                 f'({error})'.replace('\n', ' ')) from None
    except UnicodeDecodeError as error:
        raise ConfigurationError(f'--tolerances: {path} is not UTF-8 text (byte '
                                 f'{error.start})') from None
    return parse_tolerances(document)


def stamps_ns(series: RunSeries) -> np.ndarray:
    return np.rint(series.time_s * 1e9).astype(np.int64)


def compare_to_baseline(run: RunSeries, baseline: RunSeries, run_period_ns: int,
                        baseline_period_ns: int, tolerances: dict) -> dict:
    """Per signal and axis the largest difference and its tolerance, the first violation
    (None: within), and the aligned differences for the figure. NotComparable for another
    control rate."""
    if run_period_ns != baseline_period_ns:
        raise NotComparable(f'the runs have different control rates ({1e9 / run_period_ns:g} '
                            f'Hz against the baseline\'s {1e9 / baseline_period_ns:g} Hz): '
                            f'no sample of one has a stamp of the other')
    run_stamps, base_stamps = stamps_ns(run), stamps_ns(baseline)
    common, run_index, base_index = np.intersect1d(run_stamps, base_stamps,
                                                   return_indices=True)
    violations: list[Violation] = []
    missing = np.setdiff1d(base_stamps, run_stamps)
    if missing.size:
        # The run ends before the baseline (or lost steps): the first stamp it lacks.
        violations.append(Violation('time', 'stamp', missing[0] * 1e-9, float('nan'),
                                    missing[0] * 1e-9, 0.0))
    rows, differences = [], {}
    for signal, (attribute, axes, unit) in SIGNALS.items():
        values = getattr(run, attribute)[run_index]
        base = getattr(baseline, attribute)[base_index]
        settings = tolerances[signal]
        allowed = settings['abs'] + settings['rel'] * np.abs(base)
        difference = values - base
        # NaN against NaN is equal (a rejected step recorded as such in both runs).
        both_nan = np.isnan(values) & np.isnan(base)
        outside = ~(np.abs(difference) <= allowed) & ~both_nan
        differences[signal] = (difference, allowed)
        for axis_index, axis in enumerate(axes):
            column = np.where(both_nan[:, axis_index], 0.0, np.abs(difference[:, axis_index]))
            worst = int(np.nanargmax(column)) if column.size and not np.all(
                np.isnan(column)) else 0
            bad = np.flatnonzero(outside[:, axis_index])
            rows.append({'signal': signal, 'axis': axis, 'unit': unit,
                         'max_abs_difference': float(column[worst]) if column.size else 0.0,
                         'at_s': float(common[worst] * 1e-9) if column.size else 0.0,
                         'abs': settings['abs'], 'rel': settings['rel'],
                         'violations': int(bad.size)})
            if bad.size:
                first = bad[0]
                violations.append(Violation(signal, axis, common[first] * 1e-9,
                                            float(values[first, axis_index]),
                                            float(base[first, axis_index]),
                                            float(allowed[first, axis_index])))
    violations.sort(key=lambda violation: violation.time_s)
    return {'rows': rows, 'first': violations[0] if violations else None,
            'violations': violations, 'time_s': common * 1e-9, 'differences': differences,
            'samples': int(common.size), 'run_extra_samples': int(run_stamps.size - common.size)}


def render_markdown(result: dict, run_dir: str, baseline_dir: str, tolerances: dict) -> str:
    verdict = ('**within tolerance**' if result['first'] is None else
               f"**outside tolerance**: {result['first'].line(tolerances)}")
    lines = ['# Golden-run comparison', '', f'run `{run_dir}` against baseline `{baseline_dir}`, '
             f"{result['samples']} samples aligned by stamp: {verdict}.", '',
             '| signal | axis | max abs difference | at [s] | abs | rel | samples outside |',
             '|---|---|---|---|---|---|---|']
    for row in result['rows']:
        lines.append(f"| {row['signal']} | {row['axis']} | {row['max_abs_difference']:.3g} "
                     f"{row['unit']} | {row['at_s']:.3f} | {row['abs']:g} | {row['rel']:g} | "
                     f"{row['violations']} |")
    lines += ['', '![differences](golden.png)', '']
    return '\n'.join(lines)


def plot_differences(result: dict, path: str) -> None:
    from rlv_analysis.report_figures import FIGURE_DPI, pyplot
    plt = pyplot()
    figure, axes = plt.subplots(len(SIGNALS), 3, figsize=(13, 9), sharex=True, squeeze=False)
    time_s = result['time_s']
    for row, (signal, (_, names, unit)) in enumerate(SIGNALS.items()):
        difference, allowed = result['differences'][signal]
        for column, name in enumerate(names):
            axis = axes[row][column]
            axis.fill_between(time_s, -allowed[:, column], allowed[:, column], color='0.85',
                              label='tolerance')
            axis.plot(time_s, difference[:, column], lw=0.8, label='run - baseline')
            axis.set_title(f'{signal}[{name}]', fontsize=9)
            axis.set_ylabel(unit, fontsize=8)
            axis.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=7, loc='upper right')
    for axis in axes[-1]:
        axis.set_xlabel('t [s]')
    figure.tight_layout()
    figure.savefig(path, dpi=FIGURE_DPI)
    plt.close(figure)


def write_junit(result: dict, path: str, tolerances: dict) -> None:
    """One JUnit test case per signal and axis (a violation is a failure)."""
    import xml.etree.ElementTree as ET
    cases = result['rows']
    failures = sum(1 for row in cases if row['violations'])
    suite = ET.Element('testsuite', name='golden-run', tests=str(len(cases) + 1),
                       failures=str(failures + (1 if any(
                           v.signal == 'time' for v in result['violations']) else 0)))
    stamps = ET.SubElement(suite, 'testcase', classname='golden', name='stamps')
    for violation in result['violations']:
        if violation.signal == 'time':
            ET.SubElement(stamps, 'failure', message=f'the run lacks the baseline\'s stamp '
                                                     f't={violation.time_s:.3f} s')
    for row in cases:
        case = ET.SubElement(suite, 'testcase', classname=f"golden.{row['signal']}",
                             name=row['axis'])
        first = next((v for v in result['violations'] if v.signal == row['signal']
                      and v.axis == row['axis']), None)
        if first is not None:
            ET.SubElement(case, 'failure', message=first.line(tolerances))
    from rlv_common.files import write_atomic
    write_atomic(path, ET.tostring(suite, encoding='unicode', xml_declaration=True) + '\n')


def golden_compare(run_dir: str, baseline_dir: str, tolerances: dict, out_dir: str,
                   junit: str | None = None) -> dict:
    """Compare the recorded runs; write golden.md, golden.png (and the JUnit file)."""
    from rlv_analysis.run_record import load_run
    run, baseline = load_run(run_dir), load_run(baseline_dir)
    result = compare_to_baseline(run.series, baseline.series,
                                 round(run.settings.period_s * 1e9),
                                 round(baseline.settings.period_s * 1e9), tolerances)
    os.makedirs(out_dir, exist_ok=True)
    result['figure'] = os.path.join(out_dir, 'golden.png')
    plot_differences(result, result['figure'])
    result['markdown'] = os.path.join(out_dir, 'golden.md')
    with open(result['markdown'], 'w', encoding='utf-8') as handle:
        handle.write(render_markdown(result, run_dir, baseline_dir, tolerances))
    if junit:
        write_junit(result, junit, tolerances)
    return result
