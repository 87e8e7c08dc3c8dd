"""scripts/margins.sh's driver in the direct engine: report, figures, JUnit, exit codes
(issue 34; no ROS: the PD law of law_plugins in this process)."""

from __future__ import annotations

import json
import os
import xml.etree.ElementTree as ElementTree

import pytest
from margin_loops import (
    PD_GAINS,
    PERIOD_S,
    WINDOW_OPTIONS,
    analytic_margins,
    pd_loop,
    rigid_body_scenario_file,
)
from rlv_experiments import margins as command


def flown(tmp_path, scenario, *options):
    out = tmp_path / 'out'
    code = command.main(['--scenario', scenario, '--engine', 'direct', '--axes', 'roll',
                         '--amplitude', '5e3', *WINDOW_OPTIONS, '--out', str(out),
                         '--plant', 'actuator_delay_steps=1', *options])
    return code, out


@pytest.fixture
def scenario(tmp_path, module_pd_law):
    return rigid_body_scenario_file(tmp_path, 'rigid_pd', controller=module_pd_law,
                                    controller_gains=PD_GAINS)


def test_the_report_holds_the_analytic_margins_and_the_requirement_holds(tmp_path, scenario,
                                                                        capsys):
    junit = tmp_path / 'margins.xml'
    code, out = flown(tmp_path, scenario, '--junit', str(junit))
    assert code == 0
    assert 'holds on every axis' in capsys.readouterr().out
    report = json.loads((out / 'margins.json').read_text())
    roll = report['results'][0]['axes']['roll']
    truth = analytic_margins(pd_loop(1), 0.5, 40.0)
    assert roll['phase_margin_deg'] == pytest.approx(truth['phase_margin_deg'], abs=2.0)
    assert roll['upper_gain_margin_db'] == pytest.approx(truth['upper_gain_margin_db'], abs=0.5)
    assert roll['delay_margin_steps'] == pytest.approx(truth['delay_margin_s'] / PERIOD_S,
                                                       rel=0.05)
    text = (out / 'margins.md').read_text()
    assert f'{roll["phase_margin_deg"]:.1f}' in text and 'holds' in text
    assert {'bode_roll.png', 'nyquist.png', 'margins.md', 'margins.json'} <= set(
        os.listdir(out))
    suite = ElementTree.parse(junit).getroot()
    assert suite.get('tests') == '1' and suite.get('failures') == '0'


def test_a_requirement_not_met_exits_1_naming_the_worst_axis_and_margin(tmp_path, scenario,
                                                                       capsys):
    code, out = flown(tmp_path, scenario, '--require-phase-deg', '70',
                      '--junit', str(tmp_path / 'margins.xml'))
    assert code == 1
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line.startswith('margins: requirement not met: worst roll phase margin 65.')
    assert '< 70 deg' in line
    suite = ElementTree.parse(tmp_path / 'margins.xml').getroot()
    assert suite.get('failures') == '1'


@pytest.mark.parametrize('options, needle', [
    (['--amplitude', '-1'], 'must be > 0'),
    (['--periods', '2'], '--periods must be >= 3'),
    (['--plant', 'no_such_row=1'], 'no_such_row'),
    (['--controller-command', 'true'], 'external controller'),
    (['--at', '-5'], 'excitation_start_s'),
])
def test_bad_usage_exits_2_with_one_line_and_flies_nothing(tmp_path, scenario, capsys,
                                                           options, needle):
    out = tmp_path / 'out'
    code = command.main(['--scenario', scenario, '--engine', 'direct', *WINDOW_OPTIONS,
                         '--out', str(out), *options])
    assert code == 2
    error = capsys.readouterr().err.strip()
    assert needle in error and len(error.splitlines()) == 1
    assert not out.exists()
