"""CABFTSMC's ablations (docs/baselines.md): each takes one of the paper's elements out by
gains alone, reaches the controller through the scenario (``ablate``, ``--ablate``, a
campaign key), and the ablated law still matches the written equations
(``test_law_equations``' truth, whose powers are general: q/p = 1 is the linear term). No ROS.
"""

from __future__ import annotations

import pytest
from test_law_equations import J0, OVERRIDES, SAMPLES, T, check_steps

from rlv_common.params import ConfigurationError
from rlv_controller.laws import ablation_variants, law_class, make_law
from rlv_sil import scenario as scenarios

ABLATIONS = [name for law, name in ablation_variants() if law == 'cabftsmc']


def test_cabftsmc_has_the_papers_elements_as_ablations_and_the_baselines_none():
    assert ABLATIONS == ['terminal', 'adaptive', 'beta']
    assert all(law == 'cabftsmc' for law, _ in ablation_variants())


@pytest.mark.parametrize('case', sorted(SAMPLES))
@pytest.mark.parametrize('ablation', ABLATIONS)
def test_the_ablated_law_matches_the_written_equations(ablation, case):
    gains = {**OVERRIDES['cabftsmc'], **law_class('cabftsmc').ablation_gains(ablation)}
    law = make_law('cabftsmc', gains, J0, T)
    p = dict(law.params)
    _, expected = check_steps('cabftsmc', case, law, p)
    rho1, rho3, beta = expected['estimates']
    if ablation == 'terminal':
        assert p['q1'] == p['p1'] == p['q2'] == p['p2'] == 1
    if ablation == 'adaptive':      # frozen where the full law's estimates grow
        assert (rho1, rho3) == (p['rho1_initial'], p['rho3_initial'])
    if ablation == 'beta':          # even where the command saturates
        assert beta == 1.0


def test_the_scenario_key_sets_the_gains_over_the_preset_and_under_controller_gains():
    scenario = scenarios.apply_overrides(scenarios.load_scenario('case2'), preset='paper',
                                         ablate=' adaptive,beta ',
                                         controller_gains={'gamma3': 0.25})
    assert scenario.ablate == 'adaptive,beta'
    settings = scenarios.resolve_run(scenario, '')
    controller = settings.nodes['controller']
    assert controller['gamma1'] == 0.0 and controller['gamma4'] == 0.0
    assert controller['gamma3'] == 0.25                       # controller_gains win
    assert controller['inv_theta_gated'] is False             # the paper preset stays
    assert settings.summary_fields()['ablate'] == 'adaptive,beta'
    assert 'ablate' not in scenarios.resolve_run(scenarios.load_scenario('case2'),
                                                 '').summary_fields()


@pytest.mark.parametrize('keys, needle', [
    ({'ablate': 'filterless'}, "unknown ablation 'filterless' of law 'cabftsmc'; available: "
                               'terminal, adaptive, beta'),
    ({'ablate': 'terminal', 'controller': 'indi'}, "of law 'indi'; available: none"),
    ({'ablate': 'beta', 'controller_command': 'true'}, 'external controller'),
])
def test_an_ablation_the_law_does_not_have_is_refused_in_one_line(keys, needle):
    with pytest.raises(ConfigurationError) as error:
        scenarios.apply_overrides(scenarios.load_scenario('case2'), **keys)
    assert needle in str(error.value) and '\n' not in str(error.value)


def test_a_campaign_chooses_ablations():
    from rlv_experiments import campaign_spec
    spec = campaign_spec.parse_spec({'name': 'ablations', 'base': 'case2', 'runs': 6,
                                     'dispersions': {'ablate': {'choice': ['', 'terminal',
                                                                           'adaptive,beta']}}})
    chosen = {campaign_spec.apply_values(spec.base, values, 'run').ablate
              for values in campaign_spec.sample(spec)}
    assert chosen <= {'', 'terminal', 'adaptive,beta'} and len(chosen) > 1
    with pytest.raises(ConfigurationError, match="unknown ablation 'nope'"):
        campaign_spec.parse_spec({'name': 'bad', 'base': 'case2', 'ablate': 'nope'})
