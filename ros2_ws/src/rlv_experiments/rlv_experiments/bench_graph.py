"""One graph run, measured: cycle times, real-time factor, start-up, counts and CPU.

(b, d, f, g, i) of ``scripts/bench.sh`` (``rlv_experiments.bench``): ``run_graph`` flies the
graph through ``scripts/sil.sh`` and reads its figures from the recording (the publish times
of consecutive ``/clock`` messages: the DDS source timestamp, the plant's wall clock when it
sent step k), summary.json and the nodes' status files; ``step_budget`` splits a process's
CPU per step into compute and messaging; (h) ``sil_end_to_end`` times ``scripts/sil.sh``
with its report.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np
from rlv_recording.bag_reader import iter_raw_messages
from rlv_recording.run_layout import find_mcap

from rlv_analysis.run_data import published_and_recorded, read_topics
from rlv_common import contract, run_settings, status_file


def percentile(values, q: float) -> float:
    return float(np.percentile(np.asarray(values), q))


def run_graph(out_dir: str, rate_hz: float, duration_s: float, extra_args=(), env=None,
              checkout: str | None = None) -> dict:
    """One graph run and its figures; ``checkout``: fly it with another checkout's
    ``scripts/sil.sh`` (its own workspace and environment) instead of this one."""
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
