"""``scripts/bench.sh``: lockstep speed of the graph against the transport floor.

Measured in one run on one machine:
(a) floor: round trip of a two-process rclpy ping-pong with the project's QoS
    and message type (Vector3Stamped);
(b) lockstep cycle time of the full graph (plant, guidance, controller,
    recorder) on the reference scenario at 100 Hz and 1 kHz, from the
    publish times of consecutive recorded ``/clock`` messages (the DDS source
    timestamp: the plant's wall clock when it sent step k; the log time is
    simulated time, as rosbag2 records with --use-sim-time);
(c) cycle / floor; (d) real-time factor of the stepping phase and start-up
    time (command start to first step); (e) in-process cost of one plant step
    and one controller step without ROS; (f) recorder recorded/published
    counts at 1 kHz; (g) messages per step; (h) ``scripts/sil.sh`` end to end
    (report included) and the report's share; (i) message events per step and
    process, and the per-step budget per process (CPU = compute + messaging,
    waiting). ``--levers`` adds variants at 100 Hz, each run in turn with the
    baseline ``--pairs`` times, as the median pair-by-pair RTF ratio (issue 12's
    levers: RK4 sub-steps, compiled plant, guidance ahead, composed graph;
    earlier: executor, auxiliary topics, diagnostics, compression, recorder
    priority).
Timing targets live here, never in the tests.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

PING_TOPIC = '/rlv_bench/ping'
PONG_TOPIC = '/rlv_bench/pong'


def percentile(values, q: float) -> float:
    return float(np.percentile(np.asarray(values), q))


# ------------------------------------------------------------------ (a) floor
def echo_main() -> int:
    """Child process: answer every ping with a pong (same message)."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from rlv_common import contract
    from rlv_common.node_runtime import make_executor
    rclpy.init()
    node = rclpy.create_node('bench_echo')
    publisher = node.create_publisher(contract.ATTITUDE.msg_type, PONG_TOPIC,
                                      contract.ATTITUDE.qos)
    node.create_subscription(contract.ATTITUDE.msg_type, PING_TOPIC, publisher.publish,
                             contract.ATTITUDE.qos)
    executor = make_executor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.5)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def measure_floor(round_trips: int, domain_id: int) -> dict:
    import rclpy

    from rlv_common import contract
    from rlv_common.messages import vector3_stamped
    from rlv_common.node_runtime import make_executor
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    echo = subprocess.Popen([sys.executable, '-m', 'rlv_experiments.bench', '--echo'], env=env)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = rclpy.create_node('bench_ping', context=context)
    received = []
    try:
        publisher = node.create_publisher(contract.ATTITUDE.msg_type, PING_TOPIC,
                                          contract.ATTITUDE.qos)
        node.create_subscription(contract.ATTITUDE.msg_type, PONG_TOPIC,
                                 lambda msg: received.append(time.perf_counter()),
                                 contract.ATTITUDE.qos)
        executor = make_executor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + 30
        while publisher.get_subscription_count() == 0 or node.count_publishers(PONG_TOPIC) == 0:
            if time.monotonic() > deadline:
                raise RuntimeError('ping-pong peer did not appear')
            executor.spin_once(timeout_sec=0.05)
        time.sleep(0.5)          # let the reverse direction match as well
        rtts = []
        warmup = max(50, round_trips // 10)
        for index in range(warmup + round_trips):
            count = len(received)
            sent = time.perf_counter()
            publisher.publish(vector3_stamped(index, (1.0, 2.0, 3.0)))
            while len(received) == count:
                executor.spin_once(timeout_sec=1.0)
                if time.perf_counter() - sent > 5.0:
                    raise RuntimeError('ping-pong reply lost')
            if index >= warmup:
                rtts.append((received[-1] - sent) * 1e3)
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        echo.terminate()
        echo.wait(timeout=10)
    return {'floor_rtt_median_ms': statistics.median(rtts),
            'floor_rtt_p99_ms': percentile(rtts, 99), 'floor_round_trips': len(rtts)}


# --------------------------------------------------------- (b, d, f) the graph
def run_graph(out_dir: str, rate_hz: float, duration_s: float, extra_args=(), env=None,
              checkout: str | None = None) -> dict:
    """One graph run and its figures; ``checkout``: fly it with another checkout's
    ``scripts/sil.sh`` (its own workspace and environment) instead of this one."""
    from rlv_recording.bag_reader import iter_raw_messages
    from rlv_recording.run_layout import find_mcap

    from rlv_analysis.run_data import published_and_recorded, read_topics
    from rlv_common import contract, status_file
    sil = ([os.path.join(checkout, 'scripts', 'sil.sh')] if checkout
           else [sys.executable, '-m', 'rlv_sil.sil_command'])
    command = [*sil, '--rate', str(rate_hz), '--duration', str(duration_s), '--out', out_dir,
               '--no-report', *extra_args]
    started = time.time_ns()
    result = subprocess.run(command, capture_output=True, text=True, env=env,
                            stdin=subprocess.DEVNULL, timeout=3600)
    if result.returncode != 0:
        raise RuntimeError(f'graph run failed: {result.stderr.strip().splitlines()[-1:]}')
    clock_sent_ns = [message.publish_time for _, message in
                     iter_raw_messages(out_dir, [contract.CLOCK.name])]
    cycles_ms = np.diff(np.array(clock_sent_ns)) * 1e-6
    with open(os.path.join(out_dir, 'summary.json'), encoding='utf-8') as handle:
        summary = json.load(handle)
    final = read_topics(out_dir, [contract.PLANT_STATUS])[contract.PLANT_STATUS.name][-1]
    values = {item.key: item.value for item in final.values}
    counts = published_and_recorded(out_dir)
    lost = sum(max(0, published - recorded) for published, recorded in counts.values())
    steps = int(values['steps'])
    messages_per_step = {topic: published / steps for topic, (published, _) in counts.items()}
    recorded_per_topic = {}
    for topic, _ in iter_raw_messages(out_dir, [t.name for t in contract.TOPOLOGY]):
        recorded_per_topic[topic] = recorded_per_topic.get(topic, 0) + 1
    # The recorder records no ack of its own: it sends one every ack_every_steps steps.
    from rlv_common import run_settings
    ack_every = run_settings.read(out_dir).nodes['recorder']['ack_every_steps']
    recorded_per_topic[contract.RECORDER_ACK.name] = steps // int(ack_every)
    events = message_events_per_step(recorded_per_topic, steps)
    cpu_ms_per_step, cpu_s, threads_s, switches = {}, {}, {}, {}
    for role in ('plant', 'guidance', 'controller', 'recorder'):
        node = status_file.read(os.path.join(out_dir, 'status'), role) or {}
        if 'cpu_user_s' in node:
            cpu_s[role] = node['cpu_user_s'] + node['cpu_system_s']
            cpu_ms_per_step[role] = cpu_s[role] * 1e3 / int(values['steps'])
            threads_s[role] = node.get('thread_cpu_s', {})
            switches[role] = (node.get('voluntary_switches', 0),
                              node.get('involuntary_switches', 0))
    return {
        'cycle_median_ms': float(np.median(cycles_ms)),
        'cycle_mean_ms': summary['timing']['stepping_s'] * 1e3 / int(values['steps']),
        'cycle_p99_ms': percentile(cycles_ms, 99),
        'steps': int(values['steps']),
        'rtf': summary['timing']['rtf_stepping'],
        'startup_s': (clock_sent_ns[0] - started) * 1e-9,
        'recorded': sum(recorded for _, recorded in counts.values()),
        'published': sum(published for published, _ in counts.values()),
        'lost': lost,
        'mcap_bytes': os.path.getsize(find_mcap(out_dir)),
        'cpu_ms_per_step': cpu_ms_per_step,
        'cpu_s': cpu_s,
        'thread_cpu_s': threads_s,
        'switches': switches,
        'messages_per_step': messages_per_step,
        'message_events_per_step': events,
    }


def message_events_per_step(messages_per_topic: dict[str, int], steps: int) -> dict:
    """Per role: messages sent and received per step (each reader of a topic receives it;
    the topology is the contract's)."""
    from rlv_common import contract
    events = {role: {'sent': 0.0, 'received': 0.0} for role in contract.ALL_ROLES}
    for topic, (publisher, subscribers) in contract.TOPOLOGY.items():
        per_step = messages_per_topic.get(topic.name, 0) / max(steps, 1)
        events[publisher]['sent'] += per_step
        for role in subscribers:
            events[role]['received'] += per_step
    return events


def sil_end_to_end(out_dir: str) -> dict:
    """``scripts/sil.sh`` for the 20 s reference, launch to exit, and the report's share."""
    # The script itself (bootstrap check and environment included) when the checkout is known.
    script = os.path.join(os.environ.get('RLV_ROOT', ''), 'scripts', 'sil.sh')
    command = ([script] if os.environ.get('RLV_ROOT') and os.path.isfile(script)
               else [sys.executable, '-m', 'rlv_sil.sil_command'])
    started = time.perf_counter()
    subprocess.run([*command, '--out', out_dir], capture_output=True, text=True, check=True,
                   stdin=subprocess.DEVNULL, timeout=3600)
    wall_s = time.perf_counter() - started
    with open(os.path.join(out_dir, 'summary.json'), encoding='utf-8') as handle:
        timing = json.load(handle)['timing']
    # The report again, alone, as a process of its own (what scripts/report.sh costs),
    # with the figures shared among the cores (the default) and one by one (lever 6 before).
    # In turn, three times each: the median of each.
    report_s = {'parallel': [], 'serial': []}
    for _ in range(3):
        for label, extra in (('parallel', []), ('serial', ['--figure-workers', '1'])):
            started = time.perf_counter()
            subprocess.run([sys.executable, '-m', 'rlv_analysis.report', out_dir, *extra],
                           capture_output=True, text=True, check=True,
                           stdin=subprocess.DEVNULL, timeout=600)
            report_s[label].append(time.perf_counter() - started)
    return {'sil_wall_s': wall_s, 'sil_graph_wall_s': timing['wall_s'],
            'sil_startup_s': timing['startup_s'], 'sil_stepping_s': timing['stepping_s'],
            'sil_report_s': statistics.median(report_s['parallel']),
            'sil_report_serial_figures_s': statistics.median(report_s['serial'])}


# ----------------------------------------------------------- (e) physics floor
def plant_step_ms(repeats: int, substeps: int, kernel: str) -> float:
    from rlv_plant.plant_parameters import PARAMETERS, build_plant_model
    values = {spec.name: spec.default for spec in PARAMETERS}
    values.update(integration_substeps=substeps, disturbance_model='reference_sinusoid')
    values['kernel'] = kernel
    plant = build_plant_model(values)
    torque = np.array([1e4, -2e4, 5e3])
    plant.advance(0.0, 0.01, torque)            # the compiled path loads on its first step
    started = time.perf_counter()
    for step in range(1, repeats + 1):
        plant.advance(step * 0.01, 0.01, torque)
    return (time.perf_counter() - started) / repeats * 1e3


def kernel_load_s() -> float:
    """A fresh interpreter: import numba and load the cached plant kernel (start-up cost)."""
    code = ('import time; t = time.perf_counter(); from rlv_plant import kernel; kernel.load(); '
            'print(time.perf_counter() - t)')
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            check=True)
    return float(result.stdout.strip())


def in_process_costs(repeats: int) -> dict:
    from rlv_controller.laws import make_law
    from rlv_plant.plant_parameters import PARAMETERS
    values = {spec.name: spec.default for spec in PARAMETERS}
    inertia = np.array(values['nominal_inertia_kgm2']).reshape(3, 3)
    result = {
        'plant_step_ms_100hz_python_10_substeps': plant_step_ms(repeats, 10, 'python'),
        'plant_step_ms_100hz_python': plant_step_ms(repeats, values['integration_substeps'],
                                                    'python'),
        'plant_step_ms_100hz': plant_step_ms(repeats, values['integration_substeps'],
                                             'compiled'),
        'kernel_load_s': kernel_load_s(),
    }
    result['guidance_command_ms'] = guidance_command_ms(repeats)
    result['recorder_write_ms_per_message'] = recorder_write_ms(repeats * 10)
    for name in ('cabftsmc', 'abftsmc', 'bosmc'):
        law = make_law(name, {}, inertia, 0.01)
        started = time.perf_counter()
        for step in range(repeats):
            law.step(np.radians([2.0, 1.0, 5.0]), np.zeros(3), np.radians([10.0, 0.0, 20.0]))
        result[f'{name}_step_ms_100hz'] = (time.perf_counter() - started) / repeats * 1e3
    return result


def guidance_command_ms(repeats: int) -> float:
    """One guidance command: the profile's value at a step, CDR-packed."""
    from rlv_common import contract
    from rlv_guidance.command_profile import load_profile, resolve_profile_path
    profile = load_profile(resolve_profile_path('reference'))
    started = time.perf_counter()
    for step in range(repeats):
        contract.GUIDANCE_COMMAND.codec.encode(step * 10_000_000,
                                               *profile.command_at(step * 0.01).tolist())
    return (time.perf_counter() - started) / repeats * 1e3


def recorder_write_ms(repeats: int) -> float:
    """One message into the bag (the recorder's own work per message, no ROS)."""
    from rlv_recording.bag_writer import BagWriter

    from rlv_common import contract
    data = contract.ATTITUDE.codec.encode(0, 1.0, 2.0, 3.0)
    with tempfile.TemporaryDirectory(prefix='rlv_bench_bag_') as work:
        bag = BagWriter(os.path.join(work, 'bag'), lambda name, type_name: ([], ''), 'jazzy')
        record = bag.add_topic(contract.ATTITUDE.name, contract.ATTITUDE.type_name)
        started = time.perf_counter()
        for step in range(repeats):
            bag.write(record, data, step, step)
        elapsed = time.perf_counter() - started
        bag.close({})
    return elapsed / repeats * 1e3


def step_budget(full: dict, short: dict, costs: dict) -> dict:
    """Per process, ms per step of stepping (start-up CPU removed with a 1-step run):
    CPU, of which compute (the in-process costs) and messaging (executor, rmw, CDR: the
    rest), and the wall time of a cycle it spends not running (waiting)."""
    events = full['message_events_per_step']
    compute_ms = {
        'plant': costs['plant_step_ms_100hz_python'],
        'guidance': costs['guidance_command_ms'],
        'controller': costs['cabftsmc_step_ms_100hz'],
        'recorder': costs['recorder_write_ms_per_message'] * events['recorder']['received'],
    }
    budget = {}
    for role, compute in compute_ms.items():
        if role not in full['cpu_s'] or role not in short['cpu_s']:
            continue
        cpu = ((full['cpu_s'][role] - short['cpu_s'][role]) * 1e3
               / max(full['steps'] - short['steps'], 1))
        steps = max(full['steps'] - short['steps'], 1)
        threads = {kind: (seconds - short['thread_cpu_s'][role].get(kind, 0.0)) * 1e3 / steps
                   for kind, seconds in full['thread_cpu_s'][role].items()}
        switches = [(whole - start) / steps for whole, start in
                    zip(full['switches'][role], short['switches'][role])]
        budget[role] = {'cpu_ms': cpu, 'compute_ms': compute,
                        'messaging_ms': max(cpu - compute, 0.0),
                        'waiting_ms': max(full['cycle_mean_ms'] - cpu, 0.0),
                        'events': events[role]['sent'] + events[role]['received'],
                        'threads_ms': dict(sorted(threads.items(), key=lambda kv: -kv[1])),
                        'voluntary_switches': switches[0],
                        'involuntary_switches': switches[1]}
    return budget


LEVERS = {
    'baseline (events executor, all topics)': ({}, []),
    'lever 1 before: 10 RK4 sub-steps (1 ms)': ({}, ['--set-plant', 'integration_substeps=10']),
    'lever 2: compiled plant (numba)': ({}, ['--set-plant', 'kernel=compiled']),
    'lever 3 before: guidance answers each step (lead 0)': (
        {}, ['--set-scenario', 'guidance_lead_steps=0']),
    'lever 3: guidance 4 steps ahead': ({}, ['--set-scenario', 'guidance_lead_steps=4']),
    'lever 5: composed (one process)': ({}, ['--composed']),
    'SingleThreadedExecutor': ({}, ['--set-scenario', 'executor=single']),
    'no controller diagnostics': ({}, ['--set-controller', 'publish_diagnostics=false']),
    'auxiliary topics every 10 steps': ({}, ['--set-plant', 'auxiliary_every_steps=10']),
    'recorder compression none': ({}, ['--set-recorder', 'compression=none']),
    'recorder at normal priority (nice 0)': ({}, ['--set-recorder', 'niceness=0']),
}


CHECKOUT = 'checkout'    # a lever's "environment" key: fly that arm with another checkout
# The middleware's and the executor's own knobs (issue 27), each against the baseline.
# Values of the form {work} are filled in with the bench's work directory.
KNOBS = {
    'baseline (events executor, all topics)': ({}, []),
    'Fast DDS publication mode SYNCHRONOUS': (
        {'RMW_FASTRTPS_PUBLICATION_MODE': 'SYNCHRONOUS'}, []),
    'Fast DDS publication mode ASYNCHRONOUS': (
        {'RMW_FASTRTPS_PUBLICATION_MODE': 'ASYNCHRONOUS'}, []),
    'shared-memory transport only (FASTDDS_BUILTIN_TRANSPORTS=SHM)': (
        {'FASTDDS_BUILTIN_TRANSPORTS': 'SHM'}, []),
    'shared-memory transport only (XML profile)': (
        {'FASTRTPS_DEFAULT_PROFILES_FILE': '{work}/shm_only.xml'}, []),
    'guidance in the plant\'s process (one executor)': ({}, ['--one-process', 'plant,guidance']),
    'SingleThreadedExecutor (a wait set) for every node': (
        {}, ['--set-scenario', 'executor=single']),
    'no controller diagnostics (the lever to explain)': (
        {}, ['--set-controller', 'publish_diagnostics=false']),
}
SHM_ONLY_PROFILE = '''<?xml version="1.0" encoding="UTF-8"?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>shm_only</transport_id>
      <type>SHM</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="shm_only" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>shm_only</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
'''


def measure_levers(work: str, pairs: int, quick: bool, log, levers=None) -> dict:
    """Each lever against the baseline, run in turn (baseline, lever, baseline, lever ...)
    ``pairs`` times: the machine's drift between consecutive runs (15 % here) would
    otherwise swamp the effect. Per lever: the median of the pair-by-pair RTF ratios
    lever / baseline (> 1: the lever is faster), its spread, and the median figures."""
    levers = levers or LEVERS
    baseline_name = next(iter(levers))
    with open(os.path.join(work, 'shm_only.xml'), 'w', encoding='utf-8') as handle:
        handle.write(SHM_ONLY_PROFILE)
    results = {}
    for index, (name, (env_overrides, overrides)) in enumerate(levers.items()):
        env_overrides = {key: value.format(work=work) for key, value in env_overrides.items()}
        if name == baseline_name:
            continue
        log(f'bench: lever {name} ({pairs} pairs) ...')
        directory = os.path.join(work, f'lever{index}')
        os.makedirs(directory)
        extra = write_lever_scenario(directory, overrides) if overrides else []
        runs = {'baseline': [], 'lever': []}
        checkout = env_overrides.pop(CHECKOUT, None)
        lever_env = dict(os.environ, **env_overrides)
        if checkout:        # another checkout's environment is its own (scripts/env.sh)
            lever_env = {key: value for key, value in lever_env.items()
                         if not key.startswith(('AMENT_', 'COLCON_', 'PYTHONPATH'))}
        arms = (('baseline', [], os.environ, None), ('lever', extra, lever_env, checkout))
        # The CPU of a 1-step run of each arm is its start-up: subtracted, the rest is the
        # CPU of stepping (a 10 s run's start-up is a quarter of its CPU).
        startup_cpu_s = {label: sum(run_graph(os.path.join(directory, f'{label}_one_step'),
                                              100.0, 0.01, args, env=env,
                                              checkout=other)['cpu_s'].values())
                         for label, args, env, other in arms}
        for pair in range(pairs):
            for label, args, env, other in arms:
                runs[label].append(run_graph(os.path.join(directory, f'{label}{pair}'), 100.0,
                                             2.0 if quick else 10.0, args, env=env,
                                             checkout=other))
        ratios = [lever['rtf'] / base['rtf'] for base, lever in zip(runs['baseline'],
                                                                     runs['lever'])]

        def stepping_cpu_ms(run, label):
            return (sum(run['cpu_s'].values()) - startup_cpu_s[label]) * 1e3 / (run['steps'] - 1)
        cpu_ratios = [stepping_cpu_ms(lever, 'lever') / stepping_cpu_ms(base, 'baseline')
                      for base, lever in zip(runs['baseline'], runs['lever'])]
        results[name] = {
            'rtf_ratio_median': float(np.median(ratios)),
            'rtf_ratio_min': float(min(ratios)), 'rtf_ratio_max': float(max(ratios)),
            'cpu_ratio_median': float(np.median(cpu_ratios)),
            'stepping_cpu_ms': float(np.median([stepping_cpu_ms(run, 'lever')
                                                for run in runs['lever']])),
            'stepping_cpu_baseline_ms': float(np.median([stepping_cpu_ms(run, 'baseline')
                                                         for run in runs['baseline']])),
            'rtf': float(np.median([run['rtf'] for run in runs['lever']])),
            'rtf_baseline': float(np.median([run['rtf'] for run in runs['baseline']])),
            'cycle_median_ms': float(np.median([run['cycle_median_ms'] for run in runs['lever']])),
            'startup_s': float(np.median([run['startup_s'] for run in runs['lever']])),
            'startup_baseline_s': float(np.median([run['startup_s']
                                                   for run in runs['baseline']])),
            'pairs': pairs}
    return results


def measure_live(work: str, pairs: int, quick: bool, log) -> dict:
    """The live view's cost (issue 28) at 100 Hz, three runs in turn ``pairs`` times: the
    baseline; ``--live`` with nobody connected; ``--live`` with a client subscribed to every
    channel (``rlv_experiments.live_client``, on the same two cores). Per arm the median
    pair-by-pair ratio of the real-time factor to the baseline's, the graph's CPU per step
    (the four processes, start-up included) and the client's; what the client received."""
    from mcap.reader import make_reader
    from rlv_recording.live import free_port
    from rlv_recording.run_layout import find_mcap
    duration_s = 2.0 if quick else 20.0
    arms = ('baseline', 'live, no client', 'live, one client')
    runs = {arm: [] for arm in arms}
    client_cpu_s, received, in_mcap = [], [], []
    for pair in range(pairs):
        log(f'bench: live view, round {pair + 1}/{pairs} ...')
        runs['baseline'].append(run_graph(os.path.join(work, f'live_baseline{pair}'), 100.0,
                                          duration_s))
        runs['live, no client'].append(run_graph(
            os.path.join(work, f'live_alone{pair}'), 100.0, duration_s,
            ['--live', '--live-port', '0']))
        port = free_port()
        client = subprocess.Popen([sys.executable, '-m', 'rlv_experiments.live_client',
                                   f'ws://127.0.0.1:{port}', '--timeout', '600'],
                                  stdout=subprocess.PIPE, text=True)
        out_dir = os.path.join(work, f'live{pair}')
        try:
            runs['live, one client'].append(run_graph(out_dir, 100.0, duration_s,
                                                      ['--live', '--live-port', str(port)]))
            watched = json.loads(client.communicate(timeout=60)[0])
        finally:
            if client.poll() is None:
                client.kill()
                client.wait()
        client_cpu_s.append(watched['cpu_s'])
        received.append(watched['messages'])
        with open(find_mcap(out_dir), 'rb') as stream:
            in_mcap.append(make_reader(stream).get_summary().statistics.message_count)

    def cpu_per_step(run):
        return sum(run['cpu_s'].values()) * 1e3 / run['steps']

    figures = {'pairs': pairs, 'duration_s': duration_s, 'arms': {}}
    for arm in arms:
        figures['arms'][arm] = {
            'rtf_ratio_median': float(np.median([run['rtf'] / base['rtf'] for base, run in
                                                 zip(runs['baseline'], runs[arm])])),
            'rtf': float(np.median([run['rtf'] for run in runs[arm]])),
            'cpu_ms_per_step': float(np.median([cpu_per_step(run) for run in runs[arm]])),
            'recorder_cpu_ms_per_step': float(np.median(
                [run['cpu_ms_per_step']['recorder'] for run in runs[arm]]))}
    steps = runs['live, one client'][0]['steps']
    figures['client_cpu_ms_per_step'] = float(np.median(client_cpu_s)) * 1e3 / steps
    figures['client_received'] = received
    figures['messages_in_mcap'] = in_mcap
    return figures


def format_live(figures: dict) -> str:
    lines = [f"live view cost at 100 Hz: {figures['pairs']} rounds of {figures['duration_s']:g} s "
             f"runs (CPU per step: whole processes, start-up included)"]
    for arm, values in figures['arms'].items():
        lines.append(f"  {arm:<17} RTF {values['rtf']:.2f} ({values['rtf_ratio_median']:.3f} x "
                     f"baseline), graph CPU {values['cpu_ms_per_step']:.2f} ms/step, of which "
                     f"recorder {values['recorder_cpu_ms_per_step']:.2f}")
    lines.append(f"  the client: {figures['client_cpu_ms_per_step']:.2f} ms CPU/step; received "
                 f"{figures['client_received']} messages, the MCAPs hold "
                 f"{figures['messages_in_mcap']}")
    return '\n'.join(lines)


def write_lever_scenario(directory: str, overrides: list[str]) -> list[str]:
    """Turn --set-* pairs into a scenario file and its sil arguments."""
    import yaml
    scenario = {'name': 'bench', 'plant': {}, 'controller_gains': {}}
    recorder = {}
    args = []
    if '--composed' in overrides:
        overrides = [item for item in overrides if item != '--composed']
        args.append('--composed')
    if '--one-process' in overrides:
        at = overrides.index('--one-process')
        args += overrides[at:at + 2]
        overrides = overrides[:at] + overrides[at + 2:]
    for flag, assignment in zip(overrides[::2], overrides[1::2]):
        key, value = assignment.split('=', 1)
        value = yaml.safe_load(value)
        if flag == '--set-plant':
            scenario['plant'][key] = value
        elif flag == '--set-scenario':
            scenario[key] = value
        elif flag == '--set-controller':
            scenario['controller_gains'][key] = value
        else:
            recorder[key] = value
    path = os.path.join(directory, 'scenario.yaml')
    with open(path, 'w', encoding='utf-8') as handle:
        yaml.safe_dump(scenario, handle)
    args += ['--scenario', path]
    for key, value in recorder.items():
        args += ['--recorder-param', f'{key}:={value}']
    return args


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='scripts/bench.sh', description=__doc__.split('\n')[0])
    parser.add_argument('--quick', action='store_true', help='short runs (smoke test)')
    parser.add_argument('--json', action='store_true', help='print the figures as JSON only')
    parser.add_argument('--levers', action='store_true', help='also measure the levers at 100 Hz')
    parser.add_argument('--pairs', type=int, default=3, metavar='N',
                        help='--levers: baseline/lever pairs per lever (default 3)')
    parser.add_argument('--knobs', action='store_true',
                        help="only the middleware's and executor's knobs at 100 Hz, each "
                             'against the baseline in --pairs pairs')
    parser.add_argument('--versus', metavar='CHECKOUT',
                        help='only this checkout against another one (its scripts/sil.sh, '
                             'bootstrapped), --pairs pairs at 100 Hz: real-time factor and '
                             'stepping CPU per step')
    parser.add_argument('--live', action='store_true',
                        help='only the live view\'s cost: --pairs pairs of runs without and '
                             'with --live and a subscribed client')
    parser.add_argument('--echo', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.echo:
        return echo_main()
    if args.pairs < 1:
        parser.error('--pairs must be at least 1')
    from rlv_common.domain import acquire_domain_id
    quick = args.quick
    log = (lambda *a: None) if args.json else (lambda *a: print(*a, file=sys.stderr, flush=True))
    domain_id, lock = acquire_domain_id('auto')
    figures = {'machine': {'cores': os.cpu_count(), 'python': sys.version.split()[0],
                           'load_average_1min': os.getloadavg()[0]}}
    if args.knobs or args.versus:
        lock.close()
        levers = KNOBS
        if args.versus:
            versus = os.path.abspath(args.versus)
            if not os.path.isfile(os.path.join(versus, 'scripts', 'sil.sh')):
                parser.error(f'--versus: {versus} is not a checkout of this project')
            levers = {'baseline (this checkout)': ({}, []),
                      f'the checkout {versus}': ({CHECKOUT: versus}, [])}
        with tempfile.TemporaryDirectory(prefix='rlv_bench_') as work:
            figures['levers_100hz'] = measure_levers(work, args.pairs, quick, log, levers)
        if args.json:
            print(json.dumps(figures, indent=2))
        else:
            print('\n'.join(format_levers(figures)))
        return 0
    if args.live:
        lock.close()
        with tempfile.TemporaryDirectory(prefix='rlv_bench_') as work:
            live = measure_live(work, args.pairs, quick, log)
        print(json.dumps(live, indent=2) if args.json else format_live(live))
        return 0
    with tempfile.TemporaryDirectory(prefix='rlv_bench_') as work:
        log('bench: ping-pong floor ...')
        figures.update(measure_floor(200 if quick else 2000, domain_id))
        lock.close()
        durations = {'100hz': (100.0, 2.0 if quick else 20.0),
                     '1khz': (1000.0, 0.5 if quick else 20.0)}
        runs = {}
        for label, (rate, duration) in durations.items():
            log(f'bench: graph at {label} for {duration} s simulated ...')
            run = runs[label] = run_graph(os.path.join(work, label), rate, duration)
            figures[f'cycle_median_ms_{label}'] = run['cycle_median_ms']
            figures[f'cycle_p99_ms_{label}'] = run['cycle_p99_ms']
            figures[f'ratio_{label}'] = run['cycle_median_ms'] / figures['floor_rtt_median_ms']
            figures[f'rtf_{label}'] = run['rtf']
            figures[f'steps_{label}'] = run['steps']
            figures[f'recorded_{label}'] = run['recorded']
            figures[f'published_{label}'] = run['published']
            figures[f'recorder_lost_{label}'] = run['lost']
            figures[f'mcap_bytes_per_sim_s_{label}'] = run['mcap_bytes'] / duration
            figures[f'cpu_ms_per_step_{label}'] = run['cpu_ms_per_step']
            figures[f'messages_per_step_{label}'] = run['messages_per_step']
            figures[f'message_events_per_step_{label}'] = run['message_events_per_step']
            if label == '100hz':
                figures['startup_s'] = run['startup_s']
        log('bench: in-process costs ...')
        figures.update(in_process_costs(50 if quick else 500))
        log('bench: a 1-step run (the start-up CPU to subtract) ...')
        figures['step_budget_100hz'] = step_budget(
            runs['100hz'], run_graph(os.path.join(work, 'one_step'), 100.0, 0.01), figures)
        if args.levers:
            figures['levers_100hz'] = measure_levers(work, args.pairs, quick, log)
        if not quick:
            log('bench: scripts/sil.sh end to end ...')
            figures.update(sil_end_to_end(os.path.join(work, 'sil')))
    figures['targets'] = {
        'rtf_ge_10_100hz': figures['rtf_100hz'] >= 10.0,
        'rtf_ge_1_1khz': figures['rtf_1khz'] >= 1.0,
        'cycle_le_1.5x_floor_100hz': figures['ratio_100hz'] <= 1.5,
        'sil_end_to_end_le_5s': figures.get('sil_wall_s', float('inf')) <= 5.0,
        'startup_le_2s': figures['startup_s'] <= 2.0,
        'zero_recorder_loss_100hz': figures['recorder_lost_100hz'] == 0,
        'zero_recorder_loss_1khz': figures['recorder_lost_1khz'] == 0,
    }
    if args.json:
        print(json.dumps(figures, indent=2))
    else:
        print(format_table(figures))
    return 0


def format_levers(figures: dict) -> list[str]:
    return [f"lever: {name}: RTF {lever['rtf_ratio_median']:.2f} x baseline "
            f"({lever['rtf_ratio_min']:.2f}-{lever['rtf_ratio_max']:.2f}; rtf "
            f"{lever['rtf']:.2f} vs {lever['rtf_baseline']:.2f}; stepping CPU "
            f"{lever['stepping_cpu_ms']:.2f} vs {lever['stepping_cpu_baseline_ms']:.2f} ms/step, "
            f"{lever['cpu_ratio_median']:.2f} x; start-up {lever['startup_s']:.2f} vs "
            f"{lever['startup_baseline_s']:.2f} s)"
            for name, lever in figures.get('levers_100hz', {}).items()]


def format_table(figures: dict) -> str:
    rows = [
        ('floor: ping-pong round trip, median / p99', 'ms',
         f"{figures['floor_rtt_median_ms']:.3f} / {figures['floor_rtt_p99_ms']:.3f}"),
    ]
    for label in ('100hz', '1khz'):
        rows += [
            (f'lockstep cycle at {label}, median / p99', 'ms',
             f"{figures[f'cycle_median_ms_{label}']:.3f} / "
             f"{figures[f'cycle_p99_ms_{label}']:.3f}"),
            (f'cycle / floor at {label}', '-', f"{figures[f'ratio_{label}']:.2f}"),
            (f'real-time factor (stepping) at {label}', '-', f"{figures[f'rtf_{label}']:.2f}"),
            (f'recorder recorded / published at {label}', 'msgs',
             f"{figures[f'recorded_{label}']} / {figures[f'published_{label}']} "
             f"(lost {figures[f'recorder_lost_{label}']})"),
            (f'MCAP size per simulated second at {label}', 'KiB',
             f"{figures[f'mcap_bytes_per_sim_s_{label}'] / 1024:.1f}"),
        ]
    for label in ('100hz', '1khz'):
        cpu = figures.get(f'cpu_ms_per_step_{label}', {})
        rows.append((f'CPU per step at {label} (whole process, incl. start-up)', 'ms',
                     ', '.join(f'{role} {value:.2f}' for role, value in cpu.items())))
    rows.append(('start-up (command start to first step)', 's', f"{figures['startup_s']:.2f}"))
    rows.append(('messages per step (100 Hz, published by the plant, controller)', 'msgs',
                 f"{sum(figures.get('messages_per_step_100hz', {}).values()):.1f}"))
    events = figures.get('message_events_per_step_100hz', {})
    rows.append(('message events per step at 100 Hz, sent/received', 'msgs',
                 ', '.join(f"{role} {count['sent']:.1f}/{count['received']:.1f}"
                           for role, count in events.items())))
    for role, part in figures.get('step_budget_100hz', {}).items():
        rows.append((f'per step at 100 Hz, {role}: CPU = compute + messaging; waiting', 'ms',
                     f"{part['cpu_ms']:.2f} = {part['compute_ms']:.2f} + "
                     f"{part['messaging_ms']:.2f}; {part['waiting_ms']:.2f}"))
    for role, part in figures.get('step_budget_100hz', {}).items():
        rows.append((f'per step at 100 Hz, {role}: CPU by thread', 'ms',
                     ', '.join(f'{kind} {ms:.2f}' for kind, ms in part['threads_ms'].items()
                               if ms >= 0.005)))
        rows.append((f'per step at 100 Hz, {role}: context switches, voluntary / involuntary',
                     '-', f"{part['voluntary_switches']:.1f} / "
                          f"{part['involuntary_switches']:.1f}"))
    for key, label in (('plant_step_ms_100hz_python_10_substeps',
                        'plant step, pure Python, 10 RK4 sub-steps (before)'),
                       ('plant_step_ms_100hz_python', 'plant step, pure Python, 1 sub-step'),
                       ('plant_step_ms_100hz', 'plant step, compiled, 1 sub-step'),
                       ('cabftsmc_step_ms_100hz', 'cabftsmc step'),
                       ('abftsmc_step_ms_100hz', 'abftsmc step'),
                       ('bosmc_step_ms_100hz', 'bosmc step'),
                       ('guidance_command_ms', 'guidance command'),
                       ('recorder_write_ms_per_message', 'recorder bag write, one message')):
        rows.append((f'in-process {label} (no ROS)', 'ms', f'{figures[key]:.3f}'))
    rows.append(('numba import + cached kernel load, fresh process', 's',
                 f"{figures['kernel_load_s']:.2f}"))
    if 'sil_wall_s' in figures:
        rows.append(('scripts/sil.sh end to end (launch to exit, report included)', 's',
                     f"{figures['sil_wall_s']:.2f}"))
        rows.append(('report alone: figures on one process per core / one by one', 's',
                     f"{figures['sil_report_s']:.2f} / "
                     f"{figures['sil_report_serial_figures_s']:.2f}"))
        rows.append(('  of which graph / start-up / stepping / report', 's',
                     f"{figures['sil_graph_wall_s']:.2f} / {figures['sil_startup_s']:.2f} / "
                     f"{figures['sil_stepping_s']:.2f} / {figures['sil_report_s']:.2f}"))
    width = max(len(row[0]) for row in rows)
    lines = [f"machine: {figures['machine']['cores']} cores, Python "
             f"{figures['machine']['python']}, load {figures['machine']['load_average_1min']:.2f}"]
    lines += [f'{name:<{width}}  {value:>28}  {unit}' for name, unit, value in rows]
    lines += format_levers(figures)
    lines.append('targets: ' + ', '.join(f'{name} {"met" if ok else "NOT met"}'
                                         for name, ok in figures['targets'].items()))
    return '\n'.join(lines)


if __name__ == '__main__':
    sys.exit(main())
