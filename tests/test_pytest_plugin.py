"""The pytest plugin users' SIL tests load (rlv_sil.pytest_plugin, entry point pytest11):
the sil_run fixture on every engine, the golden-run assertion, and the example test file
run by pytest as a user runs it."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from conftest import REPO_ROOT


def test_the_three_engines_fly_the_same_run(sil_run):
    runs = {engine: sil_run('case2', duration_s=1.5, engine=engine)
            for engine in ('direct', 'in_process', 'graph')}
    for engine, run in runs.items():
        assert run.ok, (engine, run.failure)
        assert run.series.time_s.size == 151
    assert len({run.digest for run in runs.values()}) == 1
    assert runs['direct'].metrics == runs['graph'].metrics
    assert {engine: run.summary['engine'] for engine, run in runs.items()} == {
        engine: engine for engine in runs}


def test_the_golden_assertion_names_the_first_violation(sil_run):
    golden = sil_run('case2', duration_s=1.0)
    other = sil_run('case2', duration_s=1.0, controller='abftsmc')
    golden.assert_within(golden.run_dir)
    with pytest.raises(AssertionError, match=r'\[(alpha|beta|sigma|p|q|r|roll|pitch|yaw)\] '
                                             r'at t=\d+\.\d{3} s'):
        other.assert_within(golden.run_dir)
    other.assert_within(golden.run_dir, {'attitude_rad': {'abs': 10.0},
                                         'body_rate_radps': {'abs': 100.0},
                                         'torque_command_Nm': {'abs': 1e9},
                                         'applied_torque_Nm': {'abs': 1e9}})


def test_an_unknown_engine_is_refused(sil_run):
    from rlv_common.params import ConfigurationError
    with pytest.raises(ConfigurationError, match='engine: one of graph, in_process, direct'):
        sil_run('case2', engine='ground')
    with pytest.raises(ConfigurationError, match="'processes' is now 'graph'"):
        sil_run('case2', engine='processes')


def test_the_example_tests_pass_under_a_plain_pytest(tmp_path):
    """pytest finds the plugin by its entry point alone (no conftest, no -p)."""
    example = os.path.join(REPO_ROOT, 'examples', 'sil_tests')
    result = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                             '--rootdir', str(tmp_path), example], capture_output=True,
                            text=True, timeout=600, cwd=str(tmp_path),
                            stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stdout + result.stderr
    assert '3 passed' in result.stdout
