"""The README's "One node alone" section, run as written: separate processes through
``scripts/run_node.sh`` (the lookup of ``ros2 run``), each node with its defaults."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import time

import yaml
from helpers import REPO_ROOT, still_running, wait_for

RUN_NODE = os.path.join(REPO_ROOT, 'scripts', 'run_node.sh')


def readme_commands() -> dict[str, list[str]]:
    """The ``ros2 run`` lines of the README's section, keyed by package."""
    with open(os.path.join(REPO_ROOT, 'README.md'), encoding='utf-8') as handle:
        text = handle.read()
    section = text.split('### One node alone', 1)[1].split('\n## ', 1)[0]
    block = re.search(r'```bash\n(.*?)```', section, re.S).group(1)
    commands = {}
    for line in block.splitlines():
        words = shlex.split(line)
        assert words[:2] == ['ros2', 'run'], line
        commands[words[2]] = [RUN_NODE] + words[2:]
    assert set(commands) == {'rlv_recording', 'rlv_plant', 'rlv_controller', 'rlv_guidance'}
    return commands


def start(command, cwd, domain_id, status_dir):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               RLV_STATUS_DIR=str(status_dir))
    return subprocess.Popen(command, cwd=cwd, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, stdin=subprocess.DEVNULL)


def run_all(processes: dict, timeout_s: float = 180.0) -> dict[str, tuple[int, str]]:
    results = {}
    deadline = time.monotonic() + timeout_s
    try:
        for name, process in processes.items():
            output, _ = process.communicate(timeout=max(1.0, deadline - time.monotonic()))
            results[name] = (process.returncode, output)
    finally:
        for process in processes.values():
            if process.poll() is None:
                process.kill()
                process.communicate()
    return results


def wait_until_up(status_dir, role: str, process, timeout_s: float = 60.0) -> None:
    """Wait until ``role``'s node is constructed (its status file names its pid), as
    launch_testing waits on a process's event rather than on time."""
    from rlv_common import status_file
    wait_for(lambda: still_running(process, role) or 'pid' in (
        status_file.read(str(status_dir), role) or {}), timeout_s, f'{role} to be up')


def plant_status(status_dir) -> dict:
    from rlv_common import status_file
    return status_file.read(str(status_dir), 'plant')


def test_three_nodes_with_their_defaults_run_in_any_order(tmp_path, domain_id):
    commands = readme_commands()
    processes = {}
    roles = {'rlv_guidance': 'guidance', 'rlv_plant': 'plant', 'rlv_controller': 'controller'}
    for package, role in roles.items():   # not the README's order, each one up first
        processes[package] = start(commands[package], REPO_ROOT, domain_id, tmp_path)
        wait_until_up(tmp_path, role, processes[package])
    results = run_all(processes)
    for package, (code, output) in results.items():
        assert code == 0, f'{package}: {output[-2000:]}'
    status = plant_status(tmp_path)
    assert status['state'] == 'finished' and status['steps'] == 2001
    assert status['recorder_in_window'] == 0


def test_a_recorder_started_first_records_the_whole_run(tmp_path, domain_id):
    from rlv_recording.bag_reader import iter_raw_messages
    from rlv_recording.run_layout import find_mcap
    commands = readme_commands()
    work = tmp_path / 'work'
    work.mkdir()
    processes = {'rlv_recording': start(commands['rlv_recording'], work, domain_id, tmp_path)}
    # Started first, as one starts `ros2 bag record` first; the plant then waits for a
    # recorder it sees in the graph (its discovery settle covers the announcement period).
    wait_until_up(tmp_path, 'recorder', processes['rlv_recording'])
    assert any(work.iterdir()), 'the bag directory exists once the recorder is up'
    for package in ('rlv_controller', 'rlv_plant', 'rlv_guidance'):
        processes[package] = start(commands[package], REPO_ROOT, domain_id, tmp_path)
    results = run_all(processes)
    for package, (code, output) in results.items():
        assert code == 0, f'{package}: {output[-2000:]}'
    status = plant_status(tmp_path)
    assert status['recorder_in_window'] == 1
    [bag] = os.listdir(work)
    assert re.fullmatch(r'rlv_\d{8}T\d{6}Z', bag)
    assert sorted(os.listdir(work / bag)) == ['metadata.yaml', f'{bag}_0.mcap']
    info = yaml.safe_load((work / bag / 'metadata.yaml')
                          .read_text())['rosbag2_bagfile_information']
    assert info['custom_data'] == {'rlv.joined': 'before_start', 'rlv.recording': 'complete',
                                   'rlv.first_clock_ns': '0', 'rlv.interface_version': '1.1'}
    counts = {}
    for topic, _ in iter_raw_messages(find_mcap(str(work / bag))):
        counts[topic] = counts.get(topic, 0) + 1
    published = {key.split(':', 1)[1]: value for key, value in status.items()
                 if key.startswith('published:')}
    assert published['/clock'] == 2001
    for topic, count in published.items():     # the truth topics: 0 without sensors
        assert counts.get(topic, 0) == count, topic
    assert counts['/rlv/torque_command'] == counts['/rlv/guidance/command'] == 2001


def test_a_startup_timeout_names_only_the_peer_that_did_not_appear(tmp_path, domain_id):
    commands = readme_commands()
    plant = commands['rlv_plant'] + ['--ros-args', '-p',
                                     'lockstep_peers:=[guidance, controller, recorder]',
                                     '-p', 'startup_timeout_s:=4.0']
    processes = {'rlv_plant': start(plant, REPO_ROOT, domain_id, tmp_path)}
    for package in ('rlv_controller', 'rlv_guidance'):
        processes[package] = start(commands[package], REPO_ROOT, domain_id, tmp_path)
    results = run_all(processes, timeout_s=120.0)
    assert results['rlv_plant'][0] == 1
    message = plant_status(tmp_path)['message']
    assert 'peers that did not appear: recorder; appeared but not ready: none' in message


def test_a_contract_only_controller_takes_the_seat_node_by_node(tmp_path, domain_id):
    """The README's start with the example controller (docs/interface.md) in place of ours:
    the plant seats it from the graph; it runs until it is stopped, as any node would."""
    commands = readme_commands()
    short = ['-p', 'duration_s:=2.0']
    processes = {
        'rlv_plant': start(commands['rlv_plant'] + ['--ros-args', *short], REPO_ROOT,
                           domain_id, tmp_path),
        'rlv_guidance': start(commands['rlv_guidance'] + short, REPO_ROOT, domain_id,
                              tmp_path)}
    example = start([RUN_NODE, 'rlv_example_controller', 'pd_controller', '--ros-args', '-p',
                     'use_sim_time:=true'], REPO_ROOT, domain_id, tmp_path)
    try:
        results = run_all(processes)
    finally:
        example.terminate()
        example.communicate(timeout=30)
    for package, (code, output) in results.items():
        assert code == 0, f'{package}: {output[-2000:]}'
    status = plant_status(tmp_path)
    assert status['state'] == 'finished' and status['steps'] == 201
    assert status['torque_commands_received'] == 201
