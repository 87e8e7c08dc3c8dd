"""The laws' presets (issue 25): ``bench`` (as shipped) and ``paper`` (every addition of
the bench off), their tables and docs/design.md's, the scenario and campaign keys."""

from __future__ import annotations

import os

import pytest
import yaml
from helpers import REPO_ROOT

from rlv_common.params import ConfigurationError
from rlv_controller.laws import PRESETS, additions_table, law_class, law_names

CRITERIA = {'max_error_after_deg': {'after_s': 1.5, 'limit': 5.0}}


def resolved_controller(**keys) -> dict:
    from rlv_sil import scenario as scenarios
    scenario = scenarios.apply_overrides(scenarios.load_scenario('case2'), **keys)
    return scenarios.resolve_run(scenario, '').nodes['controller']


@pytest.mark.parametrize('name', law_names())
def test_the_paper_preset_switches_every_addition_to_its_paper_value(name):
    law = law_class(name)
    assert law.preset_gains('bench') == {}
    paper = law.preset_gains('paper')
    assert set(paper) == {addition.parameter for addition in law.ADDITIONS}
    for addition in law.ADDITIONS:
        assert addition.parameter in law.PARAMETERS, addition.parameter
    controller = resolved_controller(controller=name, preset='paper')
    for key, value in paper.items():
        assert controller[key] == value, key
    defaults = resolved_controller(controller=name)
    assert all(defaults[key] == law.PARAMETERS[key].default for key in paper)


def test_the_fitted_laws_have_additions_and_the_paper_preset_differs():
    for name in ('abftsmc', 'cabftsmc'):
        law = law_class(name)
        changed = {key for key, value in law.preset_gains('paper').items()
                   if law.PARAMETERS[key].default != value}
        assert {'switching_boundary_s1', 'differentiator_linear_continuation'} <= changed
    assert {'inv_theta_gated', 'inv_theta_leakage_per_s', 'rate_command_limit_enabled',
            'conditional_integration'} <= set(law_class('cabftsmc').preset_gains('paper'))
    assert 'switching_boundary_s2' in law_class('abftsmc').preset_gains('paper')


def test_controller_gains_apply_over_the_preset():
    controller = resolved_controller(preset='paper',
                                     controller_gains={'switching_boundary_s1': 0.004})
    assert controller['switching_boundary_s1'] == 0.004
    assert controller['inv_theta_gated'] is False


def test_an_unknown_preset_and_a_preset_for_an_external_controller_are_refused():
    from rlv_sil import scenario as scenarios
    with pytest.raises(ConfigurationError, match=r"preset.*bench.*paper"):
        scenarios.apply_overrides(scenarios.load_scenario('case2'), preset='thesis')
    with pytest.raises(ConfigurationError, match='external controller'):
        scenarios.apply_overrides(scenarios.load_scenario('case2'), preset='paper',
                                  controller_command='true')
    with pytest.raises(ValueError, match='unknown preset'):
        law_class('cabftsmc').preset_gains('thesis')
    assert PRESETS == ('bench', 'paper')


def test_a_campaign_spec_sets_and_disperses_the_preset(tmp_path):
    from rlv_experiments import campaign_spec
    path = tmp_path / 'spec.yaml'
    path.write_text(yaml.safe_dump({'base': 'case2', 'runs': 4, 'preset': 'paper',
                                    'criteria': CRITERIA}))
    assert campaign_spec.load_spec(str(path)).base.preset == 'paper'
    path.write_text(yaml.safe_dump({'base': 'case2', 'runs': 8, 'criteria': CRITERIA,
                                    'dispersions': {'preset': {'choice': ['bench', 'paper']}}}))
    spec = campaign_spec.load_spec(str(path))
    assert {sample['preset'] for sample in campaign_spec.sample(spec)} == {'bench', 'paper'}
    path.write_text(yaml.safe_dump({'base': 'case2', 'runs': 2, 'preset': 'thesis',
                                    'criteria': CRITERIA}))
    with pytest.raises(ConfigurationError, match='preset'):
        campaign_spec.load_spec(str(path))


def test_design_md_holds_the_additions_table_of_the_code():
    with open(os.path.join(REPO_ROOT, 'docs', 'design.md'), encoding='utf-8') as handle:
        design = handle.read()
    table = '\n'.join(additions_table())
    assert table in design, 'docs/design.md: the presets table differs from the laws\' ' \
                            'ADDITIONS; paste rlv_controller.laws.additions_table()'


