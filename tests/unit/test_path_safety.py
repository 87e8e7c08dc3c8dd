"""Path safety (rlv_common.owned_paths, docs/reliability.md "Path safety"): a file may name
paths to read anywhere; what the bench writes stays inside the directory it owns, and a
directory it reads and writes into holds no link out of itself."""

from __future__ import annotations

import os

import pytest
import yaml
from campaign_specs import SHORT
from rlv_experiments import campaign_outputs, campaign_spec
from rlv_recording.run_layout import RunDataError

from rlv_analysis import report
from rlv_analysis.run_record import run_directory
from rlv_common.owned_paths import PathRefused, check_owned_directory, component, links_out
from rlv_common.params import ConfigurationError
from rlv_guidance.command_profile import resolve_profile_path
from rlv_sil import engines
from rlv_sil import scenario as scenarios


def snapshot(directory) -> dict:
    return {os.path.join(parent, name): os.path.getsize(os.path.join(parent, name))
            for parent, _, files in os.walk(directory) for name in files}


@pytest.mark.parametrize('name', ['../escape', '/etc/cron.d/x', 'a/b', '..', '.', 'a\0b',
                                  'line\nbreak', 'back\\slash'])
def test_a_name_that_is_not_one_path_component_is_refused(name):
    with pytest.raises(PathRefused) as error:
        component(name, 'name')
    assert '\n' not in str(error.value)


@pytest.mark.parametrize('name', ['case2', 'envelope-1.5', 'run_03', 'Höhe'])
def test_a_plain_name_is_one_component(name):
    assert component(name, 'name') == name


def test_a_scenario_named_out_of_its_runs_directory_is_refused(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump({'name': '../../outside', 'duration_s': 1.0}))
    with pytest.raises(ConfigurationError) as error:
        scenarios.load_scenario(str(path))
    assert 'name' in str(error.value) and '\n' not in str(error.value)


def test_reading_from_anywhere_is_the_users_choice(tmp_path):
    """An absolute guidance CSV, aero table directory or base scenario is read as given."""
    guidance = resolve_profile_path('reference')
    path = tmp_path / 'abs.yaml'
    path.write_text(yaml.safe_dump({'guidance': os.path.abspath(guidance),
                                    'plant': {'aero_table_dir': str(tmp_path)}}))
    scenario = scenarios.load_scenario(str(path))
    assert scenario.guidance == os.path.abspath(guidance)
    spec = campaign_spec.parse_spec({**SHORT, 'base': str(path), 'runs': 2},
                                    str(tmp_path / 'spec.yaml'))
    assert spec.base.guidance == os.path.abspath(guidance)


@pytest.fixture
def outside(tmp_path):
    directory = tmp_path / 'outside'
    directory.mkdir()
    (directory / 'precious.txt').write_text('not the bench\'s\n')
    return directory


def test_a_run_directory_with_a_link_out_is_refused_before_anything_is_read(tmp_path, outside,
                                                                             capsys):
    run_dir = tmp_path / 'run'
    (run_dir / 'bag').mkdir(parents=True)
    (run_dir / 'figures').symlink_to(outside, target_is_directory=True)
    before = snapshot(outside)
    with pytest.raises(RunDataError) as error:
        run_directory(str(run_dir))
    assert 'figures' in str(error.value) and '\n' not in str(error.value)
    assert report.main([str(run_dir)]) != 0
    stderr = capsys.readouterr().err.strip()
    assert stderr.startswith('report: error:') and 'symbolic link' in stderr
    assert len(stderr.splitlines()) == 1
    assert snapshot(outside) == before


def test_a_link_that_stays_inside_is_fine(tmp_path):
    run_dir = tmp_path / 'run'
    (run_dir / 'bag').mkdir(parents=True)
    (run_dir / 'bag' / 'bag_0.mcap').write_bytes(b'')
    (run_dir / 'latest.mcap').symlink_to(run_dir / 'bag' / 'bag_0.mcap')
    assert links_out(str(run_dir)) == []
    assert check_owned_directory(str(run_dir)) == str(run_dir)


def test_a_run_is_not_flown_into_a_directory_with_a_link_out(tmp_path, outside):
    run_dir = tmp_path / 'run'
    run_dir.mkdir()
    (run_dir / 'logs').symlink_to(outside, target_is_directory=True)
    scenario = scenarios.apply_overrides(scenarios.load_scenario('case2'), duration_s=0.1)
    before = snapshot(outside)
    with pytest.raises(ConfigurationError) as error:
        engines.settings_for(scenario, str(run_dir))
    assert 'logs' in str(error.value)
    assert snapshot(outside) == before


def test_a_campaign_directory_with_a_link_out_is_refused(tmp_path, outside):
    out_dir = tmp_path / 'campaign'
    out_dir.mkdir()
    (out_dir / 'rows').symlink_to(outside, target_is_directory=True)
    spec = campaign_spec.parse_spec({**SHORT, 'runs': 2}, str(tmp_path / 'spec.yaml'))
    before = snapshot(outside)
    with pytest.raises(ConfigurationError) as error:
        campaign_outputs.prepare(spec, str(out_dir), resume=True)
    assert 'rows' in str(error.value) and '\n' not in str(error.value)
    assert snapshot(outside) == before
    assert not (out_dir / 'campaign.yaml').exists()
