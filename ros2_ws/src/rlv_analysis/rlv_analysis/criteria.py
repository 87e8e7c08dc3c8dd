"""Per-run pass/fail criteria of a campaign, over the metrics of docs/design.md §7.

A criterion is a name with its settings (``CRITERIA``: defaults; ``limit``
must be given where it is None). ``evaluate`` takes a run's summary.json and,
for an ``after_s`` other than the metrics' 8 s, its aligned series. The
default set is the tracking verdict ``scripts/sil.sh`` prints. No ROS.
"""

from __future__ import annotations

import numpy as np

from rlv_analysis.metrics import (
    CHANNELS,
    TRACKING_BOUND_DEG,
    TRACKING_START_S,
    RunSeries,
    maneuver_mask,
)
from rlv_common.params import ConfigurationError

CRITERIA = {
    # |e| below limit after after_s, on every channel (optionally outside maneuvers)
    'max_error_after_deg': {'after_s': TRACKING_START_S, 'limit': TRACKING_BOUND_DEG,
                            'outside_maneuvers': False},
    'settling_time_s': {'limit': None},           # every channel settles within limit
    'saturation_time_s': {'limit': None},         # time in saturation on every axis
    'chattering_Nmps': {'limit': None},           # torque total variation per s, every axis
    'control_energy_N2m2s': {'limit': None},
}
DEFAULT_CRITERIA = {'max_error_after_deg': dict(CRITERIA['max_error_after_deg'])}


def parse_criteria(entries) -> dict[str, dict]:
    """Validated criteria with defaults filled in; ConfigurationError naming the key."""
    if entries is None:
        return {name: dict(settings) for name, settings in DEFAULT_CRITERIA.items()}
    if not isinstance(entries, dict) or not entries:
        raise ConfigurationError('criteria: must be a non-empty mapping of criterion -> settings')
    result = {}
    for name, settings in entries.items():
        if name not in CRITERIA:
            raise ConfigurationError(f'criteria.{name}: unknown criterion; known: '
                                     f'{", ".join(CRITERIA)}')
        settings = settings or {}
        if not isinstance(settings, dict) or set(settings) - set(CRITERIA[name]):
            raise ConfigurationError(f'criteria.{name}: settings are '
                                     f'{", ".join(CRITERIA[name])}')
        merged = {**CRITERIA[name], **settings}
        for key, value in merged.items():
            if key == 'outside_maneuvers':
                if not isinstance(value, bool):
                    raise ConfigurationError(f'criteria.{name}.{key}: true or false')
            elif isinstance(value, bool) or not isinstance(value, (int, float)) or value < 0:
                raise ConfigurationError(f'criteria.{name}.{key}: a number >= 0 is required, '
                                         f'got {value!r}')
            else:
                merged[key] = float(value)
        result[name] = merged
    return result


def max_error_after_deg(series: RunSeries, after_s: float, outside_maneuvers: bool) -> float:
    """The largest |e| over channels from ``after_s`` on (nan when no sample qualifies)."""
    mask = series.time_s >= after_s
    if outside_maneuvers:
        mask &= ~maneuver_mask(series.time_s, series.command_rad)
    if not mask.any():
        return float('nan')
    error = np.degrees(series.attitude_rad - series.command_rad)[mask]
    return float(np.abs(error).max())


def _summary_error_after(metrics: dict, outside_maneuvers: bool) -> float:
    key = ('max_abs_error_after_8s_outside_maneuvers_deg' if outside_maneuvers
           else 'max_abs_error_after_8s_deg')
    values = [metrics['channels'][name][key] for name in CHANNELS]
    return float('nan') if any(v is None for v in values) else max(values)


def values_of(criteria: dict, metrics: dict, series: RunSeries | None = None
              ) -> dict[str, float]:
    """criterion name -> the run's value it judges (the worst channel or axis; nan or inf
    where there is none: no sample after after_s, a channel that never settles)."""
    values = {}
    for name, settings in criteria.items():
        if name == 'max_error_after_deg':
            if settings['after_s'] == TRACKING_START_S:
                value = _summary_error_after(metrics, settings['outside_maneuvers'])
            else:
                value = max_error_after_deg(series, settings['after_s'],
                                            settings['outside_maneuvers'])
        elif name == 'settling_time_s':
            times = [metrics['channels'][c]['settling_time_s'] for c in CHANNELS]
            value = float('inf') if any(t is None for t in times) else max(times)
        elif name == 'saturation_time_s':
            value = max(t['time_in_saturation_s'] for t in metrics['torque'].values())
        elif name == 'chattering_Nmps':
            value = max(t['total_variation_per_s_Nm'] for t in metrics['torque'].values())
        else:
            value = metrics['control_energy_N2m2s']
        values[name] = float(value)
    return values


def evaluate(criteria: dict, metrics: dict, series: RunSeries | None = None) -> dict[str, bool]:
    """criterion name -> passed, for one run's metrics (summary.json ``metrics``)."""
    verdicts = {}
    for name, value in values_of(criteria, metrics, series).items():
        limit = criteria[name]['limit']
        # The error bound is strict (nan: no sample after after_s, fails); the rest inclusive.
        verdicts[name] = bool(value < limit if name == 'max_error_after_deg'
                              else value <= limit)
    return verdicts


def margins(criteria: dict, metrics: dict, series: RunSeries | None = None
            ) -> dict[str, float]:
    """criterion name -> (limit - value) / limit: how far from failing, as a fraction of the
    limit (negative: failed by that much; -inf where the value is nan or inf)."""
    result = {}
    for name, value in values_of(criteria, metrics, series).items():
        limit = criteria[name]['limit']
        if not np.isfinite(value):
            result[name] = float('-inf')
        else:
            result[name] = float((limit - value) / limit if limit > 0 else limit - value)
    return result
