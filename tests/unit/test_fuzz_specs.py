"""Fuzzing the YAML a user writes (docs/reliability.md, "Bad input files: specs, scenarios,
profiles, tables, messages"): scenario files as ``scripts/sil.sh --scenario`` reads them,
campaign specs as ``scripts/campaign.sh`` does, and a spec's criteria. Each case is a
structured-but-wrong document or a byte mutation of a shipped file, given to the parsers the
command calls, in-process; it must succeed or end with the command's one-line
ConfigurationError (exit 2), write nothing and leave its input as it was."""

from __future__ import annotations

import glob
import os

import yaml
from campaign_specs import SHORT
from fuzz_inputs import (
    VALUES,
    case_directory,
    mutated,
    nothing_written_but,
    only_refused_with_one_line,
)
from fuzzing import fuzz_settings
from helpers import REPO_ROOT
from hypothesis import given
from hypothesis import strategies as st
from rlv_experiments import campaign_spec

from rlv_analysis import criteria as run_criteria
from rlv_common.params import ConfigurationError
from rlv_guidance.command_profile import ProfileError, load_profile, resolve_profile_path
from rlv_plant.plant_parameters import PARAMETERS as PLANT_PARAMETERS
from rlv_sil import engines
from rlv_sil import scenario as scenarios

SCENARIO_FILES = sorted(glob.glob(os.path.join(REPO_ROOT, 'ros2_ws', 'src', 'rlv_sil',
                                               'scenarios', '*.yaml')))
SPEC_FILES = sorted(glob.glob(os.path.join(REPO_ROOT, 'campaigns', '*.yaml')))
SCENARIO_KEYS = sorted(scenarios.scenario_parameters())
PLANT_KEYS = sorted(spec.name for spec in PLANT_PARAMETERS)
SHIPPED = {path: open(path, 'rb').read() for path in SCENARIO_FILES + SPEC_FILES}


def sil_resolves(path: str, run_dir: str) -> None:
    """What ``scripts/sil.sh --scenario PATH`` does before it flies: the scenario, the
    guidance profile it names, the run resolved and validated (nothing made yet)."""
    scenario = scenarios.apply_overrides(scenarios.load_scenario(path))
    try:
        load_profile(resolve_profile_path(scenario.guidance))
    except ProfileError as error:
        raise ConfigurationError(str(error)) from None
    engines.settings_for(scenario, run_dir)


def fuzz_scenario(content: bytes) -> None:
    with case_directory() as directory:
        scenario_case(directory, content)


def scenario_case(directory, content: bytes) -> None:
    path = os.path.join(directory, 'scenario.yaml')
    with open(path, 'wb') as handle:
        handle.write(content)
    with nothing_written_but(directory), only_refused_with_one_line(ConfigurationError):
        sil_resolves(path, os.path.join(directory, 'run'))
    assert not os.path.exists(os.path.join(directory, 'run'))


def fuzz_spec(content: bytes) -> None:
    with case_directory() as directory:
        spec_case(directory, content)


def spec_case(directory, content: bytes) -> None:
    path = os.path.join(directory, 'spec.yaml')
    with open(path, 'wb') as handle:
        handle.write(content)
    with nothing_written_but(directory), only_refused_with_one_line(ConfigurationError):
        campaign_spec.load_spec(path)


def dump(document) -> bytes:
    return yaml.safe_dump(document, allow_unicode=True, sort_keys=False).encode('utf-8')


plant_sections = st.dictionaries(st.sampled_from(PLANT_KEYS) | st.text(max_size=8), VALUES,
                                 max_size=4)
scenario_documents = st.dictionaries(
    st.sampled_from(SCENARIO_KEYS) | st.text(max_size=8),
    VALUES | plant_sections, max_size=6) | st.builds(
        lambda plant, rest: {'plant': plant, **rest}, plant_sections,
        st.dictionaries(st.sampled_from(SCENARIO_KEYS), VALUES, max_size=3))


@fuzz_settings('scenario_yaml')
@given(document=scenario_documents)
def test_a_wrong_scenario_is_one_line(document):
    fuzz_scenario(dump(document))


@fuzz_settings('scenario_yaml')
@given(data=st.data())
def test_a_mutated_shipped_scenario_is_one_line(data):
    original = SHIPPED[data.draw(st.sampled_from(SCENARIO_FILES))]
    fuzz_scenario(data.draw(mutated(original)))


dispersion_entries = st.dictionaries(
    st.sampled_from([f'plant.{key}' for key in PLANT_KEYS] + ['duration_s', 'guidance',
                                                              'controller_gains.k1', 'live'])
    | st.text(max_size=10),
    st.dictionaries(st.sampled_from(['uniform', 'normal', 'truncated_normal', 'log_uniform',
                                     'choice', 'shared', 'mean', 'std']) | st.text(max_size=6),
                    VALUES, max_size=3) | VALUES, max_size=3)
spec_documents = st.builds(
    lambda changes, dispersions, drop: {
        **{key: value for key, value in SHORT.items() if key not in drop},
        **changes, **({'dispersions': dispersions} if dispersions is not None else {})},
    st.dictionaries(st.sampled_from(list(campaign_spec.SPEC_KEYS) + SCENARIO_KEYS)
                    | st.text(max_size=8), VALUES, max_size=4),
    st.none() | dispersion_entries,
    st.sets(st.sampled_from(sorted(SHORT)), max_size=3))


@fuzz_settings('campaign_spec')
@given(document=spec_documents)
def test_a_wrong_campaign_spec_is_one_line(document):
    fuzz_spec(dump(document))


@fuzz_settings('campaign_spec')
@given(data=st.data())
def test_a_mutated_shipped_campaign_spec_is_one_line(data):
    original = SHIPPED[data.draw(st.sampled_from(SPEC_FILES))]
    fuzz_spec(data.draw(mutated(original)))


criteria_entries = st.none() | VALUES | st.dictionaries(
    st.sampled_from(sorted(run_criteria.CRITERIA) + ['tracking', 'settles'])
    | st.text(max_size=10),
    st.dictionaries(st.sampled_from(['after_s', 'limit', 'outside_maneuvers', 'axes'])
                    | st.text(max_size=6), VALUES, max_size=3) | VALUES, max_size=3)


@fuzz_settings('criteria')
@given(entries=criteria_entries, duration_s=st.floats(0.01, 100))
def test_wrong_criteria_are_one_line(entries, duration_s):
    with only_refused_with_one_line(ConfigurationError):
        criteria = campaign_spec.parse_criteria(entries)
        campaign_spec.check_criteria_windows(criteria, duration_s)
        assert criteria, 'no criterion: every run would pass unjudged'


# ------------------------------------------------------------------ what the fuzzing found
def test_a_scenario_or_spec_that_is_not_utf8_is_one_line():
    """Found by the fuzzing: a byte that is not UTF-8 raised UnicodeDecodeError from
    load_scenario and load_spec (and golden.load_tolerances)."""
    from rlv_analysis import golden
    for load, what in ((scenarios.load_scenario, 'scenario.yaml'),
                       (campaign_spec.load_spec, 'spec.yaml'),
                       (golden.load_tolerances, 'tolerances.yaml')):
        with case_directory() as directory:
            path = os.path.join(directory, what)
            with open(path, 'wb') as handle:
                handle.write(b'# \xdf\xff\nduration_s: 1\n')
            with only_refused_with_one_line(ConfigurationError):
                load(path)
                raise AssertionError(f'{what}: bytes that are not UTF-8 were read')


def test_a_key_with_a_line_break_is_echoed_on_one_line():
    """Found by the fuzzing: an unknown key holding a carriage return broke the one-line
    error that names it; ConfigurationError shows control characters escaped."""
    with case_directory() as directory:
        path = os.path.join(directory, 'scenario.yaml')
        with open(path, 'wb') as handle:
            handle.write(dump({'plant': {'bad\rkey': 1}}))
        run_dir = os.path.join(directory, 'run')
        with only_refused_with_one_line(ConfigurationError):
            sil_resolves(path, run_dir)
            raise AssertionError('an unknown plant key was accepted')
        try:
            sil_resolves(path, run_dir)
        except ConfigurationError as error:
            assert 'bad\\rkey' in str(error)
