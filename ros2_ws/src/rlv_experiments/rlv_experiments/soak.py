"""``scripts/soak.sh``: one long lockstep run that must stay flat (docs/reliability.md).

While the graph flies (``rlv_sil.engines``, the graph engine), every plant progress report
(each simulated second) samples: each node's resident memory (``VmRSS`` of
its process), the recorder's queue depth, the plant's stepping wall time and
the MCAP file size. The queue depth is the plant's steps ahead of the
recorder's last acknowledgement (``recorder_lag_steps`` in the plant's status
file): what the recorder has been sent and not yet confirmed; flow control
bounds it by ``recorder_window_steps``. After the run the slopes are fitted
over the samples after the warm-up (the first minute, at most half the run)
and each target is judged:

- RSS growth of every node after the warm-up < 5 % (of the fitted line);
- step time flat: the CPU time one step costs the four processes (``/proc/PID/stat``)
  changes by < 25 % along the fitted line: the work per step, what a leak or a growing
  structure would raise. The per-step wall time is reported beside it with a machine
  probe (a fixed pure-Python workload timed at each sample): on a shared machine the
  wall time follows the neighbours' load (a 30 min soak here saw 1.4-3.3 ms per step
  come and go), the CPU time much less;
- zero loss: recorded = published on every counted topic, no peer lost,
  queue depth never above the window;
- MCAP size linear in simulated time: R^2 >= 0.99 and the growth rate of the
  second half within 10 % of the first half's.

Exit code 0 when every target is met, 1 otherwise, 2 on bad options.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from rlv_sil import engines
from rlv_sil import scenario as scenarios

RSS_GROWTH_MAX = 0.05
STEP_TIME_CHANGE_MAX = 0.25
SIZE_R2_MIN = 0.99
SIZE_RATE_CHANGE_MAX = 0.10
WARMUP_S = 60.0
ROLES = ('plant', 'guidance', 'controller', 'recorder')


def cpu_s(pid: int) -> float | None:
    """User + system CPU seconds of a live process (``/proc/PID/stat``), None once it ended."""
    try:
        with open(f'/proc/{pid}/stat', encoding='ascii') as handle:
            fields = handle.read().rsplit(')', 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def probe_ms() -> float:
    """Wall time of a fixed pure-Python workload: how fast the machine runs us now."""
    started = time.perf_counter()
    total = 0
    for value in range(20_000):
        total += value * value
    return (time.perf_counter() - started) * 1e3


def rss_kib(pid: int) -> int | None:
    """Resident set size of a live process (``/proc/PID/status``), None once it ended."""
    try:
        with open(f'/proc/{pid}/status', encoding='ascii') as handle:
            for line in handle:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


class Sampler:
    """Collects one sample per plant progress report (``rlv_sil.engines.RunOptions`` hooks)."""

    def __init__(self, run_dir: str):
        self.run_dir = run_dir
        self.pids: dict[str, int] = {}
        self.samples: list[dict] = []

    def on_nodes(self, pids: dict[str, int]) -> None:
        self.pids = dict(pids)

    def on_progress(self, plant_status: dict) -> None:
        if 'stepping_wall_s' not in plant_status:
            return
        from rlv_recording.run_layout import RunDataError, find_mcap
        try:
            mcap_bytes = os.path.getsize(find_mcap(self.run_dir))
        except (RunDataError, OSError):
            mcap_bytes = None
        self.samples.append({
            'sim_s': plant_status['sim_time_s'],
            'stepping_wall_s': plant_status['stepping_wall_s'],
            'recorder_lag_steps': plant_status.get('recorder_lag_steps'),
            'mcap_bytes': mcap_bytes,
            'rss_kib': {role: rss_kib(pid) for role, pid in self.pids.items()},
            'cpu_s': {role: cpu_s(pid) for role, pid in self.pids.items()},
            'probe_ms': probe_ms(),
        })


def linear_fit(x, y) -> tuple[float, float, float]:
    """Least-squares line: (slope, intercept, R^2); R^2 is 1 for a constant series."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    slope, intercept = np.polyfit(x, y, 1)
    residual = np.sum((y - (slope * x + intercept)) ** 2)
    spread = np.sum((y - y.mean()) ** 2)
    return float(slope), float(intercept), 1.0 if spread == 0 else float(1 - residual / spread)


def fitted_change(x, y) -> float:
    """Change of the fitted line from the first to the last x, relative to its start."""
    slope, intercept, _ = linear_fit(x, y)
    start = slope * x[0] + intercept
    return slope * (x[-1] - x[0]) / start if start else float('inf')


def step_times_ms(sim_s, stepping_wall_s, period_s: float):
    """Mean wall time per step between consecutive samples: (sim time at mid-interval, ms)."""
    sim_s, wall_s = np.asarray(sim_s, float), np.asarray(stepping_wall_s, float)
    steps = np.diff(sim_s) / period_s
    keep = steps > 0
    return (0.5 * (sim_s[1:] + sim_s[:-1]))[keep], (np.diff(wall_s)[keep] / steps[keep] * 1e3)


def evaluate(samples: list[dict], counts: dict[str, tuple[int, int]], period_s: float,
             window_steps: int, peers_lost: int, warmup_s: float = WARMUP_S) -> dict:
    """The soak's figures and its pass/fail per target (pure: tested on synthetic series)."""
    if len(samples) < 6:
        raise ValueError(f'{len(samples)} samples: too few to fit slopes (run longer)')
    sim = np.array([s['sim_s'] for s in samples])
    warmup = min(warmup_s, sim[-1] / 2)
    figures, targets = {'warmup_s': warmup, 'samples': len(samples)}, {}
    growth = {}
    for role in ROLES:
        rss = [(t, s['rss_kib'].get(role)) for t, s in zip(sim, samples) if t >= warmup]
        rss = [(t, v) for t, v in rss if v is not None]
        if len(rss) >= 3:
            x, y = zip(*rss)
            growth[role] = float(fitted_change(np.array(x), np.array(y)))
            figures[f'rss_{role}_kib_start_end'] = (y[0], y[-1])
            figures[f'rss_{role}_slope_kib_per_min'] = linear_fit(x, y)[0] * 60
    figures['rss_growth_after_warmup'] = growth
    targets['rss_growth_lt_5pct'] = bool(growth) and all(g < RSS_GROWTH_MAX
                                                         for g in growth.values())
    mid, step_ms = step_times_ms(sim, [s['stepping_wall_s'] for s in samples], period_s)
    step_late = mid >= warmup
    figures['step_wall_ms_mean'] = float(np.mean(step_ms[step_late]))
    figures['step_wall_ms_slope_per_min'] = linear_fit(mid[step_late], step_ms[step_late])[0] * 60
    figures['step_wall_change'] = float(fitted_change(mid[step_late], step_ms[step_late]))
    probe = np.array([s.get('probe_ms', np.nan) for s in samples], float)
    if np.all(np.isfinite(probe)):
        late = sim >= warmup
        figures['probe_ms_mean'] = float(np.mean(probe[late]))
        figures['probe_change'] = float(fitted_change(sim[late], probe[late]))
    graph_cpu = [sum(s['cpu_s'].values()) if s.get('cpu_s') and None not in
                 s['cpu_s'].values() else None for s in samples]
    timed = [(t, c) for t, c in zip(sim, graph_cpu) if c is not None]
    if len(timed) >= 6:
        cpu_mid, cpu_ms = step_times_ms(*zip(*timed), period_s)
        late = cpu_mid >= warmup
        # CPU seconds tick in 1/CLK_TCK: a window of a few samples averages the ticks out.
        figures['step_cpu_ms_mean'] = float(np.mean(cpu_ms[late]))
        figures['step_cpu_ms_slope_per_min'] = linear_fit(cpu_mid[late], cpu_ms[late])[0] * 60
        figures['step_cpu_change'] = float(fitted_change(cpu_mid[late], cpu_ms[late]))
        targets['step_time_flat'] = bool(abs(figures['step_cpu_change']) < STEP_TIME_CHANGE_MAX)
    else:
        targets['step_time_flat'] = False
    lags = [s['recorder_lag_steps'] for s in samples if s['recorder_lag_steps'] is not None]
    figures['recorder_queue_steps_max'] = int(max(lags)) if lags else None
    figures['recorder_queue_steps_mean'] = float(np.mean(lags)) if lags else None
    lost = {topic: published - recorded for topic, (published, recorded) in counts.items()
            if published != recorded}
    figures['published'] = sum(published for published, _ in counts.values())
    figures['recorded'] = sum(recorded for _, recorded in counts.values())
    figures['topics_with_loss'] = lost
    targets['zero_loss'] = bool(bool(counts) and not lost and peers_lost == 0
                            and bool(lags) and max(lags) <= window_steps)
    sized = [(t, s['mcap_bytes']) for t, s in zip(sim, samples)
             if t >= warmup and s['mcap_bytes'] is not None]
    if len(sized) >= 6:
        x, y = (np.array(v, float) for v in zip(*sized))
        slope, _, r2 = linear_fit(x, y)
        half = len(x) // 2
        first, second = linear_fit(x[:half], y[:half])[0], linear_fit(x[half:], y[half:])[0]
        figures['mcap_bytes_per_sim_s'] = slope
        figures['mcap_r2'] = r2
        figures['mcap_rate_change'] = float(second / first - 1) if first else float('inf')
        targets['mcap_size_linear'] = bool(r2 >= SIZE_R2_MIN and
                                           abs(figures['mcap_rate_change']) <=
                                           SIZE_RATE_CHANGE_MAX)
    else:
        targets['mcap_size_linear'] = False
    return {'figures': figures, 'targets': targets}


def format_result(result: dict) -> str:
    figures, lines = result['figures'], []
    for role, growth in figures['rss_growth_after_warmup'].items():
        start, end = figures[f'rss_{role}_kib_start_end']
        lines.append(f'RSS {role:10s} {start / 1024:7.1f} -> {end / 1024:7.1f} MiB, '
                     f'growth {growth * 100:+.2f} % after {figures["warmup_s"]:g} s, slope '
                     f'{figures[f"rss_{role}_slope_kib_per_min"]:+.1f} KiB/min')
    if 'step_cpu_ms_mean' in figures:
        lines.append(f'step CPU time (4 processes) {figures["step_cpu_ms_mean"]:.3f} ms mean, '
                     f'slope {figures["step_cpu_ms_slope_per_min"] * 1e3:+.2f} us/min, change '
                     f'over the run {figures["step_cpu_change"] * 100:+.1f} %')
    lines.append(f'step wall time {figures["step_wall_ms_mean"]:.3f} ms mean, slope '
                 f'{figures["step_wall_ms_slope_per_min"] * 1e3:+.2f} us/min, change over the '
                 f'run {figures["step_wall_change"] * 100:+.1f} %'
                 + (f' (machine probe {figures["probe_ms_mean"]:.3f} ms, change '
                    f'{figures["probe_change"] * 100:+.1f} %)' if 'probe_ms_mean' in figures
                    else ''))
    lines.append(f'recorder queue (steps ahead of its ack) max '
                 f'{figures["recorder_queue_steps_max"]}'
                 f', mean {figures["recorder_queue_steps_mean"]:.1f}')
    lines.append(f'recorded / published {figures["recorded"]} / {figures["published"]}'
                 + ('' if not figures['topics_with_loss']
                    else ' loss ' + str(figures['topics_with_loss'])))
    if 'mcap_r2' in figures:
        lines.append(f'MCAP {figures["mcap_bytes_per_sim_s"] / 1024:.1f} KiB per simulated s, '
                     f'R^2 {figures["mcap_r2"]:.5f}, rate change 2nd vs 1st half '
                     f'{figures["mcap_rate_change"] * 100:+.2f} %')
    lines.append('targets: ' + ', '.join(f'{name} {"met" if ok else "NOT met"}'
                                         for name, ok in result['targets'].items()))
    return '\n'.join(lines)


def soak(minutes: float, rate_hz: float, run_dir: str, scenario_name: str = 'case2',
         warmup_s: float = WARMUP_S, log=print) -> dict:
    """Fly the soak into ``run_dir``; return its result (figures, targets, run outcome)."""
    from rlv_analysis.run_data import published_and_recorded
    scenario = scenarios.apply_overrides(scenarios.load_scenario(scenario_name),
                                         duration_s=minutes * 60.0, rate_hz=rate_hz)
    sampler = Sampler(run_dir)
    outcome = engines.fly_scenario(scenario, run_dir, report=False, on_nodes=sampler.on_nodes,
                                   on_progress=sampler.on_progress,
                                   log=lambda line: log(f'soak: {line}'))
    plant_values = outcome.settings.nodes['plant']
    counters = (outcome.summary or {}).get('plant_counters', {})
    counts = published_and_recorded(run_dir) if outcome.summary else {}
    try:
        result = evaluate(sampler.samples, counts, 1.0 / rate_hz,
                          int(plant_values['recorder_window_steps']),
                          int(counters.get('peers_lost', 0)), warmup_s)
    except ValueError as error:
        result = {'figures': {'error': str(error)}, 'targets': {'evaluated': False}}
    result['run'] = {'dir': run_dir, 'failure': outcome.failure, 'wall_s': outcome.wall_s,
                     'minutes_simulated': minutes, 'rate_hz': rate_hz}
    result['targets']['run_completed'] = outcome.failure is None
    text = json.dumps({**result, 'samples': sampler.samples}, indent=1, allow_nan=True)
    with open(os.path.join(run_dir, 'soak.json'), 'w', encoding='utf-8') as handle:
        handle.write(text)
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='scripts/soak.sh', description=__doc__.split('\n')[0])
    parser.add_argument('--minutes', type=float, default=30.0,
                        help='simulated minutes (default 30)')
    parser.add_argument('--rate', type=float, default=100.0, metavar='HZ',
                        help='control rate in Hz (default 100; 1000 for the 1 kHz variant)')
    parser.add_argument('--scenario', default='case2', help='scenario name or file (case2)')
    parser.add_argument('--warmup', type=float, default=WARMUP_S, metavar='S',
                        help='simulated seconds before the slopes are fitted (default 60; at '
                             'most half the run)')
    parser.add_argument('--out', metavar='DIR', help='run directory (default runs/soak-<UTC>)')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if not args.minutes > 0 or not args.rate > 0:
        parser.error('--minutes and --rate must be positive')
    run_dir = args.out or engines.default_run_dir('soak')
    result = engines.or_usage_error('soak', lambda: soak(args.minutes, args.rate, run_dir,
                                                 args.scenario, args.warmup))
    print(f'soak: {args.minutes:g} simulated min at {args.rate:g} Hz in '
          f'{result["run"]["wall_s"]:.0f} s wall -> {run_dir}')
    if result['run']['failure']:
        print(f'soak: run failed: {result["run"]["failure"]}')
    print(result['figures'].get('error') or format_result(result))
    return 0 if all(result['targets'].values()) else 1


if __name__ == '__main__':
    sys.exit(main())
