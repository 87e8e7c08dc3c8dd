"""Fault injection: dead nodes, bad messages, bad inputs; the bench keeps its head.

Processes are ended only by their PID, and only the ones these tests started
(the nodes are children of the scripts/sil.sh process the test started).
"""

from __future__ import annotations

import os
import signal
import subprocess
import time

import numpy as np
import pytest
import yaml
from helpers import REPO_ROOT, every_step_has_a_torque_or_a_miss, wait_for, wait_for_sim_time

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')


def write_scenario(tmp_path, name='faulty', scenario=None, **plant):
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump({'name': name, 'duration_s': 20.0, **(scenario or {}),
                                    'plant': plant}))
    return str(path)


def child_pid(parent_pid: int, needle: str) -> int | None:
    """PID of a descendant of ``parent_pid`` whose command line contains ``needle``."""
    children = {}
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            with open(f'/proc/{entry}/stat') as handle:
                ppid = int(handle.read().rsplit(')', 1)[1].split()[1])
            with open(f'/proc/{entry}/cmdline', 'rb') as handle:
                cmdline = handle.read().replace(b'\0', b' ').decode(errors='replace')
        except OSError:
            continue
        children[int(entry)] = (ppid, cmdline)
    family = {parent_pid}
    changed = True
    while changed:
        changed = False
        for pid, (ppid, _) in children.items():
            if ppid in family and pid not in family:
                family.add(pid)
                changed = True
    for pid in sorted(family - {parent_pid}):
        if needle in children[pid][1]:
            return pid
    return None


def start_sil(*args):
    return subprocess.Popen([SIL, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, stdin=subprocess.DEVNULL)


def wait_for_stepping(out_dir, timeout_s=60.0, sim_time_s=2.0):
    """Wait until the plant's status file shows the run beyond ``sim_time_s``."""
    wait_for_sim_time(out_dir / 'status', sim_time_s, timeout_s)


def kill_node_mid_run(tmp_path, node_executable, scenario=None, kill_at_s=2.0, sil_args=(),
                      **plant):
    out = tmp_path / 'run'
    scenario = write_scenario(tmp_path, scenario=scenario, **plant)
    sil = start_sil('--scenario', scenario, '--out', str(out), '--no-report', *sil_args)
    try:
        wait_for_stepping(out, sim_time_s=kill_at_s)
        pid = child_pid(sil.pid, node_executable)
        assert pid is not None, f'{node_executable} process not found'
        os.kill(pid, signal.SIGKILL)
        stdout, stderr = sil.communicate(timeout=120)
    finally:
        if sil.poll() is None:
            sil.kill()
            sil.communicate()
    return sil.returncode, stdout, stderr, out


def final_status(run_dir, recover=False):
    from rlv_analysis.run_data import read_topics
    from rlv_common import contract
    statuses = read_topics(str(run_dir), [contract.PLANT_STATUS],
                           recover)[contract.PLANT_STATUS.name]
    final = statuses[-1]
    return final, {item.key: item.value for item in final.values}


# The runner's notice, not the plant's own timeout, must act: the timeout is far away.
NOTICE_ONLY = {'peer_timeout_s': 60.0}
# Realtime at a fifth of real time: 50 ms of wall time per step, so the runner's notice
# (a pidfd wake-up, then the plant's next tick or 50 ms watchdog) lands within a few
# steps even on a loaded machine; the target is 10 steps (0.1 s simulated at 100 Hz).
REALTIME = {'mode': 'realtime', 'realtime_factor': 0.2, 'duration_s': 1.5}
MAX_STEPS_BEFORE_LOSS_ACTED = 10
# Lockstep: 2 s flown by the policy after the kill at 2 s. The vehicle is uncontrolled then,
# and over the 18 s of the full reference run it pitches out of the aerodynamic data (a
# validity stop, not the policy's end of the run this test is about).
LOCKSTEP = {'duration_s': 4.0}


def recorded_applied_torques(run_dir):
    """Every step's applied torque (N m, by stamp), also the steps no controller answered."""
    from rlv_analysis.run_data import read_stamped
    from rlv_common import contract
    stamped, _ = read_stamped(str(run_dir), [contract.APPLIED_TORQUE])
    by_stamp = stamped[contract.APPLIED_TORQUE.name]
    return np.array([by_stamp[stamp] for stamp in sorted(by_stamp)])


def status_messages(run_dir):
    from rlv_analysis.run_data import read_topics
    from rlv_common import contract
    return [m.message for m in
            read_topics(str(run_dir), [contract.PLANT_STATUS])[contract.PLANT_STATUS.name]]


@pytest.mark.timing
@pytest.mark.parametrize('mode', ['lockstep', 'realtime'])
@pytest.mark.parametrize('policy', ['abort', 'hold', 'zero_torque'])
def test_a_killed_controller_is_acted_on_from_the_runners_notice(tmp_path, mode, policy):
    realtime = mode == 'realtime'
    code, stdout, stderr, out = kill_node_mid_run(
        tmp_path, 'controller_node', scenario=REALTIME if realtime else LOCKSTEP,
        kill_at_s=0.3 if realtime else 2.0, peer_loss_policy=policy, progress_period_s=0.1,
        **NOTICE_ONLY)
    assert code == 1, 'a dead node is always a failed run'
    assert 'controller node died (killed by SIGKILL' in stderr
    notice = 'controller process ended (killed by SIGKILL), seen by the runner'
    status, values = final_status(out)                  # finalized: the recorder was stopped
    flown_unanswered = int(values['steps_before_loss_acted'])
    if realtime:
        assert flown_unanswered <= MAX_STEPS_BEFORE_LOSS_ACTED
    else:
        assert flown_unanswered == 0, 'lockstep waits for the torque: nothing flies uncontrolled'
    final_step = int(values['final_step'])
    if policy == 'abort':
        assert f'plant: peer lost: {notice}' in stderr
        assert values['state'] == 'aborted' and values['lost_peer'] == 'controller'
        assert int(values['steps']) < final_step
        assert (out / 'FAILED').read_text().startswith('controller node died')
        return
    assert f'policy {policy}' in stderr
    assert f'degraded: controller lost ({notice}); policy {policy}' in status_messages(out)
    assert values['state'] == 'finished' and int(values['steps']) == final_step + 1
    flown_by_policy = int(values['steps_without_controller'])
    assert flown_by_policy > 0
    applied = recorded_applied_torques(out)
    assert len(applied) == final_step + 1
    # The policy flew the last steps: zero torque, or the torque of the last answered step
    # (held through the steps flown unanswered before the notice too).
    policy_steps = applied[-flown_by_policy:]
    if policy == 'zero_torque':
        assert np.all(policy_steps == 0.0)
    else:
        held = applied[-flown_by_policy - flown_unanswered - 1]
        assert np.all(applied[-flown_by_policy - flown_unanswered:] == held)
        assert np.any(held != 0.0)
    if realtime:
        assert every_step_has_a_torque_or_a_miss(values)


def test_killed_guidance_is_told_apart_from_the_controller(tmp_path):
    code, stdout, stderr, out = kill_node_mid_run(tmp_path, 'guidance_node', **NOTICE_ONLY)
    assert code == 1
    assert 'guidance node died' in stderr
    assert 'plant: peer lost: guidance process ended (killed by SIGKILL)' in stderr
    values = final_status(out)[1]
    assert values['lost_peer'] == 'guidance' and values['steps_before_loss_acted'] == '0'


@pytest.mark.timing
def test_killed_recorder_stops_the_plant_and_leaves_a_readable_file(tmp_path):
    # 64 KiB chunks: at most the open chunk (a fraction of the 2 s flown) is lost.
    code, stdout, stderr, out = kill_node_mid_run(
        tmp_path, 'rlv_recording/recorder',
        sil_args=('--recorder-param', 'chunk_size_bytes:=65536'),
        **NOTICE_ONLY)
    assert code == 1
    assert 'recorder node died' in stderr
    assert 'plant: peer lost: recorder process ended (killed by SIGKILL)' in stderr
    from rlv_recording.run_layout import RunDataError

    from rlv_analysis.run_data import load_series
    with pytest.raises(RunDataError, match='not finalized'):
        load_series(str(out))
    series, _ = load_series(str(out), recover=True)
    assert series.time_s.size > 100


@pytest.mark.timing
def test_peers_give_up_when_the_plant_dies(tmp_path, domain_id):
    from rlv_common.resolve import executable_path
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    peer_args = ['-p', 'plant_timeout_s:=2.0', '-p', 'graph_roles:=[plant, guidance, controller]']
    peers = {
        'guidance': subprocess.Popen([executable_path('rlv_guidance', 'guidance_node'),
                                      '--ros-args', *peer_args], env=env,
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True),
        'controller': subprocess.Popen([executable_path('rlv_controller', 'controller_node'),
                                        '--ros-args', *peer_args], env=env,
                                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                       text=True),
    }
    plant = subprocess.Popen([executable_path('rlv_plant', 'plant_node'), '--ros-args', '-p',
                              'lockstep_peers:=[guidance, controller]', '-p', 'duration_s:=60.0'],
                             env=dict(env, RLV_STATUS_DIR=str(tmp_path / 'status')),
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_for_sim_time(tmp_path / 'status', 2.0)
        plant.kill()
        plant.wait(timeout=10)
        for role, process in peers.items():
            output, _ = process.communicate(timeout=30)
            assert process.returncode == 1, output
            assert 'plant silent for 2.0 s; giving up' in output
    finally:
        for process in [plant, *peers.values()]:
            if process.poll() is None:
                process.kill()
                process.communicate()


class BadController:
    """Publishes torques with faults on chosen steps instead of a controller."""

    def __init__(self, node, faults):
        from rlv_common import contract
        from rlv_common.ros_qos import profile
        self.contract = contract
        self.faults = faults
        self.publisher = node.create_publisher(contract.TORQUE_COMMAND.msg_type,
                                               contract.TORQUE_COMMAND.name,
                                               profile(contract.TORQUE_COMMAND.qos))
        node.create_subscription(contract.ATTITUDE.msg_type, contract.ATTITUDE.name,
                                 self.on_attitude, profile(contract.ATTITUDE.qos))

    def on_attitude(self, msg):
        from rlv_common.messages import torque_stamped
        stamp = self.contract.ns_from_stamp(msg.header.stamp)
        step = stamp // 10_000_000
        fault = self.faults.get(step)
        if fault == 'nan':
            self.publisher.publish(torque_stamped(stamp, (float('nan'), 0.0, 0.0)))
        elif fault == 'absurd':
            self.publisher.publish(torque_stamped(stamp, (1e12, 0.0, 0.0)))
        elif fault == 'future':
            self.publisher.publish(torque_stamped(stamp + 10_000_000, (0.0, 0.0, 0.0)))
            self.publisher.publish(torque_stamped(stamp, (1e4, 0.0, 0.0)))
        elif fault == 'duplicate':
            self.publisher.publish(torque_stamped(stamp, (1e4, 0.0, 0.0)))
            self.publisher.publish(torque_stamped(stamp, (9e5, 0.0, 0.0)))
        elif fault == 'stale':
            self.publisher.publish(torque_stamped(stamp - 10_000_000, (0.0, 0.0, 0.0)))
            self.publisher.publish(torque_stamped(stamp, (1e4, 0.0, 0.0)))
        else:
            self.publisher.publish(torque_stamped(stamp, (1e4, 0.0, 0.0)))


def test_bad_torque_messages_are_rejected_counted_and_never_integrated(ros_context):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from rlv_plant.plant_node import PlantNode
    from rlv_sil.composed import ProbeNode, overrides
    context = ros_context
    nodes = []
    try:
        plant = PlantNode(context=context, parameter_overrides=overrides(
            {'duration_s': 0.5, 'lockstep_peers': ['controller'], 'torque_limit_mode': 'none'}))
        probe = ProbeNode(context=context)
        helper = rclpy.create_node('bad_controller', context=context)
        from std_msgs.msg import String

        from rlv_common import contract
        from rlv_common.ros_qos import profile
        BadController(helper, {5: 'nan', 6: 'absurd', 7: 'future', 8: 'duplicate', 9: 'stale'})
        ready = helper.create_publisher(String, contract.LOCKSTEP_READY.name,
                                        profile(contract.LOCKSTEP_READY.qos))
        nodes = [plant, probe, helper]
        executor = SingleThreadedExecutor(context=context)
        for node in nodes:
            executor.add_node(node)
        ready.publish(String(data='controller'))
        deadline = time.monotonic() + 60
        while not plant.finished and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        for _ in range(20):
            executor.spin_once(timeout_sec=0.01)
        assert plant.exit_code == 0, plant.end_reason
        counters = plant.counters
        assert counters['rejected_nonfinite'] == 1 and counters['rejected_absurd'] == 1
        assert counters['future_stamp'] == 1
        assert counters['stale_or_duplicate'] == 2       # the duplicate and the stale one
        applied = probe.data.applied_torque
        step_ns = 10_000_000
        # NaN and absurd: the last valid torque is held; the duplicate's second value ignored.
        np.testing.assert_array_equal(applied[5 * step_ns], [1e4, 0.0, 0.0])
        np.testing.assert_array_equal(applied[6 * step_ns], [1e4, 0.0, 0.0])
        np.testing.assert_array_equal(applied[8 * step_ns], [1e4, 0.0, 0.0])
        assert all(np.all(np.isfinite(v)) for v in probe.data.attitude.values())
        assert len(probe.data.attitude) == 51
    finally:
        for node in nodes:
            node.destroy_node()


@pytest.mark.parametrize('plant,message', [
    ({'vehicle_mass_kg': -1.0},
     "parameter 'vehicle_mass_kg': value -1.0 is below the minimum 1.0"),
    ({'torque_limit_mode': 'soft'}, "parameter 'torque_limit_mode': 'soft' is not one of"),
    ({'initial_attitude_deg': [1.0, 2.0]}, "parameter 'initial_attitude_deg': expected 3 values"),
    ({'integration_substeps': 2.5}, "parameter 'integration_substeps': expected an integer"),
    ({'no_such_parameter': 1.0}, 'unknown parameter(s): no_such_parameter'),
])
def test_bad_plant_parameters_fail_in_one_line(tmp_path, plant, message):
    """The run is resolved (and validated) once, before any node starts: a bad value is a
    usage error naming it, and nothing is flown."""
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump({'name': 'bad', 'duration_s': 1.0, 'plant': plant}))
    out = tmp_path / 'run'
    result = subprocess.run([SIL, '--scenario', str(path), '--out', str(out)],
                            capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [f'sil: error: plant: {message}'] or (
        len(result.stderr.strip().splitlines()) == 1 and message in result.stderr), result.stderr
    assert 'Traceback' not in result.stderr + result.stdout
    assert not out.exists(), 'nothing started, nothing left behind'


@pytest.mark.parametrize('content,message', [
    ('duration_s: [1, 2]\n', "parameter 'duration_s': expected a number, got [1, 2]"),
    ('mode: turbo\n', "parameter 'mode': 'turbo' is not one of lockstep, realtime"),
    ('colour: red\n', "unknown scenario key(s) ['colour']"),
    ('plant: 3\n', "parameter 'plant': expected a mapping of parameters, got 3"),
    (': : :\n', 'not valid YAML'),
])
def test_bad_scenario_files_fail_in_one_line(tmp_path, content, message):
    path = tmp_path / 'bad.yaml'
    path.write_text(content)
    result = subprocess.run([SIL, '--scenario', str(path), '--out', str(tmp_path / 'run')],
                            capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)
    assert result.returncode == 2
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / 'run').exists(), 'nothing started, nothing left behind'


def process_ended(pid: int) -> bool:
    """The process is gone or a zombie (its parent, the runner, has not reaped it yet)."""
    try:
        with open(f'/proc/{pid}/stat', encoding='ascii') as handle:
            return handle.read().rsplit(')', 1)[1].split()[0] in ('Z', 'X')
    except FileNotFoundError:
        return True


def node_reached_sim_time(pids: dict, role: str, status_dir: str, sim_time_s: float,
                          deadline: float, recorded_period_s: float | None = None) -> bool:
    """Wait until ``role``'s process is started (``pids`` filled by on_nodes) and the plant's
    status shows ``sim_time_s`` -- stepped, or with ``recorded_period_s`` (the control period)
    acknowledged as written by the recorder; False at ``deadline``."""
    from rlv_common import status_file

    def reached() -> float:
        status = status_file.read(status_dir, 'plant') or {}
        lag_s = status.get('recorder_lag_steps', 0) * (recorded_period_s or 0.0)
        return status.get('sim_time_s', -1.0) - lag_s
    try:
        wait_for(lambda: role in pids and reached() >= sim_time_s - 1e-9,
                 deadline - time.monotonic(), f't = {sim_time_s} s', poll_s=0.01)
    except AssertionError:
        return False
    return True


@pytest.mark.timing
def test_a_recorder_paused_at_the_end_still_records_the_whole_run(tmp_path):
    """The plant's final status and last samples live only in its DDS writers: the plant
    must not exit before the recorder confirmed the whole run, however slow it is."""
    import threading

    from rlv_analysis.run_data import published_and_recorded
    from rlv_common import status_file
    from rlv_sil import engines
    from rlv_sil import scenario as scenarios
    scenario = scenarios.load_scenario(write_scenario(
        tmp_path, scenario={'duration_s': 2.0}, recorder_window_steps=400,
        progress_period_s=0.1))
    status_dir = str(tmp_path / 'run' / 'status')
    pids, paused, plant_waited = {}, threading.Event(), threading.Event()

    def pause_the_recorder_over_the_end():
        deadline = time.monotonic() + 60
        if not node_reached_sim_time(pids, 'recorder', status_dir, 0.5, deadline):
            return
        os.kill(pids['recorder'], signal.SIGSTOP)
        paused.set()
        try:        # the plant flies to the end (the window is wider than the rest)
            # Until the plant, its end reported, says it holds for the recorder's confirmation.
            wait_for(lambda: 'holding_for' in (status_file.read(status_dir, 'plant') or {}),
                     deadline - time.monotonic(), 'the plant to hold for the recorder')
            if not process_ended(pids['plant']):
                plant_waited.set()
        finally:
            os.kill(pids['recorder'], signal.SIGCONT)
    pauser = threading.Thread(target=pause_the_recorder_over_the_end, daemon=True)
    pauser.start()
    outcome = engines.fly_scenario(scenario, str(tmp_path / 'run'), report=False,
                                   on_nodes=pids.update)
    pauser.join(timeout=60)
    assert paused.is_set() and plant_waited.is_set()
    assert outcome.failure is None, outcome.failure
    counts = published_and_recorded(str(tmp_path / 'run'))
    assert counts['/clock'] == (201, 201)
    assert all(published == recorded for published, recorded in counts.values())


class SlowAckPublisher:
    """A publisher whose readers acknowledge only at the next DDS heartbeat (never, here);
    ``readers`` of them leave after ``leave_after`` waits."""

    def __init__(self, topic_name, readers, leave_after=None):
        self.topic_name, self.readers, self.leave_after, self.waits = (
            topic_name, readers, leave_after, 0)

    def get_subscription_count(self):
        return self.readers

    def wait_for_all_acked(self, timeout):
        time.sleep(timeout.nanoseconds * 1e-9)
        self.waits += 1
        if self.leave_after is not None and self.waits >= self.leave_after:
            self.readers = 0
        return False


def test_the_exit_flush_ends_when_the_readers_left_or_are_served():
    """Waiting for acknowledgements at exit cost a whole second per process and run: a
    live reader acknowledges only at the writer's next heartbeat. Readers leaving (peers
    that have the final status) or served by the recorder's confirmation end it."""
    from rlv_common.peer import flush_publishers
    node = type('Node', (), {'context': type('Context', (), {'ok': lambda self: True})()})()
    node.publishers = [SlowAckPublisher('/rlv/attitude', 2, leave_after=3),
                       SlowAckPublisher('/rlv/geodetic', 1)]
    started = time.monotonic()
    flush_publishers(node, timeout_s=5.0, served=lambda p: p.topic_name == '/rlv/geodetic')
    assert time.monotonic() - started < 1.0
    assert [p.waits for p in node.publishers] == [3, 0]
    node.publishers = [SlowAckPublisher('/rlv/plant/status', 1)]    # a reader that stays
    started = time.monotonic()
    flush_publishers(node, timeout_s=0.3)
    assert 0.3 <= time.monotonic() - started < 1.0, 'bounded in all'


@pytest.mark.timing
def test_a_stuck_plant_ends_the_run_with_every_nodes_stacks(tmp_path, monkeypatch):
    """A plant process that lives but no longer runs its timers (here: SIGSTOP) must not
    hold the runner forever: its heartbeat stops, the others print their stacks, the plant
    is killed, the run is the bench's failure, and what was recorded is kept."""
    import threading

    from rlv_analysis.run_data import load_series
    from rlv_sil import engines, outcome
    from rlv_sil import scenario as scenarios
    from rlv_sil.engines import processes
    monkeypatch.setattr(processes, 'PLANT_STALL_S', 3.0)
    scenario = scenarios.load_scenario(write_scenario(
        tmp_path, scenario={'duration_s': 20.0}, progress_period_s=0.1))
    status_dir = str(tmp_path / 'run' / 'status')
    pids, stopped = {}, threading.Event()

    def stop_the_plant_after_half_a_second():
        # A sample the plant has published may still be in its DDS writer when it stops:
        # stop it once the recorder has acknowledged writing 0.5 s.
        if node_reached_sim_time(pids, 'plant', status_dir, 0.5, time.monotonic() + 60,
                                 recorded_period_s=1.0 / scenario.control_rate_hz):
            os.kill(pids['plant'], signal.SIGSTOP)
            stopped.set()
    stopper = threading.Thread(target=stop_the_plant_after_half_a_second, daemon=True)
    stopper.start()
    started = time.monotonic()
    result = engines.fly_scenario(scenario, str(tmp_path / 'run'), report=False,
                                  on_nodes=pids.update)
    stopper.join(timeout=10)
    assert stopped.is_set()
    assert result.failure.startswith('plant stalled: no heartbeat for 3 s'), result.failure
    assert result.failure_kind == outcome.FAILURE_INFRASTRUCTURE
    assert time.monotonic() - started < 40, 'the stall is acted on, not the 20 s run waited out'
    for role in ('controller', 'guidance', 'recorder'):
        log = (tmp_path / 'run' / 'logs' / f'{role}.log').read_text()
        assert 'most recent call first' in log, f'no stack dump in the {role} log'
    series, _ = load_series(str(tmp_path / 'run'))
    assert 0.5 <= series.time_s[-1] < 20.0


HANGING_TEARDOWN = """
import time
from rclpy.node import Node
from rlv_common import linux_workarounds, node_runtime

class HangsAtTeardown(Node):
    finished, exit_code = True, 0

    def __init__(self):
        super().__init__('hangs_at_teardown')

    def close(self):
        pass

    def destroy_node(self):
        while True:         # stands for Fast DDS deleting its participant: holds the GIL
            sum(range(10**6))

linux_workarounds.TEARDOWN_LIMIT_S = 1.0
node_runtime.hard_exit(node_runtime.run(HangsAtTeardown, name='plant'))
"""


@pytest.mark.timing
def test_a_teardown_that_hangs_ends_the_process_with_the_runs_code(tmp_path, domain_id):
    """Destroying a node deadlocked in Fast DDS (1 of ~40 node-by-node processes), with the
    GIL held: once the run's work is reported, the process prints its stacks and ends
    with the code of its run, whatever the teardown does."""
    import sys

    from rlv_common import status_file
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               RLV_STATUS_DIR=str(tmp_path))
    started = time.monotonic()
    result = subprocess.run([sys.executable, '-c', HANGING_TEARDOWN], env=env, timeout=60,
                            capture_output=True, text=True, stdin=subprocess.DEVNULL)
    assert time.monotonic() - started < 30, 'not the 120 s teardown'
    assert result.returncode == 0, result.stderr
    assert 'Timeout' in result.stderr and 'destroy_node' in result.stderr
    assert status_file.read(str(tmp_path), 'plant')['exit_code'] == 0
