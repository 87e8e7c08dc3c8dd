"""The reproduction's figures (PNG), per report section, from the recorded runs."""

from __future__ import annotations

import os

import numpy as np

from rlv_analysis import compare as compare_mod
from rlv_analysis import report_figures as figures_mod
from rlv_analysis.reproduction.claims import end_time, sci
from rlv_analysis.reproduction.plan import (
    LIMIT_TEXT,
    REFERENCE_INERTIA_ERROR,
    SATURATION_VARIANTS,
    limit_text,
)
from rlv_analysis.reproduction.results import RunResult

FIGURE_DPI = 100
CHATTER_ZOOM_S = 1.0              # width of the steady-state zoom of Fig. 2
CHATTER_ZOOM_FROM_S = 5.0         # the zoom starts here (earlier in a shorter run)
SATURATION_FIGURE_S = 6.0         # Fig. 4e: the saturated transient and the return of β̂


def chattering_rows():
    """(y label, values of a run) for the rows of Fig. 2: body rates, then torques."""
    rows = [(f'{sym} [deg/s]', lambda r, i=i: np.degrees(r.record.series.body_rate_radps[:, i]))
            for i, sym in enumerate(figures_mod.RATE_SYMBOLS)]
    rows += [(f'{sym} command [N m]', lambda r, i=i: r.record.series.torque_command_Nm[:, i])
             for i, sym in enumerate(figures_mod.TORQUE_SYMBOLS)]
    return rows


def zoom_limits(ax, values, runs, start: float) -> None:
    """Fit the zoom panel's y range to the zoomed part of both runs."""
    span = np.concatenate([values(r)[(r.record.series.time_s >= start)
                                     & (r.record.series.time_s <= start + CHATTER_ZOOM_S)]
                           for r in runs])
    if span.size:
        pad = 0.1 * (span.max() - span.min() + 1.0)
        ax.set_ylim(span.min() - pad, span.max() + pad)


def plot_chattering(plt, abft: RunResult, bosmc: RunResult):
    """Fig. 2: body rates and commanded torque of ABFTSMC and BOSMC, whole run and a
    1 s zoom in the steady state (where chattering shows)."""
    end = min(end_time(abft), end_time(bosmc))
    start = max(0.0, min(CHATTER_ZOOM_FROM_S, end - 1.5 * CHATTER_ZOOM_S))
    rows = chattering_rows()
    fig, axes = plt.subplots(len(rows), 2, figsize=(12, 12.5), squeeze=False,
                             gridspec_kw={'width_ratios': (2.0, 1)})
    for row, (label, values) in enumerate(rows):
        for col in range(2):
            ax = axes[row, col]
            for run, color, name in ((bosmc, 'C3', 'BOSMC'), (abft, 'C0', 'ABFTSMC')):
                t = run.record.series.time_s
                mask = slice(None) if col == 0 else (t >= start) & (t <= start + CHATTER_ZOOM_S)
                ax.plot(t[mask], values(run)[mask], color=color, linewidth=0.8, label=name)
            ax.grid(True, alpha=0.3)
            ax.set_ylabel(label)
            if col == 1 and row >= 3:
                zoom_limits(ax, values, (abft, bosmc), start)
        axes[row, 0].legend(loc='upper right', fontsize=8)
    axes[0, 0].set_title('whole run', fontsize=10)
    axes[0, 1].set_title(f'steady state, {start:g}–{start + CHATTER_ZOOM_S:g} s', fontsize=10)
    for col in range(2):
        axes[-1, col].set_xlabel('t [s]')
    fig.suptitle('Fig. 2  BOSMC chattering vs ABFTSMC (Case 1 plant, no limit): body rates and '
                 'commanded torque')
    fig.tight_layout()
    return fig


class FigureWriter:
    """Figures of one directory, listed per report section as they are added and drawn
    together by ``draw()`` (``report_figures.run_forked``)."""

    def __init__(self, directory: str):
        self.directory = directory
        self.sections: dict[str, list[tuple[str, str]]] = {}
        self.queue = figures_mod.FigureQueue()
        os.makedirs(directory, exist_ok=True)
        for name in os.listdir(directory):        # no stale figures from an earlier layout
            if name.endswith('.png'):
                os.remove(os.path.join(directory, name))

    def add(self, section: str, name: str, caption: str, plot, *args) -> None:
        self.queue.add(_save, plot, os.path.join(self.directory, name), args)
        self.sections.setdefault(section, []).append((name, caption))

    def compare(self, section: str, name: str, caption: str, members, labels) -> None:
        self.queue.add(_compare, [r.record for r in members], labels,
                       os.path.join(self.directory, name))
        self.sections.setdefault(section, []).append((name, caption))

    def draw(self) -> None:
        self.queue.draw()


def _save(plt, plot, path: str, args) -> None:
    fig = plot(plt, *args)
    try:
        fig.savefig(path, dpi=FIGURE_DPI)
    finally:
        plt.close(fig)


def _compare(_plt, records, labels, path: str) -> None:
    compare_mod.plot_comparison(records, labels, path)


def case1_figures(out: FigureWriter, c1: RunResult) -> None:
    out.add('case1', 'fig1a_case1_attitude.png', 'Fig. 1a  Case 1 (ABFTSMC, no limit): '
            'attitude vs command', figures_mod.plot_attitude, c1.record)
    out.add('case1', 'fig1b_case1_rates.png', 'Fig. 1b  Case 1: body rates vs rate command ω_c',
            figures_mod.plot_rates, c1.record)
    out.add('case1', 'fig1c_case1_torque.png', 'Fig. 1c  Case 1: control torque (no limit; '
            f'peaks far above {LIMIT_TEXT} N m)', figures_mod.plot_torque, c1.record)


def bosmc_figures(out: FigureWriter, c1: RunResult, bo: RunResult) -> None:
    out.add('bosmc', 'fig2a_bosmc_chattering.png', 'Fig. 2a  BOSMC vs ABFTSMC: body rates and '
            'commanded torque, with a steady-state zoom', plot_chattering, c1, bo)
    out.compare('bosmc', 'fig2b_bosmc_vs_abftsmc.png', 'Fig. 2b  BOSMC vs ABFTSMC: '
                'tracking error and commanded torque', [c1, bo], ['ABFTSMC', 'BOSMC'])


def case1c_figures(out: FigureWriter, c1c: RunResult, gains: list[RunResult]) -> None:
    out.add('case1c', 'fig3a_case1c_attitude.png', 'Fig. 3a  Case 1c (ABFTSMC, limit by '
            'clipping): attitude vs command', figures_mod.plot_attitude, c1c.record)
    out.add('case1c', 'fig3b_case1c_torque.png', 'Fig. 3b  Case 1c: commanded vs applied '
            f'torque (clipped at {LIMIT_TEXT} N m)', figures_mod.plot_torque, c1c.record)
    if gains:
        out.compare('case1c', 'fig3c_case1c_gains.png', f'Fig. 3c  Case 1c for {len(gains)} '
                    'outer gain sets λ11/λ12 on α and σ', gains,
                    [f'λ11/λ12 = {r.spec.value[0]:g}/{r.spec.value[1]:g}' for r in gains])


def case2_figures(out: FigureWriter, c2: RunResult, c1: RunResult | None) -> None:
    out.add('case2', 'fig4a_case2_attitude.png', f'Fig. 4a  Case 2 (CABFTSMC, {LIMIT_TEXT} N m '
            'limit): attitude vs command', figures_mod.plot_attitude, c2.record)
    out.add('case2', 'fig4b_case2_rates.png', 'Fig. 4b  Case 2: body rates vs rate command ω_c',
            figures_mod.plot_rates, c2.record)
    out.add('case2', 'fig4c_case2_torque.png', 'Fig. 4c  Case 2: commanded vs applied torque, '
            'with the limit', figures_mod.plot_torque, c2.record)
    if c1:
        out.compare('case2', 'fig4d_case2_vs_case1.png', 'Fig. 4d  Case 2 vs Case 1: '
                    'tracking error and commanded torque', [c1, c2],
                    ['Case 1 ABFTSMC, no limit', f'Case 2 CABFTSMC, {LIMIT_TEXT} N m'])


def plot_saturation_degree(plt, runs: list[RunResult], labels: list[str]):
    """beta_hat (the estimate of 1/theta_min) of each run, above the saturation degree
    1/theta_min = max_i |u_i| / u_max of the first run's command (1 while unsaturated)."""
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for index, (run, label) in enumerate(zip(runs, labels)):
        estimates = run.record.extras.get('adaptive_estimates')
        if estimates is not None:
            axes[0].plot(run.record.series.time_s, estimates[:, 2], color=f'C{index}',
                         label=label)
    first = runs[0].record
    theta = first.extras.get('saturation_degree')
    if theta is not None:
        axes[1].plot(first.series.time_s, 1.0 / np.nanmin(theta, axis=1), color='k',
                     label=f'1/ϑ_min of {labels[0]}')
    axes[0].set_ylabel('β̂ (estimate of 1/ϑ_min)')
    axes[1].set_ylabel('1/ϑ_min = max |u_i| / u_max')
    axes[1].set_yscale('log')
    axes[1].set_xlabel('t [s]')
    axes[1].set_xlim(0.0, SATURATION_FIGURE_S)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle('Saturation-degree estimate β̂ of CABFTSMC, Case 2: rises while the '
                 'actuator saturates, returns to 1 after')
    fig.tight_layout()
    return fig


def saturation_figures(out: FigureWriter, c2: RunResult, variants: list[RunResult]) -> None:
    members = variants or [c2]
    labels = [SATURATION_VARIANTS[r.spec.value][0] if r.spec.group == 'saturation'
              else 'shipped CABFTSMC' for r in members]
    out.add('case2', 'fig4e_saturation_degree.png', 'Fig. 4e  Case 2: the '
            'saturation-degree estimate β̂ and the saturation degree of the command',
            plot_saturation_degree, members, labels)


def long_figures(out: FigureWriter, lg: RunResult) -> None:
    out.add('long', 'fig5a_long_attitude.png', 'Fig. 5a  Case 2 on the long profile: attitude '
            'vs command', figures_mod.plot_attitude, lg.record)
    out.add('long', 'fig5b_long_error.png', 'Fig. 5b  Long profile: tracking error with the '
            'settling band and tracking bound', figures_mod.plot_error, lg.record)
    out.add('long', 'fig5c_long_torque.png', 'Fig. 5c  Long profile: commanded vs applied torque',
            figures_mod.plot_torque, lg.record)


def limit_label(run: RunResult) -> str:
    if run.spec.mismatched:
        return (f'plant {limit_text(run.spec.value)} N m, law designs for '
                f'{limit_text(run.spec.law_torque_limit_Nm)}')
    return f'limit {sci(run.spec.value)} N m'


def sweep_figures(out: FigureWriter, sweeps: dict[str, list[RunResult]]) -> None:
    if sweeps.get('limit'):
        members = sweeps['limit']
        out.compare('sweep', 'fig6a_sweep_limit.png', 'Fig. 6a  Case 2 sensitivity to the '
                    f'torque limit (inertia error {REFERENCE_INERTIA_ERROR:+.0%})', members,
                    [limit_label(r) for r in members])
    if sweeps.get('inertia'):
        members = sweeps['inertia']
        out.compare('sweep', 'fig6b_sweep_inertia.png', 'Fig. 6b  Case 2 sensitivity to the '
                    f'inertia error (limit {LIMIT_TEXT} N m)', members,
                    [f'ΔJ = {r.spec.value:+.0%} J0' for r in members])


def write_figures(runs: dict[str, RunResult], sweeps: dict[str, list[RunResult]],
                  directory: str) -> dict[str, list[tuple[str, str]]]:
    """Figure files per section, as (file name, caption)."""
    out = FigureWriter(directory)
    c1, bo, c1c, c2, lg = (runs.get(k) for k in
                           ('case1', 'case1_bosmc', 'case1c', 'case2', 'case2_long'))
    if c1:
        case1_figures(out, c1)
    if c1 and bo:
        bosmc_figures(out, c1, bo)
    if c1c:
        case1c_figures(out, c1c, sweeps.get('gains') or [])
    if c2:
        case2_figures(out, c2, c1)
        saturation_figures(out, c2, sweeps.get('saturation') or [])
    if lg:
        long_figures(out, lg)
    sweep_figures(out, sweeps)
    out.draw()
    return out.sections
