"""A law written outside the workspace and registered by its import path (the ``pd_law``
fixture of both tiers' law-registry tests, and ``module_pd_law`` for a module's runs,
loaded by tests/conftest.py)."""

from __future__ import annotations

import sys
import textwrap

import pytest

from rlv_controller import laws

PD_LAW = '''
"""A PD law: u = -J0 (kp R^-1 (Omega - Omega_c) + kd omega)."""
import numpy as np

from rlv_controller.laws.base import (ControlLaw, ControlOutput, ParameterSpec,
                                      kinematics_matrix_inverse, table)


class PDLaw(ControlLaw):
    NAME = 'pd_test'
    PARAMETERS = table(
        ParameterSpec('kp', 1.0, 'attitude gain (1/s^2)', minimum=0.0, maximum=100.0),
        ParameterSpec('kd', 2.0, 'rate gain (1/s)', minimum=0.0, maximum=100.0),
    )

    def reset(self):
        pass

    def step(self, attitude_rad, body_rate_radps, command_rad):
        e1 = np.asarray(attitude_rad) - np.asarray(command_rad)
        r_inv = kinematics_matrix_inverse(attitude_rad[0], attitude_rad[1])
        torque = -self.J0 @ (self.params['kp'] * r_inv @ e1 + self.params['kd'] * body_rate_radps)
        return ControlOutput(torque, {'s1': e1, 's2': np.asarray(body_rate_radps),
                                      'rate_command': np.zeros(3),
                                      'adaptive_estimates': np.zeros(3),
                                      'saturation_degree': np.ones(3)})
'''


def registered_pd_law(directory, monkeypatch):
    """tmp_pd_law.PDLaw written to ``directory``, on sys.path and registered as 'pd_test'
    (``monkeypatch`` undoes it)."""
    (directory / 'tmp_pd_law.py').write_text(textwrap.dedent(PD_LAW))
    monkeypatch.syspath_prepend(str(directory))
    monkeypatch.setattr(laws, 'REGISTRY', dict(laws.REGISTRY))     # restored after the test
    monkeypatch.delitem(sys.modules, 'tmp_pd_law', raising=False)
    laws.register_law('pd_test', 'tmp_pd_law:PDLaw')                # the one registry line
    return 'pd_test'


@pytest.fixture
def pd_law(tmp_path, monkeypatch):
    """tmp_pd_law.PDLaw on sys.path and registered as 'pd_test'; all undone afterwards."""
    yield registered_pd_law(tmp_path, monkeypatch)
    sys.modules.pop('tmp_pd_law', None)


@pytest.fixture(scope='module')
def module_pd_law(tmp_path_factory):
    """``pd_law`` for the runs of a whole module."""
    with pytest.MonkeyPatch.context() as monkeypatch:
        yield registered_pd_law(tmp_path_factory.mktemp('pd_law'), monkeypatch)
    sys.modules.pop('tmp_pd_law', None)
