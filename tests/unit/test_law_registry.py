"""Adding a law = one module + one registry line (rlv_controller/README.md, "Adding your own
law"): registration, resolution and undoing it (tests/graph/test_law_plugin.py flies a
registered law in the graph)."""

from __future__ import annotations

import pytest
from rotational import nominal_inertia_matrix

from rlv_controller import laws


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


