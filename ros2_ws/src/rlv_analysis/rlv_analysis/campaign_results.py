"""A campaign's results table: its columns, reading it, and what its readers share.

One row per run (``DIR/results.parquet``, written by ``rlv_experiments.campaign_outputs``);
the report (``campaign_report``), the paired comparison (``campaign_compare``) and the
sensitivity sections (``campaign_sensitivity``) read it through this module, so their
imports point one way: each of them -> here. docs/design.md §10. No ROS.
"""

from __future__ import annotations

import math
import os

import numpy as np

from rlv_analysis.metrics import AXES, CHANNELS

RESULTS_FILE = 'results.parquet'
COMPARISON_FILE = 'comparison.json'   # a paired comparison against a baseline campaign
RESULT_STATUSES = ('ok', 'aborted')   # a run with a result: it flew, or the plant ended it
WILSON_Z_95 = 1.959963984540054
# Key metrics of the figures: column -> label (the columns are made by metric_columns).
KEY_METRICS = {
    'max_error_after_8s_deg': 'max |e| after 8 s over channels [deg]',
    'max_settling_time_s': 'slowest settling time [s]',
    'max_peak_applied_Nm': 'peak applied torque over axes [N m]',
    'max_time_in_saturation_s': 'longest time in saturation over axes [s]',
    'max_chattering_Nmps': 'chattering index, largest axis [N m/s]',
    'control_energy_N2m2s': 'control energy [N² m² s]',
}


def metric_columns(metrics: dict) -> dict:
    """summary.json ``metrics`` as flat results-table columns (names carry their units)."""
    columns = {}
    for name in CHANNELS:
        channel = metrics['channels'][name]
        for key in ('settling_time_s', 'max_abs_error_deg', 'max_abs_error_after_8s_deg',
                    'max_abs_error_after_8s_outside_maneuvers_deg'):
            columns[f'{key}.{name}'] = channel[key]
    for axis in AXES:
        torque = metrics['torque'][axis]
        columns[f'peak_command_Nm.{axis}'] = torque['peak_command_Nm']
        columns[f'peak_applied_Nm.{axis}'] = torque['peak_applied_Nm']
        columns[f'time_in_saturation_s.{axis}'] = torque['time_in_saturation_s']
        columns[f'chattering_Nmps.{axis}'] = torque['total_variation_per_s_Nm']
    columns['control_energy_N2m2s'] = metrics['control_energy_N2m2s']
    after = [columns[f'max_abs_error_after_8s_deg.{c}'] for c in CHANNELS]
    settle = [columns[f'settling_time_s.{c}'] for c in CHANNELS]
    columns['max_error_after_8s_deg'] = None if None in after else max(after)
    columns['max_settling_time_s'] = None if None in settle else max(settle)
    columns['max_peak_applied_Nm'] = max(columns[f'peak_applied_Nm.{a}'] for a in AXES)
    columns['max_time_in_saturation_s'] = max(columns[f'time_in_saturation_s.{a}'] for a in AXES)
    columns['max_chattering_Nmps'] = max(columns[f'chattering_Nmps.{a}'] for a in AXES)
    return columns


def read_results(out_dir: str) -> dict[str, list]:
    """The results table as column name -> list of values (pyarrow)."""
    import pyarrow.parquet as pq
    return pq.read_table(os.path.join(out_dir, RESULTS_FILE)).to_pydict()


def column_values(table: dict, name: str, rows) -> np.ndarray:
    """Column ``name`` at ``rows`` as floats (nan where empty or where the column is absent)."""
    column = table.get(name, [None] * len(table['run']))
    return np.array([np.nan if column[i] is None else float(column[i]) for i in rows])


def wilson_interval(passed: int, total: int, z: float = WILSON_Z_95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (0, 1 when total is 0)."""
    if total == 0:
        return 0.0, 1.0
    p = passed / total
    denominator = 1.0 + z * z / total
    centre = (p + z * z / (2 * total)) / denominator
    half = z * math.sqrt(p * (1 - p) / total + z * z / (4 * total * total)) / denominator
    # The score interval holds p; at p = 0 or 1 the rounding of centre -/+ half may not.
    return max(0.0, min(p, centre - half)), min(1.0, max(p, centre + half))


def format_value(value) -> str:
    """A table value for Markdown: 4 significant digits, '–' where there is none."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return '–'
    return f'{value:.4g}' if isinstance(value, float) else str(value)


def cell(text: str) -> str:
    """Text for a Markdown table cell (a label's |e| would end the cell)."""
    return str(text).replace('|', '\\|')


def failed_criteria(table: dict, criteria: dict, index: int) -> str:
    """The criteria run ``index`` failed, each with its value and limit ('—': none)."""
    failed = [f"{name} {format_value(table[f'value.{name}'][index])} / "
              f"{format_value(table[f'limit.{name}'][index])}"
              for name in criteria if table.get(f'pass.{name}', [True] * (index + 1))[index]
              is False and f'value.{name}' in table]
    if table['status'][index] == 'aborted':
        reason = (table.get('failure') or [None] * (index + 1))[index]
        failed.insert(0, f'aborted: {reason}' if reason else 'aborted')
    return '; '.join(failed).replace('|', '/') or '—'
