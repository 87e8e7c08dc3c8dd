"""``scripts/profile.sh``: where each node process's CPU goes during a lockstep run.

One run of the graph (``sil.sh --no-report``, 100 Hz by default) with the sampling
profiler py-spy attached to each of the four node processes with native frames
(``--native``: the C and C++ under rclpy - rcl, rmw, Fast DDS, the type support - as well
as the Python). Per process it writes the collapsed stacks (``DIR/<role>.txt``: what a
flame graph is drawn from; ``flamegraph.pl`` or speedscope open it) and prints the samples
by layer: each sample goes to the innermost frame that belongs to a known layer
(``LAYERS``), and a sample blocked in a wait is left out (``WAITING``). py-spy samples only
threads that run Python; the threads Fast DDS starts itself are in the run's per-thread CPU
(``thread_cpu_s`` in each node's status file, the ``CPU by thread`` rows of
``scripts/bench.sh``).

    scripts/profile.sh [--duration 20] [--rate 100] [--sample-rate 100] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time

ROLES = ('plant', 'guidance', 'controller', 'recorder')
# (layer, pattern over one frame's text), innermost first wins; order matters only where
# one frame matches two patterns.
LAYERS = (
    ('GIL hand-off', re.compile(r'take_gil|drop_gil|PyEval_RestoreThread|PyEval_SaveThread|'
                                r'PyGILState|gil_scoped')),
    ('serialisation (type support, CDR)', re.compile(
        r'serializ|typesupport|TypeSupport|fastcdr|Cdr|convert_(from|to)_py')),
    ('Fast DDS', re.compile(r'eprosima|fastdds|fastrtps', re.IGNORECASE)),
    ('rmw', re.compile(r'\brmw_|rmw_fastrtps')),
    ('rcl (wait sets, timers, take/publish)', re.compile(r'\brcl_|rcutils|\brcl::')),
    ('rclpy C++ (pybind11, events executor)', re.compile(
        r'_rclpy_pybind11|rclpy::|pybind11|EventsExecutor|events_executor')),
    ('rclpy Python (executor, callbacks)', re.compile(r'rclpy/')),
    ('our Python (nodes, stepping, law, plant, bag writer)', re.compile(r'rlv_')),
    ('numpy', re.compile(r'numpy|_multiarray|ufunc')),
    ('mcap, yaml, other Python libraries', re.compile(r'site-packages/')),
    ('interpreter (CPython)', re.compile(r'python3\.\d+|_Py|Py[A-Z]\w+_')),
)
OTHER = 'other native (libc, libstdc++, kernel)'
# A sample inside a blocking wait is not CPU: py-spy's idle filter sees only Python-level
# waits, so a thread blocked in C++ (the events executor's condition variable) is sampled.
WAITING = 'blocked in a wait (not CPU)'
WAITS = re.compile(r'^(pthread_cond_(timed|clock)?wait|__futex\w*|futex\w*|epoll_wait|__poll|poll|'
                   r'select|pselect\w*|nanosleep|clock_nanosleep|sem_(timed|clock)?wait)\b')
UNRESOLVED = re.compile(r'^0x[0-9a-f]+ \(')


def layer_of(stack: str) -> str:
    """The layer of one collapsed stack ('root;...;leaf'): its innermost known frame, or
    WAITING when the innermost named frame is a blocking wait."""
    frames = stack.split(';')
    named = next((frame for frame in reversed(frames) if not UNRESOLVED.match(frame)), '')
    if WAITS.match(named):
        return WAITING
    for frame in reversed(frames):
        for layer, pattern in LAYERS:
            if pattern.search(frame):
                return layer
    return OTHER


def summarise(collapsed_path: str) -> dict[str, int]:
    """Samples per layer of a py-spy ``--format raw`` file (lines 'stack count')."""
    samples: dict[str, int] = {}
    with open(collapsed_path, encoding='utf-8', errors='replace') as handle:
        for line in handle:
            stack, _, count = line.rstrip('\n').rpartition(' ')
            if not stack or not count.isdigit():
                continue
            layer = layer_of(stack)
            samples[layer] = samples.get(layer, 0) + int(count)
    return dict(sorted(samples.items(), key=lambda item: -item[1]))


def attach_as_they_start(status_dir: str, attach, timeout_s: float) -> None:
    """``attach(role, pid)`` for each node the moment its pid is in the status directory
    (not once all are up: a short run may step before the last node's profiler attaches)."""
    from rlv_common import status_file
    deadline = time.monotonic() + timeout_s
    attached: set[str] = set()
    while time.monotonic() < deadline and len(attached) < len(ROLES):
        for role in ROLES:
            pid = None if role in attached else (
                status_file.read(status_dir, role) or {}).get('pid')
            if pid:
                attach(role, pid)
                attached.add(role)
        time.sleep(0.02)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='scripts/profile.sh', description=__doc__.split('\n')[0])
    parser.add_argument('--duration', type=float, default=20.0, help='simulated s (default 20)')
    parser.add_argument('--rate', type=float, default=100.0, help='control rate, Hz')
    parser.add_argument('--sample-rate', type=int, default=100, help="py-spy's samples per s")
    parser.add_argument('--out', default=None, help='directory for the stacks and the run '
                                                    '(default profiles/<UTC timestamp>)')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    spy = shutil.which('py-spy') or os.path.join(os.path.dirname(sys.executable), 'py-spy')
    if not os.path.exists(spy):
        print('profile: error: py-spy not found (pinned in requirements.txt; '
              'scripts/bootstrap.sh installs it)', file=sys.stderr)
        return 2
    out = os.path.abspath(args.out or os.path.join(
        'profiles', time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())))
    os.makedirs(out)
    run_dir = os.path.join(out, 'run')
    sil = subprocess.Popen([sys.executable, '-m', 'rlv_sil.sil_command', '--duration',
                            str(args.duration), '--rate', str(args.rate), '--out', run_dir,
                            '--no-report'], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           text=True, stdin=subprocess.DEVNULL)
    spies = {}
    try:
        def attach(role: str, pid: int) -> None:
            spies[role] = subprocess.Popen(
                [spy, 'record', '--pid', str(pid), '--native', '--rate', str(args.sample_rate),
                 '--format', 'raw', '--output', os.path.join(out, f'{role}.txt')],
                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        attach_as_they_start(os.path.join(run_dir, 'status'), attach, 60.0)
        _, stderr = sil.communicate(timeout=3600)
    finally:
        if sil.poll() is None:
            sil.kill()
            sil.communicate()
        for process in spies.values():
            try:
                process.wait(timeout=60)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
    failed = {role: process.stderr.read().strip().splitlines()[-1:]
              for role, process in spies.items()
              if not os.path.exists(os.path.join(out, f'{role}.txt'))}
    if sil.returncode != 0:
        print(f'profile: the run failed: {stderr.strip().splitlines()[-1:]}', file=sys.stderr)
        return 1
    if failed or len(spies) < len(ROLES):
        print(f'profile: py-spy did not profile {sorted(set(ROLES) - set(spies)) or ""} '
              f'{failed or ""} (it needs ptrace: root, or kernel.yama.ptrace_scope 0)',
              file=sys.stderr)
        return 1
    with open(os.path.join(run_dir, 'summary.json'), encoding='utf-8') as handle:
        summary = json.load(handle)
    figures = {'rtf_stepping': summary['timing']['rtf_stepping'],
               'steps': int(round(args.duration * args.rate)) + 1, 'layers': {}}
    for role in ROLES:
        path = os.path.join(out, f'{role}.txt')
        if os.path.exists(path):
            figures['layers'][role] = summarise(path)
    with open(os.path.join(out, 'profile.json'), 'w', encoding='utf-8') as handle:
        json.dump(figures, handle, indent=2)
    print(f"profile: {out} (the profiled run's real-time factor "
          f"{figures['rtf_stepping']:.2f}: sampling pauses each process)")
    for role, layers in figures['layers'].items():
        waiting = layers.get(WAITING, 0)
        busy = sum(layers.values()) - waiting or 1
        print(f'{role}: {busy} samples on CPU ({waiting} more blocked in a wait, left out)')
        for layer, count in layers.items():
            if layer != WAITING:
                print(f'  {100.0 * count / busy:5.1f} %  {layer}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
