"""Variants of the graph against its baseline, run in turn: levers, knobs, the live view.

``--levers``: the levers of issue 12 (RK4 sub-steps, compiled plant, guidance ahead,
composed graph) and earlier ones (executor, auxiliary topics, diagnostics, compression,
recorder priority); ``--knobs``: the middleware's and the executor's own (issue 27);
``--versus CHECKOUT``: another checkout; ``--live``: the live view's cost (issue 28). Each
variant is flown with the baseline in pairs at 100 Hz (``bench_graph.run_graph``): the
machine drifts between runs by more than most effects. Part of ``scripts/bench.sh``
(``rlv_experiments.bench``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import yaml
from mcap.reader import make_reader
from rlv_recording.live import free_port
from rlv_recording.run_layout import find_mcap

from rlv_experiments.bench_graph import run_graph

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


def format_levers(figures: dict) -> list[str]:
    return [f"lever: {name}: RTF {lever['rtf_ratio_median']:.2f} x baseline "
            f"({lever['rtf_ratio_min']:.2f}-{lever['rtf_ratio_max']:.2f}; rtf "
            f"{lever['rtf']:.2f} vs {lever['rtf_baseline']:.2f}; stepping CPU "
            f"{lever['stepping_cpu_ms']:.2f} vs {lever['stepping_cpu_baseline_ms']:.2f} ms/step, "
            f"{lever['cpu_ratio_median']:.2f} x; start-up {lever['startup_s']:.2f} vs "
            f"{lever['startup_baseline_s']:.2f} s)"
            for name, lever in figures.get('levers_100hz', {}).items()]
