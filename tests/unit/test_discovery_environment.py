"""Every entry point keeps DDS on loopback (scripts/env.sh: the bench's profile from
rlv_common.ros_environment, or rmw's localhost range before the workspace is built;
.ci/run)."""

from __future__ import annotations

import os

import pytest
from helpers import REPO_ROOT

WRAPPERS = ['sil.sh', 'test.sh', 'run_node.sh', 'replay.sh', 'report.sh', 'compare.sh',
            'reproduce.sh', 'bench.sh', 'law_study.sh']


@pytest.mark.parametrize('script', WRAPPERS)
def test_every_entry_point_sources_the_local_discovery_environment(script):
    text = open(os.path.join(REPO_ROOT, 'scripts', script)).read()
    assert '/preamble.sh"' in text, f'{script} does not source scripts/preamble.sh'
    for sourcing in ('preamble.sh', 'bootstrap.sh'):
        assert 'scripts/env.sh' in open(os.path.join(REPO_ROOT, 'scripts', sourcing)).read() \
            or '/env.sh"' in open(os.path.join(REPO_ROOT, 'scripts', sourcing)).read()
    env_text = open(os.path.join(REPO_ROOT, 'scripts', 'env.sh')).read()
    assert 'python3 -m rlv_common.ros_environment' in env_text
    assert 'export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST' in env_text
    assert 'ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST' in open(
        os.path.join(REPO_ROOT, '.ci', 'run')).read()


