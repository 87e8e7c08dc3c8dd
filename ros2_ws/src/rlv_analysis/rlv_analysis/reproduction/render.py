"""The reproduction report: OUT/README.md (tables, figures) and OUT/results.json.

Every measured number is computed from the recordings (:mod:`.claims`); only the
paper's own figures are constants.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import platform
import subprocess
from dataclasses import dataclass

import numpy as np

from rlv_analysis import metrics as metrics_mod
from rlv_analysis import report as report_mod
from rlv_analysis.metrics import AXES
from rlv_analysis.report_figures import RATE_SYMBOLS
from rlv_analysis.reproduction import condition_rows
from rlv_analysis.reproduction import conditions as conditions_mod
from rlv_analysis.reproduction.claims import (
    DIVERGED_ERROR_DEG,
    LOSS_CHECK_FROM_S,
    STEADY_FROM_S,
    aborted,
    beta_hat_trajectory,
    cell,
    channel_settling,
    chattering,
    claims_table,
    end_time,
    f2,
    last_saturated,
    max_error_from,
    oscillation_percent,
    peak_applied,
    peak_command,
    quiet_error,
    rate_tracking,
    sci,
    triple,
    worst,
)
from rlv_analysis.reproduction.plan import (
    LIMIT_TEXT,
    REFERENCE_INERTIA_ERROR,
    SATURATION_VARIANTS,
    limit_text,
)
from rlv_analysis.reproduction.results import RunResult
from rlv_analysis.run_data import series_digest

DESIGN_REFERENCE = 'docs/design.md §5 (Reference scenario)'
CASE_SECTIONS = (('case1', 'Case 1: ABFTSMC without torque limit', 'case1'),
                 ('bosmc', 'Case 1: BOSMC chattering (vs ABFTSMC)', 'case1_bosmc'),
                 ('case1c', 'Case 1c: ABFTSMC with the limit applied by clipping', 'case1c'),
                 ('case2', 'Case 2: CABFTSMC with the limit', 'case2'),
                 ('long', 'Case 2 on the long profile (several bank reversals)', 'case2_long'),
                 ('paper_case1', 'Case 1, paper preset: ABFTSMC as the seed writes it',
                  'paper_case1'),
                 ('paper_case1c', 'Case 1c, paper preset', 'paper_case1c'),
                 ('paper_case2', 'Case 2, paper preset: CABFTSMC as the seed writes it',
                  'paper_case2'),
                 ('paper_long', 'Case 2 on the long profile, paper preset', 'paper_case2_long'))


@dataclass
class Report:
    """Everything the report is written from."""
    argv: list
    quick: bool
    engine: str            # rlv_sil.engines.ENGINES: how every run was flown
    out_dir: str
    work_dir: str
    results: list          # RunResult, in the order they were recorded
    runs: dict             # case key -> RunResult
    sweeps: dict           # group -> [RunResult]
    claims: list
    rows: dict             # group -> sweep rows
    figures: dict          # section -> [(file, caption)]
    dropped: list
    started: str
    total_s: float
    conditions: dict = None   # run key -> [conditions.Condition] (the laws' assumptions)


# --------------------------------------------------------------------------- environment

def display_path(path: str) -> str:
    """Relative to the working directory when inside it."""
    path = os.path.abspath(path)
    relative = os.path.relpath(path)
    return path if relative.startswith('..') else relative


def machine_text() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open('/proc/cpuinfo', encoding='utf-8') as handle:
            for line in handle:
                if line.startswith('model name'):
                    cpu = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    return (f'{platform.system()} {platform.release()} ({platform.machine()}), {cpu}, '
            f'{os.cpu_count()} logical CPUs; Python {platform.python_version()}')


def git_text(directory: str = '.') -> str | None:
    """The git commit of ``directory`` if it is a git checkout, else None."""
    def git(*args):
        try:
            return subprocess.run(['git', '--no-optional-locks', *args], cwd=directory,
                                  capture_output=True, text=True, timeout=20).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ''
    commit = git('rev-parse', '--short', 'HEAD')
    if not commit:
        return None
    # The code that made the report: generated documents being rewritten do not count.
    dirty = git('status', '--porcelain', '--untracked-files=no', '--', 'ros2_ws', 'scripts',
                'campaigns')
    return f'commit {commit}' + (' with uncommitted changes' if dirty else '')


# --------------------------------------------------------------------------- sensitivity

def sweep_row(run: RunResult) -> dict:
    m = run.metrics
    return {
        'group': run.spec.group, 'value': run.spec.value, 'run': run.spec.key,
        'law_torque_limit_Nm': run.spec.law_torque_limit_Nm,
        'duration_s': end_time(run),
        'settling_s': channel_settling(run),
        'max_error_after_8s_deg': max_error_from(run, metrics_mod.TRACKING_START_S),
        'max_error_after_8s_outside_maneuvers_deg': quiet_error(run),
        'max_error_from_4s_deg': max_error_from(run, LOSS_CHECK_FROM_S),
        'peak_applied_Nm': max(peak_applied(run)),
        'peak_command_Nm': max(peak_command(run)),
        'time_in_saturation_s': max(m['torque'][a]['time_in_saturation_s'] for a in AXES),
        'last_saturated_s': worst(last_saturated(run)),
        'tracking_outside_maneuvers': m['tracking']['ok_outside_maneuvers'],
        'aborted': aborted(run),
        'steady_oscillation_percent_of_limit': oscillation_percent(run),
        'beta_hat': beta_hat_trajectory(run),
        'result': ('plant stopped: ' + (run.failure or run.final_status)) if aborted(run)
        else 'completed'}


def sweep_rows(results: list[RunResult]) -> list[dict]:
    return [sweep_row(run) for run in results]


def sweep_table(rows: list[dict], title: str, label) -> list[str]:
    lines = [f'| {title} | settling α / β / σ [s] | max \\|e\\| after 8 s α / β / σ [deg] | '
             'same, outside maneuvers [deg] | peak applied [N m] | peak commanded [N m] | '
             'time saturated (worst axis) [s] | last saturated [s] | tracking | run |',
             '|---|---|---|---|---:|---:|---:|---:|---|---|']
    for row in rows:
        verdict = ('stopped' if row['aborted'] else
                   'PASS' if row['tracking_outside_maneuvers'] else 'FAIL')
        lines.append(
            f"| {label(row)} | {triple(row['settling_s'])} | "
            f"{triple(row['max_error_after_8s_deg'], '.3f', '—')} | "
            f"{triple(row['max_error_after_8s_outside_maneuvers_deg'], '.3f', '—')} | "
            f"{sci(row['peak_applied_Nm'])} | {sci(row['peak_command_Nm'])} | "
            f"{row['time_in_saturation_s']:.2f} | {f2(row['last_saturated_s'], '.2f', 'never')} | "
            f"{verdict} | `{row['run']}` |")
    return lines


def saturation_table(rows: list[dict]) -> list[str]:
    lines = ['| variant | tracking | settling α / β / σ [s] | time saturated (worst axis) [s] | '
             'last saturated [s] | β̂ max (at [s]) | β̂ at the end | steady oscillation '
             'roll / pitch / yaw [% of limit] | run |', '|---|---|---|---:|---:|---|---:|---|---|']
    for row in rows:
        verdict = ('stopped' if row['aborted'] else
                   'PASS' if row['tracking_outside_maneuvers'] else 'FAIL')
        beta = row['beta_hat'] or {}
        lines.append(
            f"| {SATURATION_VARIANTS[row['value']][0]} | {verdict} | "
            f"{triple(row['settling_s'])} | "
            f"{row['time_in_saturation_s']:.2f} | {f2(row['last_saturated_s'], '.2f', 'never')} | "
            f"{f2(beta.get('max'))} ({f2(beta.get('at_s'))}) | {f2(beta.get('end'), '.3f')} | "
            f"{triple(row['steady_oscillation_percent_of_limit'], '.2f', '—')} | `{row['run']}` |")
    return lines


def limit_row_label(row: dict) -> str:
    law = row.get('law_torque_limit_Nm')
    if law is None:
        return f"{sci(row['value'])} (law informed)"
    return (f"**mismatch:** plant applies {limit_text(row['value'])}, law designs for "
            f"{limit_text(law)}")


def limit_table(rows: list[dict]) -> list[str]:
    """Informed rows first (the law designs for the plant's limit), then the mismatch rows."""
    ordered = ([r for r in rows if r.get('law_torque_limit_Nm') is None]
               + [r for r in rows if r.get('law_torque_limit_Nm') is not None])
    return sweep_table(ordered, 'plant limit [N m]', limit_row_label)


def gains_table(rows: list[dict]) -> list[str]:
    lines = ['| λ11 / λ12 on α and σ | settling α / β / σ [s] | max \\|e\\| for t ≥ '
             f'{LOSS_CHECK_FROM_S:g} s α / β / σ [deg] | peak commanded [N m] | '
             'outcome | run |', '|---|---|---|---:|---|---|']
    for row in rows:
        late = worst(row['max_error_from_4s_deg'])
        outcome = ('diverges (' + row['result'] + ')' if row['aborted'] else
                   'diverges' if late is None or late > DIVERGED_ERROR_DEG else 'tracks')
        lines.append(f"| {row['value'][0]:g} / {row['value'][1]:g} | "
                     f"{triple(row['settling_s'])} | "
                     f"{triple(row['max_error_from_4s_deg'], '.2f', '—')} | "
                     f"{sci(row['peak_command_Nm'])} | {cell(outcome)} | `{row['run']}` |")
    return lines


# --------------------------------------------------------------------------- markdown

def figure_lines(figures) -> list[str]:
    lines = []
    for name, caption in figures:
        lines += [f'![{caption}](figures/{name})', '', f'*{caption}*', '']
    return lines


def shown_argv(argv) -> list[str]:
    """The command line as given, absolute paths shown relative to the working directory."""
    return [display_path(a) if os.path.isabs(a) else a for a in argv]


def header_section(report: Report) -> list[str]:
    command = ' '.join(['scripts/reproduce.sh', *shown_argv(report.argv)])
    quick = (' (--quick: shortened runs, fewer sweep points; not the committed report)'
             if report.quick else '')
    source = git_text()
    recorded = len([r for r in report.results if not r.reused])
    lines = ['# Reproduction of the simulation section of Wang, Zong, Tian (2014)', '',
             '*Adaptive Backstepping Finite Time Attitude Control of Reentry RLV with Input '
             'Constraint*, Mathematical Problems in Engineering 2014, article 801747 — '
             + ('reproduced through the ROS 2 SIL graph (plant, guidance, controller and '
                'recorder as separate processes)' if report.engine == 'graph' else
                "reproduced in the direct engine (the plant node's stepper and the law in one "
                'process: the graph\'s recorded states bit for bit, docs/design.md §11)')
             + ', every run recorded to MCAP.', '',
             f'- produced by: `{command}`{quick}',
             f'- date (UTC): {report.started}; total wall time {report.total_s / 60:.1f} min '
             f'({recorded} runs recorded, one at a time)',
             f'- machine: {machine_text()}']
    if source:
        lines.append(f'- source: {source}')
    return lines + [
        f'- recordings: `{display_path(report.work_dir)}/<run>/bag/bag_0.mcap` (not committed; '
        'rerun the command to regenerate them)',
        '- every measured number below is computed by `rlv_analysis.reproduction` from the '
        'MCAP of the run it names (metrics: `rlv_analysis.metrics.compute_metrics`); only '
        'the "paper" column is typed in', '']


def scenario_section(runs: dict[str, RunResult]) -> list[str]:
    reference = runs.get('case2') or next(iter(runs.values()))
    nodes = reference.record.settings.nodes
    plant = nodes.get('plant', {})

    def value(key, default='—'):
        return report_mod._value_text(plant.get(key, default))

    def controller_value(key, default='—'):
        return report_mod._value_text(nodes.get('controller', {}).get(key, default))
    return [
        '## Scenario', '',
        'The paper\'s numerical tables (vehicle data, gains, initial state) are not available '
        '(its extracted text lost every number), so these runs use the project\'s own reference '
        f'scenario, {DESIGN_REFERENCE}, with the parameter values below as read back from the '
        'parameter files of the Case 2 run:', '',
        f"- nominal inertia J0 (controller's model) `{controller_value('nominal_inertia_kgm2')}`"
        " kg m² "
        f"(row-major); true inertia J = J0 (1 + {value('inertia_error_scale')}) in the plant",
        f"- disturbance `{value('disturbance_model')}`, amplitude "
        f"{value('disturbance_amplitude_Nm')} N m: d(t) = a (1 + sin(πt/125) + sin(πt/250)) "
        'on every axis',
        f"- initial attitude α, β, σ = {value('initial_attitude_deg')} deg, body rates "
        f"{value('initial_body_rate_degps')} deg/s; 40 km, 3000 m/s ({DESIGN_REFERENCE})",
        f"- control rate {value('control_rate_hz')} Hz, {value('integration_substeps')} RK4 "
        'sub-steps per period, lockstep (results do not depend on CPU speed)',
        '- guidance `reference`: αc 10° → 8° over 12–16 s, βc = 0, σc 20° → −20° over '
        '10–14 s (quintic); `long_reversals` (Case 2 long): 60 s, three bank reversals',
        f'- torque limit where applied: |u_i| ≤ {LIMIT_TEXT} N m per axis, at the plant (the '
        'controller only commands; a saturation-aware law designs for the plant\'s limit)',
        '- gains: the shipped sets, the defaults of each law\'s `PARAMETERS` table '
        '(`rlv_controller/laws/`; the paper\'s gains are unavailable), unchanged except in '
        'the Case 1c gain check; the `paper_*` runs fly the same gains with the `paper` '
        'preset, every addition of the bench switched to the seed\'s law (sign switching in '
        'the integrals, the seed\'s differentiator, e2 = ω − ω_c (eq. 11), Remark 9\'s '
        'vector boundary layer e2/(‖e2‖ + ε), β̂ rising whenever ‖e2‖ > δ4 and never '
        'leaking; the tables of docs/design.md §6, with the reconstruction choices that '
        'remain)', '',
        'Metric definitions (rlv_analysis.metrics, docs/design.md §7 (Metrics)): settling time '
        f'= last exit from a ±{metrics_mod.SETTLING_BAND_DEG:g}° band before the first command '
        'maneuver; steady error = RMS / max after settling; chattering index = total variation '
        'of the commanded torque per second; "outside maneuvers" excludes the time a command '
        f'moves and {metrics_mod.MANEUVER_MARGIN_S:g} s after.', '']


def chattering_table(abft: RunResult, bosmc: RunResult) -> list[str]:
    ch_a, ch_b = chattering(abft), chattering(bosmc)
    steady = f't ≥ {STEADY_FROM_S:g} s'
    lines = ['Chattering index (total variation per second) of ABFTSMC and BOSMC:', '',
             f'| signal | ABFTSMC, whole run | BOSMC, whole run | ratio | ABFTSMC, '
             f'{steady} | BOSMC, {steady} | ratio |',
             '|---|---:|---:|---:|---:|---:|---:|']
    for i, axis in enumerate(AXES):
        a, b = ch_a['torque_Nm_per_s'][i], ch_b['torque_Nm_per_s'][i]
        sa, sb = ch_a['steady_torque_Nm_per_s'][i], ch_b['steady_torque_Nm_per_s'][i]
        lines.append(f'| torque {axis} [N m/s] | {sci(a)} | {sci(b)} | {b / a:.1f}× | '
                     f'{sci(sa)} | {sci(sb)} | {sb / sa:.1f}× |')
    for i, sym in enumerate(RATE_SYMBOLS):
        a, b = ch_a['rate_deg_s_per_s'][i], ch_b['rate_deg_s_per_s'][i]
        sa, sb = ch_a['steady_rate_deg_s_per_s'][i], ch_b['steady_rate_deg_s_per_s'][i]
        lines.append(f'| body rate {sym} [deg/s per s] | {a:.3g} | {b:.3g} | '
                     f'{b / a:.1f}× | {sa:.3g} | {sb:.3g} | {sb / sa:.1f}× |')
    return lines + ['']


def case_sections(report: Report) -> list[str]:
    lines = []
    for section, title, key in CASE_SECTIONS:
        run = report.runs.get(key)
        if run is None:
            continue
        lines += [f'## {title}', ''] + figure_lines(report.figures.get(section, []))
        lines += [f'Metrics of run `{key}` ({end_time(run):.0f} s, plant status '
                  f'{run.final_status}):', '']
        lines += [line.replace('### ', '#### ') for line in report_mod.metrics_tables(run.metrics)]
        lines.append('')
        if key == 'case1_bosmc' and 'case1' in report.runs:
            lines += chattering_table(report.runs['case1'], run)
        if key == 'paper_case1' and 'case1_bosmc' in report.runs:
            lines += chattering_table(run, report.runs['case1_bosmc'])
    return lines


def sensitivity_section(report: Report) -> list[str]:
    rows = report.rows
    if not rows:
        return []
    lines = ['## Sensitivity of Case 2', '',
             'Case 2 (CABFTSMC) with one parameter changed at a time; the other is at its '
             f'reference value (limit {LIMIT_TEXT} N m, inertia error '
             f'{REFERENCE_INERTIA_ERROR:+.0%}). "max |e| after 8 s" includes the bank reversal '
             'and the α change of the reference profile; "outside maneuvers" excludes them. '
             f'"tracking": |e| < {metrics_mod.TRACKING_BOUND_DEG:g}° after 8 s outside '
             'maneuvers.', '']
    if rows.get('limit'):
        lines += [f'### Torque limit (inertia error {REFERENCE_INERTIA_ERROR:+.0%})', '',
                  '"law informed": the law designs for the limit the plant applies (the '
                  'default). "mismatch" rows: the law still designs for '
                  f'{LIMIT_TEXT} N m while the plant applies the row\'s limit.', '']
        lines += limit_table(rows['limit']) + ['']
    if rows.get('inertia'):
        lines += [f'### Inertia error ΔJ = scale · J0 (limit {LIMIT_TEXT} N m)', '']
        lines += sweep_table(rows['inertia'], 'inertia error',
                             lambda row: f"{row['value']:+.0%}") + ['']
    lines += figure_lines(report.figures.get('sweep', []))
    if rows.get('saturation'):
        lines += ['### The saturation mechanism: the anti-windup additions switched off', '',
                  'Case 2 with the two anti-windup additions of CABFTSMC (the rate-command '
                  'limit, conditional integration) off one at a time and together, so that the '
                  'adaptive compensation of the saturation degree (β̂, the estimate of 1/ϑ_min) '
                  'works alone; the last row also fixes β̂ = 1 (no compensation). β̂ is as '
                  'shipped in these rows: it rises while an axis saturates and leaks back to 1 '
                  'once none does (controller README, "Saturation mechanism"); the '
                  '`paper_case2` run has every addition off, β̂\'s gating and leakage too.', '']
        lines += saturation_table(rows['saturation']) + ['', 'Fig. 4e (Case 2 section) plots '
                                                           'β̂ of these runs.', '']
    if rows.get('gains') or rows.get('paper_gains'):
        lines += ['### Case 1c and the outer-loop gains', '',
                  'Whether plain clipping makes ABFTSMC diverge depends on the attitude-loop '
                  'gains: the same plant and clipping with λ11/λ12 changed on the α and σ '
                  'channels (β unchanged), on each preset (claim 3 reads its own preset\'s '
                  'check). "diverges" = the plant stopped on a validity '
                  f'limit or |e| > {DIVERGED_ERROR_DEG:g}° for t ≥ {LOSS_CHECK_FROM_S:g} s.', '']
        for group, preset in (('gains', 'bench'), ('paper_gains', 'paper')):
            if rows.get(group):
                lines += [f'{preset} preset:', ''] + gains_table(rows[group]) + ['']
        lines += figure_lines([f for f in report.figures.get('case1c', [])
                               if f[0].startswith('fig3c')])
    return lines


CONDITION_RUNS = (('case2', 'Case 2, CABFTSMC, bench preset'),
                  ('paper_case2', 'Case 2, CABFTSMC, paper preset'),
                  ('case1', 'Case 1, ABFTSMC, bench preset'),
                  ('paper_case1', 'Case 1, ABFTSMC, paper preset'))


def evaluate_conditions(runs: dict[str, RunResult]) -> dict[str, list]:
    """The stability conditions of each law's case runs (``condition_rows.law_conditions``)."""
    return {key: condition_rows.law_conditions(runs[key]) for key, _ in CONDITION_RUNS
            if key in runs}


def conditions_section(report: Report) -> list[str]:
    if not report.conditions:
        return []
    lines = ['## The paper\'s stability conditions against this scenario', '',
             'Each assumption the seed\'s theorems rest on, judged in time along the '
             'recorded run (`rlv_analysis.reproduction.condition_rows`): at every sample what '
             'the flown scenario requires then (its disturbance, the 20 % inertia error, the '
             'torque limit, the plant\'s own equations) against what the law brings then (the '
             'shipped gain plus the adaptive estimate at that instant, or the shipped '
             'constant). "share of the run" is the fraction of samples where it holds (a '
             'theorem needs 100 %); the two numbers are those of the instant of least margin. '
             'The lumped uncertainty Δ is exact, from the true model: '
             'Δ = J⁻¹(u + d − ω × Jω) − J0⁻¹(u − ω × J0ω), the part of ω̇ the controller\'s '
             'model J0 does not predict; ΔΩ = Ω̇ − R ω is the attitude rate the '
             'control-oriented model leaves out, from the plant\'s equations at the recorded '
             'states. Where a condition does not hold, the tracking shown above comes from the '
             'linear and terminal terms of the manifolds (and, for CABFTSMC, from the limit '
             'on ω_c\'s corrective part), not from the switching gains the proofs rely on.', '']
    for key, title in CONDITION_RUNS:
        if key in report.conditions:
            lines += [f'### {title} (run `{key}`)', '']
            lines += conditions_mod.conditions_table(report.conditions[key]) + ['']
    return lines


def call_text(request: dict) -> str:
    """A run_scenario request as a Python call (paths relative to the working directory)."""
    args = {**request, 'run_dir': display_path(request['run_dir']),
            'log_path': display_path(request['log_path'])}
    keywords = ', '.join(f'{k}={args[k]!r}' for k in ('duration_s', 'plant', 'controller_gains',
                                                      'law_torque_limit_Nm', 'preset',
                                                      'log_path') if k in args)
    return f"run_scenario({args['base']!r}, {args['run_dir']!r}, {keywords})"


def runs_table(results: list[RunResult]) -> list[str]:
    lines = ['| run | what | controller | torque limit | duration [s] | exit | '
             'plant final status | wall [s] |', '|---|---|---|---|---:|---:|---|---:|']
    for run in results:
        settings = run.record.settings
        lines.append(f"| `{run.spec.key}` | {cell(run.spec.title)} | {settings.controller} | "
                     f"{settings.torque_limits.text} | {end_time(run):.2f} | "
                     f"{run.exit_code if run.exit_code is not None else '—'} | "
                     f"{cell(run.final_status)}"
                     + (f' ({cell(run.failure)})' if run.failure else '')
                     + (' (recovered from an unfinalized MCAP)' if run.recovered else '')
                     + (f' (recorded twice: the first attempt failed outside the control '
                        f'loop: {cell(run.retried_after)})' if run.retried_after else '')
                     + f" | {f2(run.wall_s, '.1f')} |")
    return lines


def runs_section(report: Report) -> list[str]:
    lines = ['## Runs', '',
             'Each run is one call of the SIL runner\'s Python API, `run_scenario(base, '
             'run_dir, duration_s=…, plant=…, controller_gains=…, law_torque_limit_Nm=…)`: the '
             'base scenario with the plant and gain overrides merged over its own (the same '
             + ('graph as `scripts/sil.sh`' if report.engine == 'graph' else
                'run as `scripts/sil.sh --engine direct`')
             + f'), recorded in `{display_path(report.work_dir)}/<run>/`.', '']
    lines += runs_table(report.results) + ['', 'Calls, in order:', '', '```']
    lines += [call_text(run.request) for run in report.results]
    lines += ['```', '',
              'Inspect any run with `scripts/report.sh RUN_DIR` (per-run report and figures) or '
              '`scripts/compare.sh RUN_A RUN_B`; open `RUN_DIR/bag/bag_0.mcap` in '
              'Foxglove Studio with '
              '`docs/foxglove-layout.json`.', '']
    if report.dropped:
        lines += ['**Missing sweep points** (no usable recording after retries): '
                  + '; '.join(cell(d) for d in report.dropped), '']
    return lines


def render(report: Report) -> str:
    lines = header_section(report) + scenario_section(report.runs)
    lines += ['## Claims', '',
              'Each claim is judged twice: on the `paper` preset (the laws as the seed writes '
              'them: every addition of the bench off) and on the `bench` preset (the shipped '
              'laws). BOSMC has no additions: both presets use the same BOSMC run. Claim 3\'s '
              'gain check is flown on each preset. Pass marks are fixed in '
              '`rlv_analysis.reproduction.claims` before the runs are judged (4d: ≤ 1 % of '
              'the limit; 4c: differences within one control period are "equal"). '
              'Verdicts: **yes** = the claim holds here; **partly** = it holds qualitatively but '
              'a figure differs from the paper, or it holds only for some gains; **no** = it '
              'does not hold here. Triples are α / β / σ (angles) or roll / pitch / yaw '
              '(torques, rates).', '']
    lines += claims_table(report.claims) + ['']
    lines += conditions_section(report)
    lines += case_sections(report) + sensitivity_section(report) + runs_section(report)
    return '\n'.join(lines)


# --------------------------------------------------------------------------- results.json

def jsonable(value):
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def run_data(run: RunResult) -> dict:
    request = {k: v for k, v in run.request.items() if k not in ('run_dir', 'log_path')}
    return {'scenario': run.spec.base, 'request': request, 'exit_code': run.exit_code,
            'wall_s': run.wall_s, 'failure': run.failure,
            # what tests/unit/test_generated_docs_are_fresh.py flies again
            'state_digest_sha256': (series_digest(run.record.series)
                                    if run.record is not None else None),
            'plant_final_status': run.final_status, 'metrics': run.metrics,
            'rate_tracking': rate_tracking(run), 'chattering': chattering(run)}


def results_data(report: Report) -> dict:
    return {'command': ['scripts/reproduce.sh', *shown_argv(report.argv)],
            'date_utc': report.started,
            'total_wall_s': report.total_s, 'machine': machine_text(), 'source': git_text(),
            'quick': report.quick, 'engine': report.engine, 'claims': report.claims,
            'sensitivity': report.rows,
            'missing': report.dropped,
            'conditions': {key: [dataclasses.asdict(row) for row in rows]
                           for key, rows in (report.conditions or {}).items()},
            'runs': {r.spec.key: run_data(r) for r in report.results}}


def write_report(report: Report) -> None:
    """OUT/README.md and OUT/results.json."""
    os.makedirs(report.out_dir, exist_ok=True)
    with open(os.path.join(report.out_dir, 'README.md'), 'w', encoding='utf-8') as handle:
        handle.write(render(report))
    with open(os.path.join(report.out_dir, 'results.json'), 'w', encoding='utf-8') as handle:
        json.dump(jsonable(results_data(report)), handle, indent=1)
        handle.write('\n')
