"""Adding a criterion = one registration (docs/campaigns.md, "Adding a criterion").

The test registers a criterion from outside the package, with a setting of its own, and
shows that a campaign spec validates it like the bench's own criteria and that a run flown
on a worker's path (``campaign_tasks.run_task``, the direct engine: no ROS graph) is judged
by it: its value, verdict, margin and limit land in the row.
"""

from __future__ import annotations

import json

import pytest
from rlv_experiments import campaign_spec
from rlv_experiments.campaign_run import Campaign
from rlv_experiments.campaign_tasks import run_task

from rlv_analysis import criteria
from rlv_analysis.metrics import AXES
from rlv_common.params import ConfigurationError

SPEC = {'name': 'peak', 'base': 'case2', 'runs': 2, 'seed': 5, 'duration_s': 1.6,
        'dispersions': {'plant.inertia_error_scale': {'uniform': [-0.1, 0.1]}}}


def peak_torque_Nm(settings: dict, metrics: dict, series) -> float:
    """The user's criterion: the largest torque on any axis, applied or (``commanded``)
    commanded by the law."""
    key = 'peak_command_Nm' if settings['commanded'] else 'peak_applied_Nm'
    return max(metrics['torque'][axis][key] for axis in AXES)


@pytest.fixture
def registry(monkeypatch):
    """The registry with the user's criterion added; restored after the test."""
    monkeypatch.setattr(criteria, 'CRITERIA', dict(criteria.CRITERIA))
    criteria.register_criterion('peak_torque_Nm', peak_torque_Nm, {'commanded': False})
    return criteria.CRITERIA


def test_registration_is_checked():
    with pytest.raises(ValueError, match='already registered'):
        criteria.register_criterion('settling_time_s', peak_torque_Nm)
    with pytest.raises(ValueError, match='identifier'):
        criteria.register_criterion('peak torque', peak_torque_Nm)
    with pytest.raises(ValueError, match="default of 'limit'"):
        criteria.register_criterion('peak_torque_Nm', peak_torque_Nm, {'limit': -1.0})
    assert 'peak_torque_Nm' not in criteria.CRITERIA


def test_a_registered_criterion_is_validated_in_a_campaign_spec(registry):
    spec = campaign_spec.parse_spec({**SPEC, 'criteria': {'peak_torque_Nm': {'limit': 3e5}}})
    # Its defaults are filled in, its numbers made floats, like the bench's own criteria.
    assert spec.criteria == {'peak_torque_Nm': {'commanded': False, 'limit': 300000.0}}
    for settings, key in (({}, 'criteria.peak_torque_Nm.limit'),
                          ({'limit': 3e5, 'commanded': 1}, 'criteria.peak_torque_Nm.commanded'),
                          ({'limit': 3e5, 'axis': 'roll'}, 'criteria.peak_torque_Nm'),
                          ({'limit': -5.0}, 'criteria.peak_torque_Nm.limit')):
        with pytest.raises(ConfigurationError) as error:
            campaign_spec.parse_spec({**SPEC, 'criteria': {'peak_torque_Nm': settings}})
        assert str(error.value).startswith(key), (settings, str(error.value))


def test_an_unregistered_criterion_is_refused_naming_the_known_ones():
    with pytest.raises(ConfigurationError) as error:
        campaign_spec.parse_spec({**SPEC, 'criteria': {'peak_torque_Nm': {'limit': 3e5}}})
    assert 'criteria.peak_torque_Nm: unknown criterion' in str(error.value)
    assert 'max_error_after_deg' in str(error.value)


def test_a_registered_criterion_judges_a_run(registry, tmp_path):
    spec = campaign_spec.parse_spec({**SPEC, 'criteria': {
        'max_error_after_deg': {'after_s': 1.0, 'limit': 30.0},
        'peak_torque_Nm': {'limit': 1e9, 'commanded': True}}})
    runs = Campaign(spec, str(tmp_path / 'c'), 'all', {}, 'direct')
    run_dir = tmp_path / 'run'
    fields = run_task({'run_dir': str(run_dir), 'criteria': spec.criteria,
                       'scenario_yaml': runs.scenario_yaml(0), 'sample': runs.samples[0],
                       'keep_recordings': 'all', 'stop_event': 'unused', 'engine': 'direct'})
    assert fields['status'] == 'ok', fields
    # The value is the criterion's function of the run: the commanded peak, not the applied.
    commanded = max(fields[f'peak_command_Nm.{axis}'] for axis in AXES)
    assert fields['value.peak_torque_Nm'] == commanded > 0.0
    assert fields['pass.peak_torque_Nm'] is True and fields['limit.peak_torque_Nm'] == 1e9
    assert fields['margin.peak_torque_Nm'] == pytest.approx((1e9 - commanded) / 1e9)
    assert fields['passed'] is True
    # The same run against a limit it exceeds fails, by the margin the limit says.
    metrics = json.loads((run_dir / 'summary.json').read_text())['metrics']
    tight = {'peak_torque_Nm': {'commanded': True, 'limit': commanded / 2}}
    assert criteria.evaluate(tight, metrics) == {'peak_torque_Nm': False}
    assert criteria.margins(tight, metrics)['peak_torque_Nm'] == pytest.approx(-1.0)
    # Not strict: a value equal to its limit passes; a strict criterion fails it.
    at_limit = {'peak_torque_Nm': {'commanded': True, 'limit': commanded}}
    assert criteria.evaluate(at_limit, metrics) == {'peak_torque_Nm': True}

    @criteria.criterion('peak_torque_strict_Nm', {'commanded': False}, strict=True)
    def peak_strict(settings, metrics, series):
        return peak_torque_Nm(settings, metrics, series)
    applied = max(fields[f'peak_applied_Nm.{axis}'] for axis in AXES)
    assert criteria.evaluate({'peak_torque_strict_Nm': {'commanded': False, 'limit': applied}},
                             metrics) == {'peak_torque_strict_Nm': False}
    assert criteria.values_of({'peak_torque_strict_Nm': {'commanded': False, 'limit': applied}},
                              metrics) == {'peak_torque_strict_Nm': applied}
