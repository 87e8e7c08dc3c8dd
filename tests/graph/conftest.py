"""The graph tier's fixtures: the shared recorded reference run and an own rclpy Context."""

from __future__ import annotations

import os
import subprocess

import pytest
from helpers import REFERENCE_DURATION_S, REPO_ROOT


@pytest.fixture(scope='session')
def reference_run(tmp_path_factory):
    """One Case 2 run through ``scripts/sil.sh`` (with its report), flown once per session
    (and xdist worker) and shared, read-only, by the report, recording, replay and
    bag-client tests."""
    out = tmp_path_factory.mktemp('reference') / 'run'
    result = subprocess.run([os.path.join(REPO_ROOT, 'scripts', 'sil.sh'), '--duration',
                             str(REFERENCE_DURATION_S), '--out', str(out)],
                            capture_output=True, text=True, timeout=300, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stdout + result.stderr
    return out


@pytest.fixture
def ros_context(domain_id):
    """An own rclpy Context on the test's domain, shut down in ``finally``."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)
