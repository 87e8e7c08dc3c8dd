"""Lockstep determinism (also under CPU load), parallel runs, Ctrl-C, the loopback-only
environment of every node."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys

import pytest
import yaml
from helpers import REPO_ROOT, interruptible, wait_for, wait_for_sim_time

from rlv_common import ros_environment

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')


def start_sil(out, *args):
    return subprocess.Popen([SIL, '--duration', '3', '--out', str(out), '--no-report', *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            stdin=subprocess.DEVNULL, preexec_fn=interruptible)


def digest(run_dir) -> str:
    return json.loads((run_dir / 'summary.json').read_text())['state_digest_sha256']


def test_parallel_runs_do_not_interfere_and_reruns_are_identical(tmp_path):
    first, second = start_sil(tmp_path / 'a'), start_sil(tmp_path / 'b')
    outputs = [process.communicate(timeout=300) for process in (first, second)]
    for process, (stdout, stderr) in zip((first, second), outputs):
        assert process.returncode == 0, stdout + stderr
    domains = [re.search(r'ROS_DOMAIN_ID=(\d+)', stdout).group(1) for stdout, _ in outputs]
    assert domains[0] != domains[1], 'each run picked its own domain'
    for run in ('a', 'b'):
        summary = json.loads((tmp_path / run / 'summary.json').read_text())
        assert summary['metrics']['samples'] == 301, 'complete, nothing crossed over'
    assert digest(tmp_path / 'a') == digest(tmp_path / 'b')


@pytest.mark.timing
def test_lockstep_is_identical_under_cpu_load(tmp_path):
    reference = start_sil(tmp_path / 'quiet')
    stdout, stderr = reference.communicate(timeout=300)
    assert reference.returncode == 0, stdout + stderr
    burners = [subprocess.Popen([sys.executable, '-c', 'while True: pass'])
               for _ in range(os.cpu_count() or 2)]
    try:
        loaded = start_sil(tmp_path / 'loaded')
        stdout, stderr = loaded.communicate(timeout=600)
    finally:
        for burner in burners:
            burner.kill()
            burner.wait()
    assert loaded.returncode == 0, stdout + stderr
    assert digest(tmp_path / 'quiet') == digest(tmp_path / 'loaded')


@pytest.mark.timing
def test_ctrl_c_stops_the_graph_cleanly_and_keeps_the_recording(tmp_path):
    out = tmp_path / 'interrupted'
    # Long enough that it cannot end by itself before the Ctrl-C, however fast it flies.
    sil = subprocess.Popen([SIL, '--duration', '600', '--out', str(out), '--no-report'],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           stdin=subprocess.DEVNULL, preexec_fn=interruptible)
    try:
        wait_for_sim_time(out / 'status', 1.0, 60)
        # What a terminal's Ctrl-C does: SIGINT to the foreground process (sil.sh execs it).
        sil.send_signal(signal.SIGINT)
        stdout, stderr = sil.communicate(timeout=120)
    finally:
        if sil.poll() is None:
            sil.kill()
            sil.communicate()
    assert sil.returncode == 130, stdout + stderr
    assert 'interrupted by Ctrl-C' in stderr
    from mcap.reader import make_reader
    with open(out / 'bag' / 'bag_0.mcap', 'rb') as stream:
        assert make_reader(stream).get_summary() is not None, 'finalized'
    from rlv_analysis.run_data import load_series
    series, statuses = load_series(str(out))
    from rlv_common import contract
    assert contract.status_state(statuses[-1]) == contract.RUN_INTERRUPTED
    # Every step the plant flew before the signal is recorded: it had reached t = 1 s
    # (state 100 published; the signal may come before its torque), and stopped early.
    steps = {item.key: item.value for item in statuses[-1].values}['steps']
    assert 100 <= series.time_s.size == int(steps) < 60000
    info = yaml.safe_load((out / 'bag' / 'metadata.yaml').read_text())
    assert info['rosbag2_bagfile_information']['custom_data']['rlv.recording'] == 'complete'
    assert (out / 'FAILED').exists()


def node_environments(out) -> dict[str, dict]:
    """role -> environment of the node processes of the run in ``out`` (from /proc)."""
    environments = {}
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            cmdline = open(f'/proc/{entry}/cmdline', 'rb').read().decode(errors='replace')
            if str(out) not in cmdline:
                continue
            environ = open(f'/proc/{entry}/environ', 'rb').read().decode(errors='replace')
        except OSError:
            continue
        for role in ('plant', 'guidance', 'controller', 'recorder'):
            if f'params/{role}.yaml' in cmdline:
                environments[role] = dict(item.split('=', 1) for item in
                                          environ.split('\0') if '=' in item)
    return environments


def test_every_node_process_keeps_discovery_local(tmp_path):
    out = tmp_path / 'env'
    sil = start_sil(out, '--duration', '30')
    try:
        environments = wait_for(lambda: len(found := node_environments(out)) == 4 and found,
                                60, 'the four node processes')
    finally:
        sil.send_signal(signal.SIGINT)
        sil.communicate(timeout=120)
    assert set(environments) == {'plant', 'guidance', 'controller', 'recorder'}
    domains = {env['ROS_DOMAIN_ID'] for env in environments.values()}
    assert len(domains) == 1
    wire = ros_environment.ros_environment({})      # the bench's loopback-only profile
    assert wire[ros_environment.RANGE_VARIABLE] == 'SYSTEM_DEFAULT'
    for env in environments.values():
        assert {name: env.get(name) for name in wire} == wire


WRAPPERS = ['sil.sh', 'test.sh', 'run_node.sh', 'replay.sh', 'report.sh', 'compare.sh',
            'reproduce.sh', 'bench.sh', 'law_study.sh']


@pytest.mark.parametrize('script', WRAPPERS)
def test_a_failed_bootstrap_stops_every_wrapper_with_its_error(tmp_path, script):
    """A broken build (here: a bootstrap that fails) never runs a stale install."""
    import shutil
    scripts = tmp_path / 'scripts'
    scripts.mkdir()
    for name in (script, 'preamble.sh'):
        shutil.copy(os.path.join(REPO_ROOT, 'scripts', name), scripts / name)
    (scripts / 'bootstrap.sh').write_text(
        '#!/usr/bin/env bash\necho "bootstrap: colcon build failed; see the log" >&2\nexit 3\n')
    (scripts / 'bootstrap.sh').chmod(0o755)
    (scripts / 'env.sh').write_text('echo "env.sh must not be reached" >&2\n')
    result = subprocess.run(['bash', str(scripts / script), 'rlv_sil', 'sil'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 3
    assert 'colcon build failed' in result.stderr
    assert 'must not be reached' not in result.stderr


def alive(pids) -> list[int]:
    """Those of ``pids`` whose process still runs (not a zombie)."""
    running = []
    for pid in pids:
        try:
            if open(f'/proc/{pid}/stat').read().rsplit(')', 1)[1].split()[0] != 'Z':
                running.append(pid)
        except OSError:
            continue
    return running


def test_a_killed_runner_takes_its_nodes_along(tmp_path):
    """No orphan node may stay on the run's ROS domain (it would cross-talk later)."""
    out = tmp_path / 'orphans'
    # Long enough that it cannot end by itself before the Ctrl-C, however fast it flies.
    sil = subprocess.Popen([SIL, '--duration', '600', '--out', str(out), '--no-report'],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           stdin=subprocess.DEVNULL)
    children = []
    try:
        wait_for_sim_time(out / 'status', 1.0, 60)
        for entry in os.listdir('/proc'):
            if entry.isdigit():
                try:
                    stat = open(f'/proc/{entry}/stat').read()
                except OSError:
                    continue
                if int(stat.rsplit(')', 1)[1].split()[1]) == sil.pid:
                    children.append(int(entry))
        assert len(children) == 4, children
        sil.kill()                      # SIGKILL: the runner cannot clean up
        sil.wait(timeout=10)
        wait_for(lambda: not alive(children), 20,
                 f'the orphaned nodes {alive(children)} to end')
    finally:
        for pid in children:        # only our own nodes: their command line names our run
            try:
                if str(out) in open(f'/proc/{pid}/cmdline', 'rb').read().decode(errors='replace'):
                    os.kill(pid, signal.SIGKILL)
            except (OSError, ProcessLookupError):
                pass
