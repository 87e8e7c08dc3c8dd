"""The pytest plugin (rlv_sil.pytest_plugin) on the direct engine: the golden-run assertion
and the engine names."""

from __future__ import annotations

import pytest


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


