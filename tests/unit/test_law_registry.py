"""Adding a law = one module + one registry line (rlv_controller/README.md, "Adding your own
law"): registration, resolution and undoing it (tests/graph/test_law_plugin.py flies a
registered law in the graph)."""

from __future__ import annotations

import sys
import textwrap

import pytest
from rotational import nominal_inertia_matrix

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


@pytest.fixture
def pd_law(tmp_path, monkeypatch):
    """tmp_pd_law.PDLaw on sys.path and registered as 'pd_test'; all undone afterwards."""
    (tmp_path / 'tmp_pd_law.py').write_text(textwrap.dedent(PD_LAW))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(laws, 'REGISTRY', dict(laws.REGISTRY))     # restored after the test
    monkeypatch.delitem(sys.modules, 'tmp_pd_law', raising=False)
    laws.register_law('pd_test', 'tmp_pd_law:PDLaw')                # the one registry line
    yield 'pd_test'
    sys.modules.pop('tmp_pd_law', None)


def test_registered_law_is_listed_resolved_and_undone(pd_law):
    assert pd_law in laws.law_names() and pd_law in laws.LAWS
    law_class = laws.law_class(pd_law)
    assert law_class.__module__ == 'tmp_pd_law' and set(law_class.PARAMETERS) == {'kp', 'kd'}
    law = laws.make_law(pd_law, {'kp': 0.5}, nominal_inertia_matrix(), 0.01)
    assert law.params == {'kp': 0.5, 'kd': 2.0}
    with pytest.raises(ValueError, match='already registered'):
        laws.register_law(pd_law, 'tmp_pd_law:PDLaw')


def test_registry_rejects_bad_targets(monkeypatch):
    monkeypatch.setattr(laws, 'REGISTRY', dict(laws.REGISTRY))
    with pytest.raises(ValueError, match='package.module:Class'):
        laws.register_law('broken', 'no_colon_here')
    with pytest.raises(ValueError, match='not a ControlLaw'):
        laws.register_law('broken', dict)
    laws.register_law('missing', 'no_such_module_anywhere:Law')    # checked on use only
    assert 'missing' in laws.law_names()
    with pytest.raises(ValueError, match="cannot import 'no_such_module_anywhere:Law'"):
        laws.law_class('missing')
    laws.register_law('not_a_law', 'math:pi')
    with pytest.raises(ValueError, match='not a ControlLaw subclass'):
        laws.make_law('not_a_law', {}, nominal_inertia_matrix(), 0.01)


def test_registration_is_undone_after_the_test():
    assert 'pd_test' not in laws.law_names() and 'missing' not in laws.law_names()


