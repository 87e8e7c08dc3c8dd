"""Per-run pass/fail criteria of a campaign, over the metrics of docs/design.md §7: the registry.

A criterion is registered once, here or from a user's code, as name -> ``Criterion``: its
settings with their defaults (``limit`` always among them; None: must be given), the
function that computes the run's value it judges, and whether the limit is strict. Every
criterion reads "lower is better": a run passes when its value is below the limit.
``values_of``, ``evaluate`` and ``margins`` judge one run's summary.json metrics (and, for a
criterion that needs them, its aligned series); the campaign spec
(``rlv_experiments.campaign_spec``) validates its ``criteria:`` against ``CRITERIA``.
docs/campaigns.md, "Adding a criterion". No ROS.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from rlv_analysis.metrics import (
    CHANNELS,
    TRACKING_BOUND_DEG,
    TRACKING_START_S,
    RunSeries,
    maneuver_mask,
)
from rlv_common.params import ConfigurationError

# (settings with defaults filled in, summary.json ``metrics``, aligned series or None) -> value
ValueFunction = Callable[[dict, dict, 'RunSeries | None'], float]


@dataclass(frozen=True)
class Criterion:
    """A registered criterion: ``value`` computes the run's value it judges, ``parameters``
    holds its settings' defaults (None: must be given), ``strict`` says whether a value equal
    to the limit fails."""

    name: str
    value: ValueFunction
    parameters: Mapping[str, object]
    strict: bool = False

    def settings(self, given) -> dict:
        """The settings of a spec entry with the defaults filled in, checked: a setting whose
        default is true or false takes true or false, every other one a number >= 0 (as a
        float); ConfigurationError naming ``criteria.<name>.<setting>``."""
        given = given or {}
        if not isinstance(given, dict) or set(given) - set(self.parameters):
            raise ConfigurationError(f'criteria.{self.name}: settings are '
                                     f'{", ".join(self.parameters)}')
        merged = {**self.parameters, **given}
        for key, value in merged.items():
            if isinstance(self.parameters[key], bool):
                if not isinstance(value, bool):
                    raise ConfigurationError(f'criteria.{self.name}.{key}: true or false')
            elif isinstance(value, bool) or not isinstance(value, (int, float)) or value < 0:
                raise ConfigurationError(f'criteria.{self.name}.{key}: a number >= 0 is '
                                         f'required, got {value!r}')
            else:
                merged[key] = float(value)
        return merged

    def passes(self, value: float, limit: float) -> bool:
        # nan (nothing to judge) fails either way.
        return bool(value < limit if self.strict else value <= limit)


# name -> Criterion, in registration order: the one list of criteria.
CRITERIA: dict[str, Criterion] = {}
DEFAULT_CRITERION = 'max_error_after_deg'     # the tracking verdict scripts/sil.sh prints


def register_criterion(name: str, value: ValueFunction, parameters: Mapping | None = None,
                       strict: bool = False, replace: bool = False) -> Criterion:
    """Register ``value(settings, metrics, series) -> float`` as the criterion ``name``;
    ``parameters``: setting -> default (``limit`` is added, without a default, when absent).
    ValueError for a name that is not an identifier or is taken (unless ``replace``), or a
    default that is neither true/false, a number >= 0 nor None."""
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f'criterion name must be an identifier, got {name!r}')
    if name in CRITERIA and not replace:
        raise ValueError(f'criterion {name!r} is already registered')
    if not callable(value):
        raise ValueError(f'criterion {name!r}: its value function is not callable')
    defaults = dict(parameters or {})
    defaults.setdefault('limit', None)
    for key, default in defaults.items():
        if not (default is None or isinstance(default, bool) or (
                isinstance(default, (int, float)) and default >= 0)):
            raise ValueError(f'criterion {name!r}: the default of {key!r} must be true/false, '
                             f'a number >= 0 or None, got {default!r}')
    CRITERIA[name] = Criterion(name, value, defaults, bool(strict))
    return CRITERIA[name]


def criterion(name: str, parameters: Mapping | None = None, strict: bool = False,
              replace: bool = False):
    """``register_criterion`` as a decorator of the value function (returned unchanged)."""
    def register(value: ValueFunction) -> ValueFunction:
        register_criterion(name, value, parameters, strict, replace)
        return value
    return register


def criterion_of(name: str) -> Criterion:
    """The registered criterion; ConfigurationError naming the known ones."""
    try:
        return CRITERIA[name]
    except KeyError:
        raise ConfigurationError(f'criteria.{name}: unknown criterion; known: '
                                 f'{", ".join(CRITERIA)}') from None


def default_criteria() -> dict[str, dict]:
    """The criteria of a spec that names none: the tracking verdict, its defaults."""
    return {DEFAULT_CRITERION: dict(CRITERIA[DEFAULT_CRITERION].parameters)}


# ------------------------------------------------------------ the judging
def values_of(criteria: dict, metrics: dict, series: RunSeries | None = None
              ) -> dict[str, float]:
    """criterion name -> the run's value it judges (the worst channel or axis; nan or inf
    where there is none: no sample after after_s, a channel that never settles)."""
    return {name: float(criterion_of(name).value(settings, metrics, series))
            for name, settings in criteria.items()}


def evaluate(criteria: dict, metrics: dict, series: RunSeries | None = None) -> dict[str, bool]:
    """criterion name -> passed, for one run's metrics (summary.json ``metrics``)."""
    return {name: criterion_of(name).passes(value, criteria[name]['limit'])
            for name, value in values_of(criteria, metrics, series).items()}


def margins(criteria: dict, metrics: dict, series: RunSeries | None = None
            ) -> dict[str, float]:
    """criterion name -> (limit - value) / limit: how far from failing, as a fraction of the
    limit (negative: failed by that much; -inf where the value is nan or inf)."""
    result = {}
    for name, value in values_of(criteria, metrics, series).items():
        limit = criteria[name]['limit']
        if not math.isfinite(value):
            result[name] = float('-inf')
        else:
            result[name] = float((limit - value) / limit if limit > 0 else limit - value)
    return result


# ------------------------------------------------------------ the bench's criteria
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


# |e| below limit after after_s, on every channel (optionally outside maneuvers); strict:
# the tracking bound itself fails, and nan (no sample after after_s) fails.
@criterion('max_error_after_deg', {'after_s': TRACKING_START_S, 'limit': TRACKING_BOUND_DEG,
                                   'outside_maneuvers': False}, strict=True)
def _max_error_after(settings: dict, metrics: dict, series: RunSeries | None) -> float:
    if settings['after_s'] == TRACKING_START_S:     # the summary holds it: no series needed
        return _summary_error_after(metrics, settings['outside_maneuvers'])
    return max_error_after_deg(series, settings['after_s'], settings['outside_maneuvers'])


@criterion('settling_time_s')            # every channel settles within limit
def _settling_time(settings: dict, metrics: dict, series: RunSeries | None) -> float:
    times = [metrics['channels'][c]['settling_time_s'] for c in CHANNELS]
    return float('inf') if any(t is None for t in times) else max(times)


@criterion('saturation_time_s')          # time in saturation, on every axis
def _saturation_time(settings: dict, metrics: dict, series: RunSeries | None) -> float:
    return max(t['time_in_saturation_s'] for t in metrics['torque'].values())


@criterion('chattering_Nmps')            # torque total variation per s, on every axis
def _chattering(settings: dict, metrics: dict, series: RunSeries | None) -> float:
    return max(t['total_variation_per_s_Nm'] for t in metrics['torque'].values())


@criterion('control_energy_N2m2s')
def _control_energy(settings: dict, metrics: dict, series: RunSeries | None) -> float:
    return metrics['control_energy_N2m2s']


# Stability margins measured through the loop (docs/margins.md). The runs that measure them
# are not the campaign run: the worker flies the sampled scenario again with the loop-break
# excitation on one axis per run (``rlv_experiments.campaign_tasks``, the window from
# ``at_s``: ``periods`` periods of ``period_s``, lines from ``min_hz`` to 40 Hz) and hands
# their loop-at-a-time margins in as ``metrics[STABILITY_MARGINS]`` (axis -> margins).
# The value is the worst shortfall against the requirement as a fraction of it, over the
# axes and the lower gain margin (a reduction of gain_db), the upper one and the phase
# margin (a gain margin with no crossing in the band holds; no gain crossover: inf);
# <= limit (0) passes.
STABILITY_MARGINS = 'stability_margins'


def margin_shortfall(axis_margins: dict, gain_db: float, phase_deg: float) -> float:
    """The worst (requirement - margin) / requirement of one loop's margins."""
    ratios = []
    lower, upper = axis_margins['lower_gain_margin_db'], axis_margins['upper_gain_margin_db']
    for gain in ([-lower] if lower is not None else []) + ([upper] if upper is not None
                                                            else []):
        ratios.append((gain_db - gain) / gain_db if gain_db > 0 else -gain)
    phase = axis_margins['phase_margin_deg']
    if phase is None:
        return math.inf
    ratios.append((phase_deg - phase) / phase_deg if phase_deg > 0 else -phase)
    return max(ratios)


@criterion(STABILITY_MARGINS, {'gain_db': 6.0, 'phase_deg': 45.0, 'at_s': None,
                               'amplitude_Nm': 3.16e4, 'period_s': 5.0, 'periods': 4,
                               'min_hz': 0.2, 'limit': 0.0})
def _stability_margins(settings: dict, metrics: dict, series: RunSeries | None) -> float:
    measured = metrics.get(STABILITY_MARGINS)
    if not measured:
        return float('nan')
    return max(margin_shortfall(axis, settings['gain_db'], settings['phase_deg'])
               for axis in measured.values())
