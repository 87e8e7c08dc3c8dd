"""The wire: a running bench binds loopback only (docs/interface.md "The wire: loopback
only", docs/reliability.md). Each command runs as a user runs it; the sockets of its whole
process tree are sampled from /proc (tests/sockets.py) while it flies, and every bound local
address must be 127.0.0.1 or ::1 (0.0.0.0 fails)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from campaign_specs import write_spec
from helpers import REPO_ROOT, interruptible
from sockets import bound_sockets, descendants, off_loopback

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')
REPLAY = os.path.join(REPO_ROOT, 'scripts', 'replay.sh')
SAMPLE_S = 0.05

# sil.sh's ways of running the graph -> the processes that hold a DDS participant.
GRAPH_MODES = {
    'graph': ([], 4),
    'composed': (['--composed'], 1),
    'one_process': (['--one-process', 'plant,guidance'], 3),
    'live': (['--live', '--live-port', '0'], 4),
}


class Sampled:
    """Every socket seen in ``command``'s process tree until it ends (or ``stop`` says so,
    then SIGINT)."""

    def __init__(self, command, timeout_s: float = 120, stop=None):
        self.seen = set()
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                   text=True, stdin=subprocess.DEVNULL, preexec_fn=interruptible)
        deadline = time.monotonic() + timeout_s
        try:
            while process.poll() is None and time.monotonic() < deadline:
                for pid in descendants(process.pid):
                    self.seen.update(bound_sockets(pid))
                if stop is not None and stop(self.seen):
                    process.send_signal(signal.SIGINT)
                    break
                time.sleep(SAMPLE_S)
            self.stdout, self.stderr = process.communicate(timeout=60)
        finally:
            if process.poll() is None:
                process.kill()
                process.communicate()
        self.returncode = process.returncode

    def holders(self, table_prefix: str) -> set[int]:
        return {entry.pid for entry in self.seen if entry.table.startswith(table_prefix)}

    def assert_loopback_only(self):
        outside = sorted(str(entry) for entry in off_loopback(list(self.seen)))
        assert not outside, f'bound off loopback: {outside}'


def test_every_way_of_flying_the_graph_binds_loopback_only(tmp_path):
    for mode, (args, participants) in GRAPH_MODES.items():
        run = Sampled([SIL, '--duration', '2', '--out', str(tmp_path / mode), '--no-report',
                       *args])
        assert run.returncode == 0, f'{mode}: {run.stderr}'
        # Not vacuous: each process of the graph was seen holding its DDS sockets.
        assert len(run.holders('udp')) >= participants, (mode, run.seen)
        if mode == 'live':
            assert run.holders('tcp'), 'the live view listened on no TCP socket'
        run.assert_loopback_only()
    replay = Sampled([REPLAY, str(tmp_path / 'graph'), '--live', '--live-port', '0'],
                     stop=lambda seen: any(entry.table.startswith('tcp') for entry in seen))
    assert replay.holders('tcp'), replay.stderr
    replay.assert_loopback_only()


def test_a_local_campaign_cluster_binds_loopback_only(tmp_path):
    spec = write_spec(tmp_path, runs=2)
    run = Sampled([sys.executable, '-m', 'rlv_experiments.campaign', spec, '--workers', '1',
                   '--out', str(tmp_path / 'campaign')], timeout_s=240)
    assert run.returncode == 0, run.stderr
    assert run.holders('tcp'), 'the Dask scheduler and worker listened on nothing'
    assert len(run.holders('udp')) >= 4, 'no graph flew on the worker'
    run.assert_loopback_only()


@pytest.fixture(autouse=True)
def _no_stray_profile(monkeypatch):
    """The bench's own default, whatever the shell that started the tests had."""
    for name in ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE'):
        monkeypatch.delenv(name, raising=False)
