"""The campaign criterion stability_margins: the sampled scenario's margins measured on the
worker (the direct engine) and judged against the requirement (issue 34; no ROS)."""

from __future__ import annotations

import pytest
from margin_loops import PD_GAINS, analytic_margins, pd_loop, rigid_body_scenario_file
from rlv_experiments import campaign_spec
from rlv_experiments.campaign_run import Campaign
from rlv_experiments.campaign_tasks import run_task

from rlv_analysis import criteria
from rlv_common.params import ConfigurationError

WINDOW = {'at_s': 2.0, 'period_s': 2.0, 'periods': 4, 'min_hz': 0.5, 'amplitude_Nm': 5.0e3}


def spec_of(base: str, settings: dict):
    return campaign_spec.parse_spec({
        'name': 'margins', 'base': base, 'runs': 1, 'seed': 3, 'duration_s': 2.0,
        'dispersions': {'plant.inertia_error_scale': {'uniform': [-1e-4, 1e-4]}},
        'criteria': {'stability_margins': settings}})


def test_the_criterion_needs_its_time_and_takes_numbers(tmp_path):
    with pytest.raises(ConfigurationError, match='criteria.stability_margins.at_s'):
        spec_of('case2', {'gain_db': 6})
    with pytest.raises(ConfigurationError, match='criteria.stability_margins'):
        spec_of('case2', {'at_s': 2.0, 'phase': 45})


def test_a_campaign_run_is_judged_on_its_measured_margins(tmp_path, module_pd_law):
    base = rigid_body_scenario_file(tmp_path, 'rigid_pd', controller=module_pd_law,
                                    controller_gains=PD_GAINS)
    spec = spec_of(base, {**WINDOW, 'gain_db': 6.0, 'phase_deg': 45.0})
    runs = Campaign(spec, str(tmp_path / 'c'), 'failed', {}, 'direct')
    fields = run_task({'run_dir': str(tmp_path / 'run'), 'criteria': spec.criteria,
                       'scenario_yaml': runs.scenario_yaml(0), 'sample': runs.samples[0],
                       'keep_recordings': 'failed', 'stop_event': 'unused',
                       'engine': 'direct'})
    assert fields['status'] == 'ok', fields
    truth = analytic_margins(pd_loop(0), 0.5, 40.0)
    for axis in ('roll', 'pitch', 'yaw'):
        assert fields[f'stability_margins.{axis}.phase_margin_deg'] == pytest.approx(
            truth['phase_margin_deg'], abs=2.0)
        assert fields[f'stability_margins.{axis}.upper_gain_margin_db'] is None
    # no gain margin in the band: the phase margin is the worst shortfall
    worst_phase = min(fields[f'stability_margins.{axis}.phase_margin_deg']
                      for axis in ('roll', 'pitch', 'yaw'))
    assert fields['value.stability_margins'] == pytest.approx((45.0 - worst_phase) / 45.0)
    assert fields['pass.stability_margins'] is True and fields['passed'] is True
    assert not (tmp_path / 'run' / 'margins').exists()      # recordings of passed runs go
    # The same margins against 80 deg fail by the shortfall.
    measured = {'stability_margins': {axis: {
        'lower_gain_margin_db': None, 'upper_gain_margin_db': None,
        'phase_margin_deg': fields[f'stability_margins.{axis}.phase_margin_deg']}
        for axis in ('roll', 'pitch', 'yaw')}}
    tight = {'stability_margins': {**spec.criteria['stability_margins'], 'phase_deg': 80.0}}
    assert criteria.evaluate(tight, measured) == {'stability_margins': False}
    assert criteria.values_of(tight, measured)['stability_margins'] == pytest.approx(
        (80.0 - worst_phase) / 80.0)


def test_the_shortfall_weighs_both_gain_margins_and_the_phase_margin():
    margins = {'lower_gain_margin_db': -4.5, 'upper_gain_margin_db': 12.0,
               'phase_margin_deg': 50.0}
    assert criteria.margin_shortfall(margins, 6.0, 45.0) == pytest.approx((6.0 - 4.5) / 6.0)
    assert criteria.margin_shortfall({**margins, 'lower_gain_margin_db': None}, 6.0,
                                     45.0) == pytest.approx(-5.0 / 45.0)
    assert criteria.margin_shortfall({**margins, 'phase_margin_deg': None}, 6.0,
                                     45.0) == float('inf')
    assert criteria.values_of({'stability_margins': {'gain_db': 6.0, 'phase_deg': 45.0}},
                              {})['stability_margins'] != 0.0    # nan: nothing measured
