"""scripts/margins.sh through the graph with controllers written outside the project
(issue 34): the example package's cascaded PD, whose loop is known in closed form, and the
contract-only node of tests/clients."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import control
import numpy as np
import pytest
from helpers import REPO_ROOT
from margin_loops import (
    PERIOD_S,
    WINDOW_OPTIONS,
    analytic_margins,
    pd_loop,
    rigid_body_scenario_file,
)

MARGINS = os.path.join(REPO_ROOT, 'scripts', 'margins.sh')
EXAMPLE = (f'{os.path.join(REPO_ROOT, "scripts", "run_node.sh")} rlv_example_controller '
           f'pd_controller')
CONTRACT = (f'{sys.executable} '
            f'{os.path.join(REPO_ROOT, "tests", "clients", "contract_controller.py")}')
# The example's defaults (kp 1.5, kd 6, its inertia J0): w_d = -kp R^-1 e and
# u = -J0 kd (w - w_d) linearise to the PD u = -J0 (kd kp eta + kd w).
EXAMPLE_PD = {'kp': 1.5 * 6.0, 'kd': 6.0}


def margins_sh(tmp_path, domain_id, command: str, *options: str):
    scenario = rigid_body_scenario_file(tmp_path, 'rigid')
    out = tmp_path / 'out'
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    result = subprocess.run([MARGINS, '--scenario', scenario, '--controller-command', command,
                             '--amplitude', '5e3', *WINDOW_OPTIONS, '--out', str(out),
                             *options], capture_output=True, text=True, timeout=600, env=env)
    return result, out


def test_the_example_controller_flies_to_its_analytic_discrete_margins(tmp_path, domain_id):
    result, out = margins_sh(tmp_path, domain_id, EXAMPLE, '--axes', 'roll')
    assert result.returncode == 0, result.stdout + result.stderr
    report = json.loads((out / 'margins.json').read_text())
    roll = report['results'][0]['axes']['roll']
    loop = pd_loop(0, **EXAMPLE_PD)
    truth = analytic_margins(loop, 0.5, 40.0)
    assert roll['lines_left_out'] == 0
    assert roll['phase_margin_deg'] == pytest.approx(truth['phase_margin_deg'], abs=2.0)
    assert roll['gain_crossover_hz'] == pytest.approx(truth['gain_crossover_hz'], rel=0.02)
    assert roll['delay_margin_s'] == pytest.approx(truth['delay_margin_s'], rel=0.05)
    assert roll['delay_margin_steps'] == pytest.approx(truth['delay_margin_s'] / PERIOD_S,
                                                       rel=0.05)
    assert truth['upper_gain_margin_db'] is None and roll['upper_gain_margin_db'] is None
    frequency_hz = np.array(report['results'][0]['lines']['roll']['frequency_hz'])
    alpha, _, _ = control.disk_margins(loop, 2 * np.pi * frequency_hz)
    assert roll['disk_margin'] == pytest.approx(alpha, rel=0.01)
    assert (out / 'bode_roll.png').exists() and (out / 'margins.md').exists()


@pytest.mark.slow
def test_the_contract_only_node_flies_margins_sh_and_the_exit_follows_the_requirement(
        tmp_path, domain_id):
    result, out = margins_sh(tmp_path, domain_id, CONTRACT, '--axes', 'pitch')
    assert result.returncode in (0, 1), result.stdout + result.stderr
    report = json.loads((out / 'margins.json').read_text())
    pitch = report['results'][0]['axes']['pitch']
    holds = (pitch['phase_margin_deg'] is not None and pitch['phase_margin_deg'] >= 45.0
             and (pitch['upper_gain_margin_db'] is None or pitch['upper_gain_margin_db'] >= 6)
             and (pitch['lower_gain_margin_db'] is None or pitch['lower_gain_margin_db'] <= -6))
    assert result.returncode == (0 if holds else 1)
    assert result.stdout.strip().splitlines()[-1] == report['verdict']['line']
