"""Figures of one recorded run, laid out like Figure 1 of Wang, Zong, Tian (2014).

Each signal over the whole run beside a zoom on the first seconds of the transient;
:func:`write_figures` writes them as PNG files for :mod:`rlv_analysis.report`
(no ROS graph; matplotlib with the Agg backend).
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import signal
import threading
from typing import TYPE_CHECKING

import numpy as np

from rlv_analysis import metrics as metrics_mod
from rlv_analysis.metrics import AXES, CHANNELS

if TYPE_CHECKING:
    from rlv_analysis.run_record import RunRecord

ZOOM_S = 4.0                 # the transient panel: the first seconds of the run
FIGURE_DPI = 110
CHANNEL_SYMBOLS = {'alpha': 'α', 'beta': 'β', 'sigma': 'σ'}
RATE_SYMBOLS = ('p', 'q', 'r')
TORQUE_SYMBOLS = ('L', 'M', 'N')


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _zoom_mask(time_s: np.ndarray) -> np.ndarray:
    return time_s <= time_s[0] + ZOOM_S


def _paired_figure(plt, time_s, rows, title, ylabel_unit, limits=None):
    """Rows of (name, [(values, style kwargs), ...]); left: whole run, right: zoom."""
    fig, axes = plt.subplots(len(rows), 2, figsize=(12, 2.6 * len(rows) + 0.6), squeeze=False,
                             gridspec_kw={'width_ratios': (2.2, 1)})
    zoom = _zoom_mask(time_s)
    for row, (name, curves) in enumerate(rows):
        for col, mask in enumerate((slice(None), zoom)):
            ax = axes[row, col]
            for values, style in curves:
                ax.plot(time_s[mask], values[mask], **style)
            if limits is not None and limits[row] is not None:
                for value in limits[row]:
                    ax.axhline(value, color='k', linestyle='--', linewidth=0.9,
                               label='limit' if value == limits[row][0] else None)
            ax.set_ylabel(f'{name} [{ylabel_unit}]')
            ax.grid(True, alpha=0.3)
            if row == len(rows) - 1:
                ax.set_xlabel('t [s]')
            if row == 0:
                ax.set_title('whole run' if col == 0 else f'transient (first {ZOOM_S:g} s)',
                             fontsize=10)
        axes[row, 0].legend(loc='upper right', fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def _measured_curve(run: RunRecord, key: str, axis: int):
    """What the controller saw of a signal (a sensor model was on), as a faint curve."""
    measured = run.extras.get(key)
    if measured is None:
        return []
    return [(np.degrees(measured[:, axis]), {'color': 'C7', 'linewidth': 0.6, 'alpha': 0.7,
                                             'label': 'measured'})]


def plot_attitude(plt, run: RunRecord):
    s = run.series
    rows = [(CHANNEL_SYMBOLS[name],
             [*_measured_curve(run, 'measured_attitude', i),
              (np.degrees(s.attitude_rad[:, i]), {'color': 'C0', 'label': CHANNEL_SYMBOLS[name]}),
              (np.degrees(s.command_rad[:, i]),
               {'color': 'C3', 'linestyle': '--',
                'label': f'{CHANNEL_SYMBOLS[name]}c (command)'})])
            for i, name in enumerate(CHANNELS)]
    truth = ' (true; measured in grey)' if run.extras.get('measured_attitude') is not None else ''
    return _paired_figure(plt, s.time_s, rows,
                          f'(a) attitude{truth} vs command: {run.settings.label}', 'deg')


def plot_rates(plt, run: RunRecord):
    s = run.series
    command = run.extras.get('rate_command')
    rows = []
    for i, name in enumerate(RATE_SYMBOLS):
        curves = [*_measured_curve(run, 'measured_body_rate', i),
                  (np.degrees(s.body_rate_radps[:, i]), {'color': 'C0', 'label': name})]
        if command is not None:
            curves.append((np.degrees(command[:, i]), {'color': 'C3', 'linestyle': '--',
                                                        'label': f'ω_c,{name} (rate command)'}))
        rows.append((name, curves))
    title = f'(b) body rates vs rate command ω_c: {run.settings.label}'
    if command is None:
        title += ' (no rate command recorded)'
    return _paired_figure(plt, s.time_s, rows, title, 'deg/s')


def plot_torque(plt, run: RunRecord):
    s = run.series
    upper, lower = run.settings.torque_limits.upper_Nm, run.settings.torque_limits.lower_Nm
    rows = [(f'{symbol} ({axis})',
             [(s.torque_command_Nm[:, i], {'color': 'C0', 'label': 'command'}),
              (s.applied_torque_Nm[:, i], {'color': 'C2', 'linestyle': '--', 'label': 'applied'})])
            for i, (symbol, axis) in enumerate(zip(TORQUE_SYMBOLS, AXES))]
    limits = None if upper is None else [(upper[i], lower[i]) for i in range(3)]
    limit_text = 'no limit' if upper is None else f'limit {run.settings.torque_limits.text} dashed'
    return _paired_figure(plt, s.time_s, rows,
                          f'(c) control torque, commanded and applied ({limit_text}): '
                          f'{run.settings.label}', 'N m', limits)


def plot_error(plt, run: RunRecord):
    s = run.series
    error = np.degrees(s.attitude_rad - s.command_rad)
    channels = run.metrics['channels']
    band, bound = metrics_mod.SETTLING_BAND_DEG, metrics_mod.TRACKING_BOUND_DEG
    start = metrics_mod.TRACKING_START_S
    fig, axes = plt.subplots(3, 2, figsize=(12, 8.4), squeeze=False,
                             gridspec_kw={'width_ratios': (2.2, 1)})
    late = s.time_s >= start
    for i, name in enumerate(CHANNELS):
        settle = channels[name]['settling_time_s']
        for col, mask in enumerate((slice(None), late)):
            ax = axes[i, col]
            if col == 1 and not late.any():
                ax.text(0.5, 0.5, f'run shorter than {start:g} s', ha='center',
                        transform=ax.transAxes)
                continue
            ax.plot(s.time_s[mask], error[mask, i], color='C0', label=f'e_{CHANNEL_SYMBOLS[name]}')
            ax.axhspan(-band, band, color='C2', alpha=0.15, label=f'±{band:g}° settling band')
            if col == 1:
                for value in (bound, -bound):
                    ax.axhline(value, color='C3', linestyle='--', linewidth=0.9,
                               label=f'±{bound:g}° tracking bound' if value > 0 else None)
            if settle is not None and col == 0:
                ax.axvline(settle, color='k', linestyle=':', linewidth=1.0,
                           label=f'settled {settle:.2f} s')
            ax.set_ylabel(f'e_{CHANNEL_SYMBOLS[name]} [deg]')
            ax.grid(True, alpha=0.3)
            if i == 0:
                ax.set_title('whole run' if col == 0 else f'from {start:g} s', fontsize=10)
            if i == 2:
                ax.set_xlabel('t [s]')
            ax.legend(loc='best', fontsize=7)
    fig.suptitle(f'tracking error (attitude - command): {run.settings.label}')
    fig.tight_layout()
    return fig


def plot_disturbance(plt, run: RunRecord):
    s = run.series
    disturbance = run.extras.get('disturbance')
    fig, ax = plt.subplots(1, 1, figsize=(12, 3.6))
    if disturbance is None:
        ax.text(0.5, 0.5, 'no disturbance torque recorded', ha='center', transform=ax.transAxes)
    else:
        for i, (symbol, axis) in enumerate(zip(TORQUE_SYMBOLS, AXES)):
            ax.plot(s.time_s, disturbance[:, i], color=f'C{i}', label=f'd_{symbol} ({axis})')
        ax.legend(loc='upper right', fontsize=8)
    ax.set_xlabel('t [s]')
    ax.set_ylabel('disturbance torque [N m]')
    ax.grid(True, alpha=0.3)
    fig.suptitle(f'injected disturbance torque: {run.settings.label}')
    fig.tight_layout()
    return fig


def plot_controller(plt, run: RunRecord):
    keys = [k for k in ('s1', 's2', 'adaptive_estimates', 'saturation_degree')
            if run.extras.get(k) is not None]
    if not keys:
        return None
    s = run.series
    fig, axes = plt.subplots(len(keys), 1, figsize=(12, 2.4 * len(keys) + 0.6), squeeze=False)
    for row, key in enumerate(keys):
        ax = axes[row, 0]
        for i in range(3):
            ax.plot(s.time_s, run.extras[key][:, i], color=f'C{i}', label=f'{key}[{"xyz"[i]}]')
        ax.set_ylabel(key)
        ax.grid(True, alpha=0.3)
        ax.legend(loc='upper right', fontsize=7)
    axes[-1, 0].set_xlabel('t [s]')
    fig.suptitle(f'controller internals (law-specific units): {run.settings.label}')
    fig.tight_layout()
    return fig


FIGURES = (
    ('attitude.png', 'Attitude α, β, σ vs guidance command', plot_attitude),
    ('body_rates.png', 'Body rates p, q, r vs rate command ω_c', plot_rates),
    ('torque.png', 'Torque commanded vs applied, with the limit', plot_torque),
    ('tracking_error.png', 'Tracking error with settling band and tracking bound', plot_error),
    ('disturbance.png', 'Injected disturbance torque', plot_disturbance),
    ('controller.png', 'Controller internals: s1, s2, adaptive estimates, saturation degree',
     plot_controller),
)


def write_figures(run: RunRecord, directory: str, workers: int | None = None
                  ) -> list[tuple[str, str]]:
    """PNG files written, as (file name, caption), in FIGURES order; drawn on ``workers``
    forked processes (``run_forked``)."""
    os.makedirs(directory, exist_ok=True)
    results = run_forked([functools.partial(_render, run, directory, index)
                          for index in range(len(FIGURES))], workers)
    return [result for result in results if result is not None]


def _render(run: RunRecord, directory: str, index: int) -> tuple[str, str] | None:
    name, caption, plot = FIGURES[index]
    plt = pyplot()
    fig = plot(plt, run)
    if fig is None:
        return None
    try:
        fig.savefig(os.path.join(directory, name), dpi=FIGURE_DPI)
    finally:
        plt.close(fig)
    return name, caption


def run_forked(jobs: list, workers: int | None = None) -> list:
    """``[job() for job in jobs]``, the jobs shared among ``workers`` processes (default one
    per core): drawing a figure is pure CPU in one thread. Forked workers inherit the loaded
    data and matplotlib, and only the results are pickled. While other threads live (a
    Dask client's), a fork would copy only the calling thread and any lock another one
    holds, so the workers come from a fork server instead and the jobs are pickled to them.
    One by one for one worker or job, or where neither start method exists."""
    workers = min(len(jobs), workers or os.cpu_count() or 1)
    methods = multiprocessing.get_all_start_methods()
    method = 'fork' if threading.active_count() == 1 else 'forkserver'
    if workers <= 1 or method not in methods:
        return [job() for job in jobs]
    if method == 'forkserver':
        context = multiprocessing.get_context('forkserver')
        context.set_forkserver_preload(['matplotlib.pyplot', __name__])
        with context.Pool(workers, _quiet_worker) as pool:
            return pool.map(_call, jobs, chunksize=1)
    # Load the fonts and the renderer once here, not once per forked worker.
    plt = pyplot()
    warm_up = plt.figure(figsize=(1, 1))
    warm_up.text(0.5, 0.5, 'α [°] 0.1')
    warm_up.canvas.draw()
    plt.close(warm_up)
    global _JOBS
    _JOBS = jobs
    try:
        with multiprocessing.get_context('fork').Pool(workers, _quiet_worker) as pool:
            return pool.map(_run_job, range(len(jobs)), chunksize=1)
    finally:
        _JOBS = None


def _call(job):
    return job()


_JOBS = None    # the jobs of run_forked while it runs: what its forked workers see


def _run_job(index: int):
    return _JOBS[index]()


def _quiet_worker() -> None:
    """A forked worker does not inherit its parent's signal handlers: Ctrl-C is the
    parent's to handle, and the pool's SIGTERM at its end must not print a traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


class FigureQueue:
    """A report's figures, queued while its text is composed and drawn together by
    ``draw()`` (``run_forked``). Each is ``plot(plt, *args)``, which writes its own file."""

    def __init__(self):
        self.jobs = []

    def add(self, plot, *args) -> None:
        self.jobs.append(functools.partial(_draw, plot, args))

    def draw(self, workers: int | None = None) -> None:
        jobs, self.jobs = self.jobs, []
        run_forked(jobs, workers)


def _draw(plot, args) -> None:
    plot(pyplot(), *args)
