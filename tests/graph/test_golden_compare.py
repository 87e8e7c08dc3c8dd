"""Golden-run comparison (scripts/compare.sh RUN --baseline BASE): runs flown in the direct
engine (the graph's digest, no graph needed), compared sample by sample."""

from __future__ import annotations

import os
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from helpers import REPO_ROOT

COMPARE = os.path.join(REPO_ROOT, 'scripts', 'compare.sh')
SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')

# One worker for the module, whose runs are session-scoped fixtures: each is flown once
# (a module fixture would be flown again whenever another module's test ran between).
pytestmark = pytest.mark.xdist_group('golden')


@pytest.fixture(scope='session')
def runs(tmp_path_factory):
    """Two identical CABFTSMC runs, an ABFTSMC run, a shorter one and one at 200 Hz."""
    root = tmp_path_factory.mktemp('golden')
    made = {}
    for name, options in (('base', []), ('same', []), ('abftsmc', ['--controller', 'abftsmc']),
                          ('short', ['--duration', '0.6']), ('fast', ['--rate', '200'])):
        out = root / name
        duration = [] if '--duration' in options else ['--duration', '1.0']
        result = subprocess.run([SIL, '--engine', 'direct', '--no-report', *duration, *options,
                                 '--out', str(out)], capture_output=True, text=True,
                                timeout=300, stdin=subprocess.DEVNULL)
        assert result.returncode == 0, result.stderr
        made[name] = str(out)
    return made


def compare(*args, cwd=None):
    return subprocess.run([COMPARE, *args], capture_output=True, text=True, timeout=120,
                          stdin=subprocess.DEVNULL, cwd=cwd)


def test_identical_runs_are_within_tolerance(runs, tmp_path):
    result = compare(runs['same'], '--baseline', runs['base'], '--out', str(tmp_path / 'g'),
                     '--junit', str(tmp_path / 'golden.xml'))
    assert result.returncode == 0, result.stderr
    assert 'within tolerance' in result.stdout
    assert (tmp_path / 'g' / 'golden.png').exists()
    suite = ET.parse(tmp_path / 'golden.xml').getroot()
    assert suite.get('failures') == '0' and int(suite.get('tests')) == 13


def test_another_law_is_outside_and_the_first_violation_is_named(runs, tmp_path):
    from rlv_analysis.golden import DEFAULTS, SIGNALS
    from rlv_analysis.run_data import load_series
    result = compare(runs['abftsmc'], '--baseline', runs['base'], '--out', str(tmp_path / 'g'),
                     '--junit', str(tmp_path / 'golden.xml'))
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1
    # The truth, computed here: the earliest sample outside abs + rel |base|.
    run, _ = load_series(runs['abftsmc'])
    base, _ = load_series(runs['base'])
    earliest = None
    for signal, (attribute, axes, _) in SIGNALS.items():
        tolerance = DEFAULTS[signal]
        outside = ~np.isclose(getattr(run, attribute), getattr(base, attribute),
                              atol=tolerance['abs'], rtol=tolerance['rel'])
        for axis_index, axis in enumerate(axes):
            bad = np.flatnonzero(outside[:, axis_index])
            if bad.size and (earliest is None or base.time_s[bad[0]] < earliest[0]):
                earliest = (base.time_s[bad[0]], signal, axis)
    assert earliest is not None
    time_s, signal, axis = earliest
    assert f'{signal}[{axis}] at t={time_s:.3f} s' in lines[0]
    failures = ET.parse(tmp_path / 'golden.xml').getroot().get('failures')
    assert int(failures) >= 1


def test_tolerances_from_a_file_widen_the_band(runs, tmp_path):
    loose = tmp_path / 'loose.yaml'
    loose.write_text('attitude_rad: {abs: 1.0}\nbody_rate_radps: {abs: 10.0}\n'
                     'torque_command_Nm: {abs: 1.0e8}\napplied_torque_Nm: {abs: 1.0e8}\n')
    result = compare(runs['abftsmc'], '--baseline', runs['base'], '--tolerances', str(loose),
                     '--out', str(tmp_path / 'g'))
    assert result.returncode == 0, result.stderr


def test_a_shorter_run_names_the_stamp_it_lacks(runs, tmp_path):
    result = compare(runs['short'], '--baseline', runs['base'], '--out', str(tmp_path / 'g'))
    assert result.returncode == 1
    assert 'no sample stamped t=0.610 s' in result.stderr


@pytest.mark.parametrize('content, needle', [
    ('attitude: {abs: 1}\n', 'tolerances.attitude: unknown signal'),
    ('attitude_rad: {abs: -1}\n', 'tolerances.attitude_rad.abs'),
    ('attitude_rad: {absolute: 1}\n', 'tolerances.attitude_rad: give abs'),
    ('[1, 2]\n', 'a mapping of signal'),
])
def test_a_bad_tolerance_file_is_usage(runs, tmp_path, content, needle):
    path = tmp_path / 'bad.yaml'
    path.write_text(content)
    result = compare(runs['same'], '--baseline', runs['base'], '--tolerances', str(path),
                     '--out', str(tmp_path / 'g'))
    assert result.returncode == 2
    assert needle in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_another_rate_cannot_be_compared(runs, tmp_path):
    result = compare(runs['fast'], '--baseline', runs['base'], '--out', str(tmp_path / 'g'))
    assert result.returncode == 2
    assert 'different control rates (200 Hz' in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_baseline_takes_one_run(runs, tmp_path):
    result = compare(runs['same'], runs['abftsmc'], '--baseline', runs['base'])
    assert result.returncode == 2 and 'one run' in result.stderr
