"""What both tiers' tests share (no rclpy): the repository's paths, the reference run's
length, waiting on a condition instead of a fixed sleep, the realtime invariant, and the
Foxglove clients."""

from __future__ import annotations

import fcntl
import glob
import hashlib
import os
import shutil
import signal
import subprocess
import time

import pytest

from rlv_common import status_file

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLIENTS = os.path.join(REPO_ROOT, 'tests', 'clients')

# The recorded reference run every reading test shares (tests/graph/conftest.py): Case 2,
# long enough for the steady-state measures (t >= 4 s).
REFERENCE_DURATION_S = 6.0
REFERENCE_STEPS = int(REFERENCE_DURATION_S * 100) + 1


def wait_for(predicate, timeout_s: float, what: str, poll_s: float = 0.05):
    """``predicate()``'s first truthy value, polled every ``poll_s``; AssertionError
    naming ``what`` after ``timeout_s``. A predicate may raise AssertionError itself to
    give up at once (e.g. a process it waits on ended). What a test waits for is an event
    (a file, a status, a count), never a length of time."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() >= deadline:
            raise AssertionError(f'timed out after {timeout_s:g} s waiting for {what}')
        time.sleep(poll_s)


def plant_sim_time_s(status_dir) -> float:
    """The simulated time the plant's status file (rlv_common.status_file) shows."""
    return (status_file.read(str(status_dir), 'plant') or {}).get('sim_time_s', -1.0)


def wait_for_sim_time(status_dir, sim_time_s: float, timeout_s: float = 60.0) -> None:
    """Wait until the plant's status file shows ``sim_time_s``."""
    wait_for(lambda: plant_sim_time_s(status_dir) >= sim_time_s, timeout_s,
             f'the plant to reach t = {sim_time_s} s')


def still_running(process, what: str):
    """A predicate's guard: AssertionError at once if ``process`` ended."""
    if process.poll() is not None:
        raise AssertionError(f'{what} ended (exit {process.returncode}) while waited on')


def interruptible() -> None:
    """``preexec_fn`` of a child a test stops with SIGINT, as a terminal's Ctrl-C stops its
    foreground process: SIGINT at its default. A test runner started in the background
    (``cmd &`` without job control) ignores SIGINT, and its children would inherit that."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def every_step_has_a_torque_or_a_miss(counters: dict) -> bool:
    """Realtime invariant: each step applied a torque that came in time, counted a miss,
    or was flown by the peer-loss policy."""
    accepted = (int(counters['torque_commands_received']) - int(counters['stale_or_duplicate'])
                - int(counters['future_stamp']))
    return accepted + int(counters['deadline_misses']) + int(
        counters['steps_without_controller']) == int(counters['steps'])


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
