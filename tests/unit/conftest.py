"""The unit tier imports no rclpy and starts no ROS graph.

In a session of this tier alone (``scripts/test.sh`` runs it so, and ``pytest tests/unit``)
an import of rclpy fails where it happens, and a test after which rclpy is loaded anyway
errors. In a session that also collects tests/graph the graph tier's imports load rclpy
first, so the guard cannot tell and says so once."""

from __future__ import annotations

import os
import sys

import pytest

UNIT = os.path.dirname(os.path.abspath(__file__))


class RclpyRefused:
    """A meta-path finder that refuses rclpy (the unit tier's rule)."""

    def find_spec(self, name, path=None, target=None):
        if name == 'rclpy' or name.startswith('rclpy.'):
            raise ImportError(f'the unit tier imports no rclpy (tests/unit/conftest.py): '
                              f'{name} was imported; move the test to tests/graph or keep '
                              f'the code it calls free of ROS')
        return None


def unit_only(config) -> bool:
    paths = [os.path.abspath(str(arg).split('::')[0]) for arg in config.args] or [
        os.path.abspath(str(config.invocation_params.dir))]
    return all(path == UNIT or path.startswith(UNIT + os.sep) for path in paths)


def pytest_configure(config):
    config.stash[GUARDED] = unit_only(config)
    if config.stash[GUARDED]:
        if any(name.split('.')[0] == 'rclpy' for name in sys.modules):
            raise pytest.UsageError('rclpy was loaded before the unit tier started')
        sys.meta_path.insert(0, RclpyRefused())


GUARDED = pytest.StashKey[bool]()


@pytest.fixture(autouse=True)
def no_rclpy_loaded(request):
    """After each test of a guarded session: rclpy is not loaded (a test error naming it)."""
    yield
    if request.config.stash.get(GUARDED, False):
        loaded = sorted(name for name in sys.modules if name.split('.')[0] == 'rclpy')
        assert not loaded, (f'the unit tier imports no rclpy, and {", ".join(loaded[:3])} '
                            f'was loaded by this test')


def pytest_report_header(config):
    if not config.stash.get(GUARDED, False):
        return ('unit tier: collected with tests/graph, so its rclpy guard is off (run '
                'tests/unit on its own: scripts/test.sh does)')
    return 'unit tier: rclpy refused (tests/unit/conftest.py)'
