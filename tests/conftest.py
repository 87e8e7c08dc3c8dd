"""Shared fixtures: every ROS test gets its own domain id; discovery stays local."""

from __future__ import annotations

import fcntl
import glob
import hashlib
import os
import shutil
import subprocess

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

from rlv_common.domain import acquire_domain_id  # noqa: E402

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLIENTS = os.path.join(REPO_ROOT, 'tests', 'clients')


def pytest_addoption(parser):
    parser.addoption('--run-slow', action='store_true',
                     help='also run the tests marked slow (long closed-loop runs)')


def pytest_configure(config):
    config.addinivalue_line('markers', 'slow: long run, skipped unless --run-slow')
    config.addinivalue_line('markers', 'unit: no ROS graph and no rclpy, seconds in all '
                                       '(scripts/test.sh -m unit)')
    config.addinivalue_line('markers', 'timing: depends on wall-clock time (realtime pacing, '
                                       'deadlines, signals, CPU burners, a port chosen '
                                       'before it is bound): under pytest-xdist these run '
                                       'one after the other on one worker')


@pytest.hookimpl(tryfirst=True)     # before xdist's own hook reads the groups
def pytest_collection_modifyitems(config, items):
    for item in items:
        if 'timing' in item.keywords:
            item.add_marker(pytest.mark.xdist_group('timing'))
    if config.getoption('--run-slow'):
        return
    skip = pytest.mark.skip(reason='slow: run with --run-slow')
    for item in items:
        if 'slow' in item.keywords:
            item.add_marker(skip)


# The recorded reference run every reading test shares: Case 2, long enough for the
# steady-state measures (t >= 4 s).
REFERENCE_DURATION_S = 6.0
REFERENCE_STEPS = int(REFERENCE_DURATION_S * 100) + 1


@pytest.fixture(scope='session')
def reference_run(tmp_path_factory):
    """One Case 2 run through ``scripts/sil.sh`` (with its report), flown once per session
    and shared, read-only, by the report, recording, replay and bag-client tests."""
    import subprocess
    out = tmp_path_factory.mktemp('reference') / 'run'
    result = subprocess.run([os.path.join(REPO_ROOT, 'scripts', 'sil.sh'), '--duration',
                             str(REFERENCE_DURATION_S), '--out', str(out)],
                            capture_output=True, text=True, timeout=300, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stdout + result.stderr
    return out


@pytest.fixture
def domain_id():
    """A ROS_DOMAIN_ID locked for this test only."""
    domain, lock = acquire_domain_id('auto')
    try:
        yield domain
    finally:
        lock.close()


def wait_for_sim_time(status_dir, sim_time_s: float, timeout_s: float = 60.0) -> None:
    """Wait until the plant's status file (rlv_common.status_file) shows ``sim_time_s``."""
    import time

    from rlv_common import status_file
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        status = status_file.read(str(status_dir), 'plant') or {}
        if status.get('sim_time_s', -1.0) >= sim_time_s:
            return
        time.sleep(0.05)
    raise AssertionError(f'the plant never reached t = {sim_time_s} s')


def every_step_has_a_torque_or_a_miss(counters: dict) -> bool:
    """Realtime invariant: each step applied a torque that came in time, counted a miss,
    or was flown by the peer-loss policy."""
    accepted = (int(counters['torque_commands_received']) - int(counters['stale_or_duplicate'])
                - int(counters['future_stamp']))
    return accepted + int(counters['deadline_misses']) + int(
        counters['steps_without_controller']) == int(counters['steps'])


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


def foxglove_dir() -> str:
    """A directory with the scripts of tests/clients and the node_modules of its
    package.json (Foxglove's own TypeScript clients), installed once per package.json into a
    cache outside git; skips without node and npm."""
    if shutil.which('node') is None or shutil.which('npm') is None:
        pytest.skip('node and npm are needed for the Foxglove decode test (CI has them)')
    with open(os.path.join(CLIENTS, 'package.json'), 'rb') as handle:
        digest = hashlib.sha256(handle.read()).hexdigest()[:16]
    cache = os.environ.get('RLV_NPM_CACHE_DIR') or os.path.join(
        os.path.expanduser('~'), '.cache', 'rlv_sil')
    target = os.path.join(cache, f'foxglove-{digest}')
    os.makedirs(cache, exist_ok=True)
    with open(os.path.join(cache, f'foxglove-{digest}.lock'), 'w') as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not os.path.isdir(os.path.join(target, 'node_modules')):
            os.makedirs(target, exist_ok=True)
            shutil.copy(os.path.join(CLIENTS, 'package.json'), target)
            result = subprocess.run(['npm', 'install', '--no-audit', '--no-fund',
                                     '--ignore-scripts'], cwd=target, capture_output=True,
                                    text=True, timeout=600)
            if result.returncode != 0:
                shutil.rmtree(os.path.join(target, 'node_modules'), ignore_errors=True)
                pytest.fail(f'npm install failed: {result.stderr.strip()[-500:]}')
        for script in glob.glob(os.path.join(CLIENTS, '*.mjs')):
            shutil.copy(script, target)
    return target
