"""The graph engine: one run as the node processes ``ros2 run`` would start.

Starts recorder, controller, guidance and plant as separate processes - or some or all of
them in one process (``one_process``; all four: the ``composed`` executable of
``rlv_sil.composed``, same topics, same recorded file) - waits for the plant to finish the
scenario, stops every process it started (SIGINT, then SIGTERM, then SIGKILL after grace
periods), then summarises the recording. What the nodes report comes from their status
files (``rlv_common.status_file``), never from their log text. Reached through
``rlv_sil.engines.run(settings, run_dir, engine='graph')``.
"""

from __future__ import annotations

import os
import selectors
import shutil
import signal
import subprocess
import time

from rlv_common import ros_environment, status_file
from rlv_common.domain import DomainUnavailable, acquire_domain_id
from rlv_common.linux_workarounds import die_with_parent
from rlv_common.params import ConfigurationError
from rlv_common.protocol import RUN_ABORTED, RUN_FINISHED, RUN_INTERRUPTED, STACK_DUMP_SIGNAL
from rlv_common.resolve import ExecutableNotFound, executable_path
from rlv_common.run_settings import RunSettings
from rlv_sil import external_controller
from rlv_sil.engines.options import RunOptions
from rlv_sil.engines.recorded import summarise_recording
from rlv_sil.outcome import (
    FAILURE_INFRASTRUCTURE,
    FAILURE_RUN,
    RunOutcome,
    conclude,
    describe_exit,
    plant_failure_kind,
)
from rlv_sil.scenario import GRAPH_ROLES, write_parameter_files

EXECUTABLES = {
    'recorder': ('rlv_recording', 'recorder'),
    'controller': ('rlv_controller', 'controller_node'),
    'guidance': ('rlv_guidance', 'guidance_node'),
    'plant': ('rlv_plant', 'plant_node'),
}
START_ORDER = ('recorder', 'controller', 'guidance', 'plant')
STOP_ORDER = ('plant', 'guidance', 'controller', 'recorder')   # the plant's final status first
STOP_GRACE_S = 5.0
FULL_DISK_BYTES = 64 * 1024     # less free than this: a status file may not have fit
POLL_S = 0.05
NOTICE_GRACE_S = 5.0    # policy abort: the plant's time to act on a peer-lost notice
# Once it acted (its status says the run ended) the plant still waits for the recorder to
# confirm the whole run and flushes its writers; on a loaded machine that outlasts the 5 s.
RELEASE_GRACE_S = 30.0
# The plant bumps a heartbeat every second from its own timer (status_file.Heartbeat). A
# counter that stops while the process lives means its event loop is stuck: it beats
# through all of its own waits (peer_timeout_s, startup_timeout_s); only its 1 s exit flush
# runs without a beat.
PLANT_STALL_S = 30.0
FIRST_HEARTBEAT_S = 60.0    # from the launch: imports and node construction come first
STACK_DUMP_WAIT_S = 1.0


class NodeProcess:
    """One node of the graph as a child process, its output in a log file.

    ``keep_fds``: file descriptors the child inherits (the domain lock: it stays
    held while any node of the run is alive).
    """

    def __init__(self, role: str, command: list[str], env: dict, log_path: str,
                 status_dir: str, keep_fds=(), niceness: int = 0, popen=subprocess.Popen):
        self.role = role
        self.status_dir = status_dir
        self.log_path = log_path
        with open(log_path, 'w', encoding='utf-8') as log:
            self.process = popen(command, env=env, stdout=log,
                                            stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                            start_new_session=True,
                                            preexec_fn=lambda: die_with_parent(niceness),
                                            pass_fds=tuple(keep_fds))

    def poll(self):
        return self.process.poll()

    def status(self) -> dict:
        return status_file.read(self.status_dir, self.role) or {}

    def reason(self) -> str:
        """The node's own last word on why it stopped (a full disk can swallow it)."""
        message = self.status().get('message')
        if message:
            return message
        last_line = last_log_line(self.log_path)
        if last_line:
            return f'last log line: {last_line}'
        try:
            if shutil.disk_usage(self.status_dir).free < FULL_DISK_BYTES:
                return f'no message: the disk of {self.status_dir} is full'
        except OSError:
            pass
        return 'no message'

    def stop(self) -> None:
        """SIGINT, then SIGTERM, then SIGKILL, each after a grace period."""
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if self.process.poll() is not None:
                break
            try:
                self.process.send_signal(sig)
            except ProcessLookupError:
                break
            try:
                self.process.wait(timeout=STOP_GRACE_S)
            except subprocess.TimeoutExpired:
                continue


def last_log_line(path: str, limit_bytes: int = 4096) -> str:
    """The last non-empty line of a node's log (a node that writes no status file, as an
    external controller, says why it stopped there)."""
    try:
        with open(path, 'rb') as handle:
            handle.seek(0, os.SEEK_END)
            handle.seek(max(0, handle.tell() - limit_bytes))
            lines = handle.read().decode('utf-8', 'replace').splitlines()
    except OSError:
        return ''
    return next((line.strip() for line in reversed(lines) if line.strip()), '')[:300]



class StallWatch:
    """The plant's heartbeat counter against the runner's clock: ``stalled_for(beat, now)``
    is the time the counter has not moved, once that passes its limit, else None."""

    def __init__(self, now_s: float):
        self.beat = None
        self.moved_s = now_s
        self.limit_s = FIRST_HEARTBEAT_S

    def stalled_for(self, beat, now_s: float) -> float | None:
        if beat != self.beat:
            self.beat, self.moved_s, self.limit_s = beat, now_s, PLANT_STALL_S
        silent_s = now_s - self.moved_s
        return silent_s if silent_s > self.limit_s else None


def dump_stacks(processes: dict[str, NodeProcess]) -> None:
    """Every live node process prints its threads' Python stacks to its log."""
    signal_number = getattr(signal, STACK_DUMP_SIGNAL)
    for node in {id(node): node for node in processes.values()}.values():
        if node.poll() is None:
            try:
                node.process.send_signal(signal_number)
            except ProcessLookupError:
                continue
    time.sleep(STACK_DUMP_WAIT_S)


class ExitWatch:
    """Wakes the supervisor the moment a node process ends (a pidfd per process).

    Where pidfds are unavailable ``wait`` is a plain sleep: the supervisor then
    sees a death within ``POLL_S``.
    """

    def __init__(self, processes: dict[str, NodeProcess]):
        self.selector = selectors.DefaultSelector()
        for node in processes.values():
            try:
                self.selector.register(os.pidfd_open(node.process.pid), selectors.EVENT_READ)
            except (AttributeError, OSError):
                continue

    def wait(self, timeout_s: float) -> None:
        if not self.selector.get_map():
            time.sleep(timeout_s)
            return
        for key, _ in self.selector.select(timeout_s):
            self.selector.unregister(key.fd)      # an ended process stays readable
            os.close(key.fd)

    def close(self) -> None:
        for key in list(self.selector.get_map().values()):
            os.close(key.fd)
        self.selector.close()


def supervise(processes: dict[str, NodeProcess], peer_loss_policy: str = 'abort',
              on_progress=None) -> tuple[str | None, str | None]:
    """Wait for the run to end; return (None, None) on success, else a one-line reason
    and its kind (FAILURE_RUN or FAILURE_INFRASTRUCTURE).

    A peer that dies is named, and the plant is told at once through
    ``peer_lost.json`` in the status directory (``status_file.notify_peer_lost``):
    it applies ``peer_loss_policy`` from its next timer tick. With abort the
    plant gets ``NOTICE_GRACE_S`` to record why (and, once it did, ``RELEASE_GRACE_S``
    to have it confirmed by the recorder and exit) before the graph is stopped;
    with hold / zero_torque it flies on and the run still completes.
    ``on_progress(plant_status)`` is called with the plant's status file. A plant whose
    heartbeat stops for ``PLANT_STALL_S`` while its process lives is stuck: every node
    prints its stacks to its log (``STACK_DUMP_SIGNAL``), the plant is killed, and the run
    is an infrastructure failure (the others stop as always, the recording is kept).
    """
    plant = processes['plant']
    dead: dict[str, int] = {}
    last_progress = None
    abort_deadline = None
    watch = ExitWatch(processes)
    stall = StallWatch(time.monotonic())
    try:
        while plant.poll() is None:
            for role, node in processes.items():
                if role == 'plant' or role in dead or node.poll() in (None, 0):
                    continue
                dead[role] = node.poll()
                status_file.notify_peer_lost(
                    node.status_dir, role,
                    f'{role} process ended ({describe_exit(dead[role])}), seen by the runner')
                if peer_loss_policy == 'abort' and abort_deadline is None:
                    abort_deadline = time.monotonic() + NOTICE_GRACE_S
            current = plant.status()
            if abort_deadline is not None and time.monotonic() > abort_deadline + (
                    RELEASE_GRACE_S if run_ended(current) else 0.0):
                break
            silent_s = stall.stalled_for(current.get('heartbeat'), time.monotonic())
            if silent_s is not None and plant.poll() is None:
                dump_stacks(processes)
                plant.process.kill()    # stuck: it would not act on SIGINT or SIGTERM
                plant.process.wait()
                return (f'plant stalled: no heartbeat for {silent_s:.0f} s while its process '
                        f'lives (each node\'s Python stacks are at the end of its log)',
                        FAILURE_INFRASTRUCTURE)
            if on_progress is not None and current.get('sim_time_s') != last_progress:
                last_progress = current.get('sim_time_s')
                on_progress(current)
            watch.wait(POLL_S)
    finally:
        watch.close()
    code = plant.poll()
    if dead:
        names = ', '.join(f'{role} node died ({describe_exit(code_)}: '
                          f'{processes[role].reason()})' for role, code_ in dead.items())
        plant_note = (f'plant: {plant.reason()}' if code not in (None, 0)
                      or (code is None and run_ended(plant.status()))
                      else f'plant flew on with policy {peer_loss_policy}' if code == 0
                      else 'plant stopped')
        outside = 'recorder' in dead or any(code_ < 0 for code_ in dead.values())
        return (f'{names}; {plant_note}',
                FAILURE_INFRASTRUCTURE if outside else FAILURE_RUN)
    if code != 0:
        return (f'plant exited with {describe_exit(code)}: {plant.reason()}',
                plant_failure_kind(code, plant.status()))
    recorder = processes['recorder']
    try:
        recorder.process.wait(timeout=30.0)
    except subprocess.TimeoutExpired:
        return 'recorder did not finish within 30 s after the plant', FAILURE_INFRASTRUCTURE
    if recorder.poll() != 0:
        return (f'recorder exited with {describe_exit(recorder.poll())}: {recorder.reason()}',
                FAILURE_INFRASTRUCTURE)
    return None, None


def run_ended(plant_status: dict) -> bool:
    """The plant's status file says it ended the run (it may still be releasing)."""
    return plant_status.get('state') in (RUN_FINISHED, RUN_ABORTED, RUN_INTERRUPTED)


def node_commands(param_files: dict, guidance_replay: str | None,
                  controller_command: str = '') -> dict[str, list[str]]:
    commands = {}
    for role in START_ORDER:
        if role == 'controller' and controller_command:
            commands[role] = external_controller.command(controller_command)
            continue
        try:
            path = executable_path(*EXECUTABLES[role])
        except ExecutableNotFound as error:
            raise ConfigurationError(str(error)) from None
        commands[role] = [path, '--ros-args', '--params-file', param_files[role]]
    if guidance_replay:
        if not os.path.exists(guidance_replay):
            raise ConfigurationError(f'--guidance-replay: {guidance_replay} not found')
        commands['guidance'] = [
            executable_path('rlv_recording', 'replay'), os.path.abspath(guidance_replay),
            '--follow-clock', '--role', 'guidance', '--topics', '/rlv/guidance/command',
            '--graph-roles', ','.join(GRAPH_ROLES)]
    return commands


def composed_command(param_files: dict, guidance_replay: str | None,
                     controller_command: str = '', roles=START_ORDER) -> list[str]:
    """One process for ``roles`` (all four: a composed run): their parameter files, keyed by
    node name."""
    if controller_command and 'controller' in roles:
        raise ConfigurationError('--composed runs our nodes in one process; an external '
                                 'controller (--controller-command) runs as its own process')
    if guidance_replay and 'guidance' in roles:
        raise ConfigurationError('--composed runs the guidance node; it does not take '
                                 '--guidance-replay (use the process graph)')
    try:
        command = [executable_path('rlv_sil', 'composed')]
    except ExecutableNotFound as error:
        raise ConfigurationError(str(error)) from None
    if tuple(roles) != START_ORDER:
        command += ['--roles', ','.join(roles)]
    command.append('--ros-args')
    for role in roles:
        command += ['--params-file', param_files[role]]
    return command


def process_group(one_process=()) -> tuple[str, ...]:
    """The roles that share one process (none: every node its own), in start order."""
    roles = tuple(one_process)
    unknown = sorted(set(roles) - set(START_ORDER))
    if unknown:
        raise ConfigurationError(f'--one-process: unknown role(s) {unknown}; roles: '
                                 f'{", ".join(START_ORDER)}')
    group = tuple(role for role in START_ORDER if role in roles)
    return group if len(group) > 1 else ()



def run(settings: RunSettings, run_dir: str, options: RunOptions) -> RunOutcome:
    """Fly resolved ``settings`` through the node processes into ``run_dir``.
    KeyboardInterrupt stops the graph cleanly and returns EXIT_INTERRUPTED."""
    log = options.log
    group = process_group(options.one_process)
    status_dir = os.path.join(run_dir, 'status')
    os.makedirs(os.path.join(run_dir, 'logs'), exist_ok=True)
    os.makedirs(status_dir, exist_ok=True)
    settings.write(run_dir)
    param_files = write_parameter_files(settings, run_dir)
    commands = node_commands(param_files, options.guidance_replay, settings.controller_command)
    if group:
        commands[group[0]] = composed_command(param_files, options.guidance_replay,
                                              settings.controller_command, group)
    try:
        domain, domain_lock = acquire_domain_id(options.domain_id)
    except DomainUnavailable as error:
        raise ConfigurationError(str(error)) from None
    env = ros_environment.apply(dict(
        os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED='1',
        **{status_file.STATUS_DIR_ENV: os.path.abspath(status_dir)}))
    if options.on_start is not None:
        options.on_start(domain)
    started_wall = time.monotonic()
    launch_time_ns = time.time_ns()
    processes: dict[str, NodeProcess] = {}
    interrupted = False
    try:
        processes = start_processes(settings, commands, group, env, run_dir, status_dir,
                                    domain_lock.fileno())
        if options.on_nodes is not None:
            options.on_nodes({role: node.process.pid for role, node in processes.items()})
        failure, kind = supervise(processes, settings.nodes['plant']['peer_loss_policy'],
                                  options.on_progress)
    except KeyboardInterrupt:
        interrupted = True
        failure, kind = 'interrupted by Ctrl-C (or SIGTERM)', None
    finally:
        for role in STOP_ORDER:
            if role in processes:
                processes[role].stop()
        domain_lock.close()
        if settings.external_controller and 'controller' in processes:
            external_controller.write_status(status_dir, processes['controller'].process,
                                             settings.controller_command)
    wall_s = time.monotonic() - started_wall
    failure, kind, summary, series = summarise_recording(run_dir, settings, wall_s, failure,
                                                         kind, launch_time_ns)
    return conclude(run_dir, settings, failure, kind, interrupted, wall_s, summary, series,
                    report=options.report, on_summary=options.on_summary, log=log)


def start_processes(settings: RunSettings, commands: dict, group: tuple, env: dict,
                    run_dir: str, status_dir: str, lock_fd: int) -> dict[str, NodeProcess]:
    """Every node's process, in start order; one process stands for the roles of
    ``group`` (supervise() asks it about each)."""
    processes: dict[str, NodeProcess] = {}
    if group:
        log_name = ('composed.log' if group == START_ORDER else f'{"+".join(group)}.log')
        shared = NodeProcess('plant' if 'plant' in group else group[0], commands[group[0]],
                             env, os.path.join(run_dir, 'logs', log_name), status_dir,
                             keep_fds=(lock_fd,))
        processes = {role: shared for role in group}
    for role in (role for role in START_ORDER if role not in group):
        nice = settings.nodes.get(role, {}).get('niceness', 0)
        external = role == 'controller' and settings.external_controller
        processes[role] = NodeProcess(role, commands[role], env,
                                      os.path.join(run_dir, 'logs', f'{role}.log'),
                                      status_dir, keep_fds=(lock_fd,), niceness=nice,
                                      popen=external_controller.RusagePopen
                                      if external else subprocess.Popen)
    return processes
