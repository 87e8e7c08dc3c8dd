"""Any controller under test: a node that knows only docs/interface.md flies in the bench.

The controllers here import nothing of the bench: ``tests/clients/contract_controller.py``
(rclpy, ROS default QoS, deliberate faults on request) and the example package
``examples/rlv_example_controller``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
import yaml
from helpers import REPO_ROOT

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')
CLIENT = os.path.join(REPO_ROOT, 'tests', 'clients', 'contract_controller.py')
EXAMPLE = f'{os.path.join(REPO_ROOT, "scripts", "run_node.sh")} rlv_example_controller ' \
          f'pd_controller'


def client(fault: str = 'none', *extra: str) -> str:
    return f'{sys.executable} {CLIENT} --fault {fault} ' + ' '.join(extra)


# A broken controller is found lost sooner than the default 10 s.
IMPATIENT = {'peer_timeout_s': 2.0, 'startup_timeout_s': 15.0}


def fly(tmp_path, command: str, *args: str, name: str = 'run', **scenario):
    """scripts/sil.sh with ``command`` in the seat, on a short scenario of its own."""
    document = {'name': 'seat', 'duration_s': 1.0, 'plant': {}}
    document.update(scenario)
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump(document))
    out = tmp_path / name
    result = subprocess.run([SIL, '--scenario', str(path), '--out', str(out), '--no-report',
                             '--controller-command', command, *args],
                            capture_output=True, text=True, timeout=240,
                            stdin=subprocess.DEVNULL)
    return result, out


def failed_line(result) -> str:
    lines = [line for line in result.stderr.splitlines() if line.startswith('sil: FAILED:')]
    assert len(lines) == 1, result.stdout + result.stderr
    return lines[0]


def counters(out) -> dict:
    return json.loads((out / 'summary.json').read_text())['plant_counters']


def test_a_contract_only_controller_flies_and_every_torque_is_recorded_bit_equal(tmp_path):
    from rlv_recording.bag_reader import iter_raw_messages

    from rlv_common import cdr
    log = tmp_path / 'torques.txt'
    result, out = fly(tmp_path, client('none', '--log', str(log)), duration_s=2.0)
    assert result.returncode == 0, result.stdout + result.stderr
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['controller'] == {'external': True, 'command': client('none', '--log',
                                                                         str(log))}
    assert summary['interface_version'] == '1.1' and summary['result'] == 'ok'
    assert summary['recorded_equals_published']
    published = [line.split() for line in log.read_text().splitlines()]
    assert len(published) == 201
    recorded = []
    for _, message in iter_raw_messages(str(out), ['/rlv/torque_command']):
        stamp, *torque = cdr.unpack_wrench_torque(message.data)
        recorded.append([str(stamp), *(float(value).hex() for value in torque)])
        assert message.log_time == stamp, 'recorded at its stamp (the bag is on sim time)'
    assert recorded == published
    status = json.loads((out / 'status' / 'controller.json').read_text())
    assert status['external'] and status['exit_code'] == 0 and status['cpu_user_s'] > 0
    info = yaml.safe_load((out / 'bag' / 'metadata.yaml').read_text())
    assert info['rosbag2_bagfile_information']['custom_data']['rlv.interface_version'] == '1.1'


@pytest.mark.parametrize('fault, code, expected', [
    ('future_stamp', 1, "no torque command from the controller for step 0 (t=0.000 s) within "
                        "2.0 s; it sent 0 torque(s) with a stale or repeated stamp and 1 with "
                        "a future stamp"),
    ('stale_stamp', 1, 'no torque command from the controller for step 1 (t=0.010 s) within '
                       '2.0 s; it sent 1 torque(s) with a stale or repeated stamp'),
    ('silent', 1, 'no torque command from the controller for step 0 (t=0.000 s) within 2.0 s'),
    ('crash', 1, 'controller node died (exit code 3: last log line: contract_controller: '
                 'crashing on purpose after step 50)'),
    ('best_effort', 1, 'controller seat: /contract_controller publishes /rlv/torque_command '
                       'with an incompatible QoS: offered reliability best_effort'),
])
def test_a_controller_that_breaks_the_contract_ends_the_run_with_one_line(tmp_path, fault,
                                                                          code, expected):
    plant = dict(IMPATIENT, startup_timeout_s=6.0) if fault == 'best_effort' else IMPATIENT
    result, _ = fly(tmp_path, client(fault), plant=plant)
    assert result.returncode == code, result.stdout + result.stderr
    assert expected in failed_line(result)
    assert 'Traceback' not in result.stdout + result.stderr


@pytest.mark.parametrize('fault, counter, count', [
    ('nonfinite', 'rejected_nonfinite', 1),
    ('wrong_frame', 'rejected_wrong_frame', 101),
    ('twice', 'stale_or_duplicate', 100),     # the last step's second one comes after the end
])
def test_a_torque_the_plant_refuses_is_counted_and_the_run_goes_on(tmp_path, fault, counter,
                                                                   count):
    result, out = fly(tmp_path, client(fault))
    assert result.returncode == 0, result.stdout + result.stderr
    assert int(counters(out)[counter]) == count
    assert f'{counter}={count}' in result.stdout        # named in the summary's counters line


@pytest.mark.timing
def test_a_slow_controller_in_realtime_misses_deadlines_and_the_torque_is_held(tmp_path):
    result, out = fly(tmp_path, client('slow'), mode='realtime', duration_s=2.0)
    assert result.returncode == 0, result.stdout + result.stderr
    values = counters(out)
    assert int(values['deadline_misses']) >= 10 and int(values['steps']) == 201
    assert 'deadline_misses=' in result.stdout


def test_the_seat_excludes_our_own_controller_and_the_composed_graph(tmp_path):
    for extra in (['--controller', 'bosmc'], ['--composed']):
        result = subprocess.run([SIL, '--controller-command', client(), *extra, '--out',
                                 str(tmp_path / 'x')], capture_output=True, text=True,
                                timeout=120, stdin=subprocess.DEVNULL)
        assert result.returncode == 2
        assert result.stderr.strip().splitlines() == [
            f'sil: error: --controller-command runs an external controller: it does not take '
            f'{extra[0]}']
    result = subprocess.run([SIL, '--controller-command', 'no-such-program --x', '--out',
                             str(tmp_path / 'y')], capture_output=True, text=True, timeout=120,
                            stdin=subprocess.DEVNULL)
    assert result.returncode == 2
    assert "controller_command: 'no-such-program' is not an executable" in result.stderr


def test_the_example_package_flies_and_the_replay_drives_it_open_loop(tmp_path, domain_id):
    result, out = fly(tmp_path, EXAMPLE, duration_s=2.0)
    assert result.returncode == 0, result.stdout + result.stderr
    assert json.loads((out / 'summary.json').read_text())['controller']['command'] == EXAMPLE
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    controller = subprocess.Popen(EXAMPLE.split() + ['--ros-args', '-p', 'use_sim_time:=true'],
                                  env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                  text=True)
    try:
        replay = subprocess.run([os.path.join(REPO_ROOT, 'scripts', 'replay.sh'), str(out),
                                 '--drive-controller', '--timeout', '30'],
                                capture_output=True, text=True, timeout=120, env=env)
    finally:
        controller.terminate()
        controller.communicate(timeout=30)
    assert replay.returncode == 0, replay.stdout + replay.stderr
    assert 'identical: True' in replay.stdout


def test_the_example_package_flies_in_a_campaign(tmp_path):
    spec = tmp_path / 'external.yaml'
    spec.write_text(yaml.safe_dump({
        'name': 'external', 'base': 'case2', 'runs': 4, 'seed': 3, 'duration_s': 2.0,
        'controller_command': EXAMPLE,
        'dispersions': {'plant.inertia_error_scale': {'uniform': [0.0, 0.3]}},
        'criteria': {'max_error_after_deg': {'after_s': 1.0, 'limit': 30.0}}}))
    out = tmp_path / 'campaign'
    result = subprocess.run([sys.executable, '-m', 'rlv_experiments.campaign', str(spec),
                             '--out', str(out), '--workers', '2'], capture_output=True,
                            text=True, timeout=600, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stdout + result.stderr
    rows = [json.loads(path.read_text()) for path in sorted((out / 'rows').glob('*.json'))]
    assert len(rows) == 4 and all(row['status'] == 'ok' and row['passed'] for row in rows), rows
