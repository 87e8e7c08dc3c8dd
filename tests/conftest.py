"""The suite's two tiers, marked by folder (docs/design.md §13): ``tests/unit`` imports no
rclpy and starts no ROS process (tests/unit/conftest.py holds it to that); ``tests/graph``
flies graphs. Every ROS test gets its own domain id; the wire stays on loopback (the
bench's environment, rlv_common.ros_environment, applied to this process: every child
started with ``os.environ`` inherits it)."""

from __future__ import annotations

import os

import pytest

from rlv_common import ros_environment
from rlv_common.domain import acquire_domain_id

ros_environment.apply()

TESTS = os.path.dirname(os.path.abspath(__file__))
pytest_plugins = ('law_plugins',)     # the pd_law fixture of both tiers
TIERS = ('unit', 'graph')


def pytest_addoption(parser):
    parser.addoption('--run-slow', action='store_true',
                     help='also run the tests marked slow (long closed-loop runs)')
    parser.addoption('--fuzz-long', action='store_true',
                     help='the fuzz tests at their long budget (tests/fuzzing.py: >= 10,000 '
                          'cases per format) instead of the suite\'s short one')


def pytest_configure(config):
    config.addinivalue_line('markers', 'slow: long run, skipped unless --run-slow')
    config.addinivalue_line('markers', 'unit: the tests of tests/unit (set by folder): no '
                                       'rclpy, no ROS process')
    config.addinivalue_line('markers', 'graph: the tests of tests/graph (set by folder): ROS '
                                       'graphs, nodes, processes')
    config.addinivalue_line('markers', 'timing: depends on wall-clock time (realtime pacing, '
                                       'deadlines, signals, CPU burners, a port chosen '
                                       'before it is bound): under pytest-xdist these run '
                                       'one after the other on one worker')


def pytest_sessionstart(session):
    import fuzzing
    fuzzing.configure(long_run=session.config.getoption('--fuzz-long'))


def tier_of(path) -> str | None:
    relative = os.path.relpath(str(path), TESTS).split(os.sep)
    return relative[0] if relative[0] in TIERS else None


@pytest.hookimpl(tryfirst=True)     # before xdist's own hook reads the groups
def pytest_collection_modifyitems(config, items):
    for item in items:
        tier = tier_of(item.path)
        if tier is not None:
            item.add_marker(getattr(pytest.mark, tier))
        if 'timing' in item.keywords:
            item.add_marker(pytest.mark.xdist_group('timing'))
    if config.getoption('--run-slow'):
        return
    skip = pytest.mark.skip(reason='slow: run with --run-slow')
    for item in items:
        if 'slow' in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def domain_id():
    """A ROS_DOMAIN_ID locked for this test only."""
    domain, lock = acquire_domain_id('auto')
    try:
        yield domain
    finally:
        lock.close()
