"""A run resolved once: the parameter schema, the torque-limit meaning, RunSettings.

No ROS graph: the scenario is resolved into every node's parameters and written
as settings.json and params/*.yaml, as the runner does before it starts a node.
"""

from __future__ import annotations

import json
import pathlib
import re

import pytest
import yaml

from rlv_common import params, run_settings, torque_limit
from rlv_common.params import ConfigurationError, ParameterSpec, validate_value, validate_values
from rlv_common.reference_vehicle import TORQUE_LIMIT_NM
from rlv_sil import scenario as scenarios

SRC = pathlib.Path(__file__).resolve().parents[2] / 'ros2_ws' / 'src'


# ------------------------------------------------------------------ the schema

def test_bounds_are_keyword_only():
    with pytest.raises(TypeError):
        ParameterSpec('substeps', 1, 'RK4 sub-steps', 1, 10000)     # noqa - the old form
    spec = ParameterSpec('substeps', 1, 'RK4 sub-steps', minimum=1, maximum=10000)
    assert validate_value(spec, 3) == 3 and validate_value(spec, 3.0) == 3
    with pytest.raises(ConfigurationError, match=r"'substeps'.*below the minimum 1"):
        validate_value(spec, 0)
    with pytest.raises(ConfigurationError, match='expected an integer'):
        validate_value(spec, 2.5)
    with pytest.raises(ConfigurationError, match='expected an integer'):
        validate_value(spec, True)


def test_a_per_axis_vector_takes_one_value_for_every_axis():
    spec = ParameterSpec('gain', [1.0, 2.0, 3.0], 'per axis', minimum=0.0, length=3,
                         broadcast=True)
    assert validate_value(spec, 0.5) == [0.5, 0.5, 0.5]
    assert validate_value(spec, [1, 2, 3]) == [1.0, 2.0, 3.0]
    with pytest.raises(ConfigurationError, match='expected 3 values, got 2'):
        validate_value(spec, [1.0, 2.0])
    with pytest.raises(ConfigurationError, match='not finite'):
        validate_value(spec, [1.0, float('nan'), 2.0])
    strict = ParameterSpec('vector', [0.0] * 3, 'no broadcast', length=3)
    with pytest.raises(ConfigurationError, match='list of numbers'):
        validate_value(strict, 1.0)


def test_not_set_is_a_value_only_where_the_default_is_none():
    optional = ParameterSpec('bound', None, 'optional', kind=params.DOUBLE, minimum=1.0)
    assert validate_value(optional, None) is None and validate_value(optional, 2) == 2.0
    with pytest.raises(ConfigurationError, match='below the minimum'):
        validate_value(optional, 0.5)
    with pytest.raises(ValueError, match='needs a kind'):
        ParameterSpec('untyped', None, 'no type')
    with pytest.raises(ConfigurationError, match='a value is required'):
        validate_value(ParameterSpec('x', 1.0, 'required'), None)


def test_validate_values_fills_defaults_and_names_an_unknown_key():
    rows = params.table(ParameterSpec('a', 1.0, 'a'), ParameterSpec('b', 'x', 'b',
                                                                       choices=('x', 'y')))
    assert validate_values(rows, {'b': 'y'}) == {'a': 1.0, 'b': 'y'}
    with pytest.raises(ConfigurationError, match=r'plant: unknown parameter\(s\): typo'):
        validate_values(rows, {'typo': 1}, 'plant')
    with pytest.raises(ConfigurationError, match="'z' is not one of x, y"):
        validate_values(rows, {'b': 'z'})
    with pytest.raises(ValueError, match='twice'):
        params.table(ParameterSpec('a', 1.0, 'a'), ParameterSpec('a', 2.0, 'again'))


def test_the_schema_class_is_defined_once_and_no_switch_bypasses_the_tables():
    sources = {path: path.read_text() for path in SRC.rglob('*.py')
               if 'build' not in path.parts and 'install' not in path.parts}
    definitions = [path for path, text in sources.items() if 'class ParameterSpec' in text]
    assert [path.name for path in definitions] == ['params.py']
    for switch in ('RLV_PLANT_KERNEL', 'RLV_EXECUTOR', 'RLV_RECORDER_NICE'):
        assert not [path for path, text in sources.items() if switch in text], switch
    exit_code_definitions = [path.name for path, text in sources.items()
                             if re.search(r'^EXIT_\w+\s*=|^EXIT_\w+,.*=', text, re.M)]
    assert exit_code_definitions == ['exit_codes.py']


# ------------------------------------------------------------ the torque limit

@pytest.mark.parametrize('mode, upper, lower, expected_bound', [
    ('symmetric', [3e5, 2e5, 4e5], None, 2e5),
    ('asymmetric', [3e5, 3e5, 3e5], [-1e5, -3e5, -3e5], 1e5),
    ('none', [3e5] * 3, [-3e5] * 3, torque_limit.UNLIMITED_LAW_BOUND_NM),
])
def test_what_a_limit_setting_means(mode, upper, lower, expected_bound):
    limits = torque_limit.resolve(mode, upper, lower)
    assert torque_limit.law_design_bound(limits) == (expected_bound, False)
    assert torque_limit.law_design_bound(limits, expected_bound) == (expected_bound, False)
    assert torque_limit.law_design_bound(limits, 5e4) == (5e4, True)
    if mode == 'none':
        assert limits.upper_Nm is None and limits.lower_Nm is None and limits.text == 'none'
        return
    assert limits.upper_Nm == tuple(upper)
    assert limits.lower_Nm == (tuple(-u for u in upper) if mode == 'symmetric'
                               else tuple(lower))
    assert torque_limit.TorqueLimits.from_document(limits.to_document()) == limits


def test_a_limit_without_both_signs_is_refused():
    with pytest.raises(ValueError, match='lower < 0 < upper'):
        torque_limit.resolve('symmetric', [0.0, 1.0, 1.0])
    with pytest.raises(ValueError, match='mode must be one of'):
        torque_limit.resolve('clipped', [1.0] * 3)


# ------------------------------------------------------------ a resolved run

def resolved(tmp_path, **overrides):
    scenario = scenarios.apply_overrides(scenarios.load_scenario('case2'), **overrides)
    return scenarios.resolve_run(scenario, str(tmp_path))


def test_the_reference_run_resolves_from_the_tables_defaults(tmp_path):
    from rlv_controller.laws import law_class
    from rlv_plant.plant_parameters import PARAMETERS
    settings = resolved(tmp_path)
    plant = settings.nodes['plant']
    for spec in PARAMETERS:
        if spec.name != 'lockstep_peers':
            assert plant[spec.name] == spec.default, spec.name
    assert plant['lockstep_peers'] == ['guidance', 'controller', 'recorder']
    assert settings.torque_limits.upper_Nm == (TORQUE_LIMIT_NM,) * 3
    controller = settings.nodes['controller']
    assert controller['torque_limit_Nm'] == TORQUE_LIMIT_NM
    for name, spec in law_class('cabftsmc').PARAMETERS.items():
        assert controller[name] == spec.default, name
    assert settings.nodes['recorder']['output_dir'] == str(tmp_path / 'bag')
    assert not settings.law_torque_limit_differs_from_plant


def test_one_torque_limit_setting_reaches_plant_law_and_summary(tmp_path):
    settings = resolved(tmp_path, torque_limit='2e5')
    assert settings.nodes['plant']['torque_limit_Nm'] == [2e5] * 3
    assert settings.nodes['controller']['torque_limit_Nm'] == 2e5
    assert settings.summary_fields()['torque_limit'] == '200000 N m'
    unlimited = resolved(tmp_path, torque_limit='none')
    assert unlimited.torque_limits.upper_Nm is None
    assert unlimited.nodes['controller']['torque_limit_Nm'] == 1e9
    mismatch = resolved(tmp_path, torque_limit='2e5', law_torque_limit=3e5)
    assert mismatch.nodes['controller']['torque_limit_Nm'] == 3e5
    assert mismatch.law_torque_limit_differs_from_plant


def test_an_asymmetric_limit_designs_for_its_smallest_magnitude(tmp_path):
    settings = resolved(tmp_path, plant={'torque_limit_mode': 'asymmetric',
                                         'torque_limit_Nm': 3e5,
                                         'torque_limit_lower_Nm': [-2e5, -3e5, -3e5]})
    assert settings.torque_limits.lower_Nm == (-2e5, -3e5, -3e5)
    assert settings.nodes['controller']['torque_limit_Nm'] == 2e5


@pytest.mark.parametrize('plant, gains, message', [
    ({'no_such_parameter': 1.0}, {}, r"plant: unknown parameter\(s\): no_such_parameter"),
    ({'duration_s': 5.0}, {}, 'plant.duration_s: set by the runner'),
    ({'inertia_error_scale': 99.0}, {}, "'inertia_error_scale': value 99.0 is above"),
    ({}, {'torque_limit_Nm': 1e5}, 'controller_gains.torque_limit_Nm: set by the runner'),
    ({}, {'k3': -1.0}, "'k3': value -1.0 is below the minimum"),
    ({}, {'q2': 4}, "'q2' = 4 and 'p2' = 7 must be positive odd integers"),
    ({}, {'kp': 1.0}, r"controller: unknown parameter\(s\): kp"),
])
def test_a_bad_value_is_one_line_naming_it_before_anything_starts(tmp_path, plant, gains,
                                                                   message):
    with pytest.raises(ConfigurationError, match=message) as info:
        scenario = scenarios.apply_overrides(scenarios.load_scenario('case2'), plant=plant,
                                             controller_gains=gains)
        scenarios.resolve_run(scenario, str(tmp_path))
    assert '\n' not in str(info.value)


def test_settings_and_parameter_files_say_the_same(tmp_path):
    settings = resolved(tmp_path, torque_limit='2.5e5')
    settings.write(str(tmp_path))
    files = scenarios.write_parameter_files(settings, str(tmp_path))
    back = run_settings.read(str(tmp_path))
    assert back == settings
    for node, path in files.items():
        assert yaml.safe_load(pathlib.Path(path).read_text())[node]['ros__parameters'] == \
            json.loads(json.dumps(settings.nodes[node]))


def test_a_run_directory_without_settings_is_named(tmp_path):
    with pytest.raises(run_settings.SettingsError, match='settings.json not found'):
        run_settings.read(str(tmp_path))
    (tmp_path / 'settings.json').write_text('{"scenario": 1}')
    with pytest.raises(run_settings.SettingsError, match='cannot read the run settings'):
        run_settings.read(str(tmp_path))


def test_a_scenario_file_states_only_what_differs(tmp_path):
    case1 = scenarios.load_scenario('case1')
    assert case1.controller == 'abftsmc' and case1.plant == {'torque_limit_mode': 'none'}
    reference = scenarios.load_scenario('case2')
    assert reference.plant == {} and reference.controller_gains == {}
    path = tmp_path / 'mine.yaml'
    path.write_text(yaml.safe_dump(reference.document()))
    assert scenarios.load_scenario(str(path)).document() == reference.document()
    path.write_text('name: mine\nduraton_s: 5\n')
    with pytest.raises(ConfigurationError, match=r"unknown scenario key\(s\) \['duraton_s'\]"):
        scenarios.load_scenario(str(path))
