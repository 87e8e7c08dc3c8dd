"""One recorded run, loaded for reports and comparisons (no ROS graph).

``load_run(RUN_DIR)`` reads the MCAP through :mod:`rlv_analysis.run_data`, the
run's summary.json and parameter files, and computes the metrics with
:func:`rlv_analysis.metrics.compute_metrics` (docs/design.md §7, Metrics).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field

import numpy as np
import yaml

from rlv_analysis.metrics import RunSeries, compute_metrics
from rlv_analysis.run_data import (SERIES_TOPICS, RunDataError, find_mcap, read_stamped,
                                   series_from)
from rlv_analysis.run_layout import BAG_DIR_NAME, bag_directory, load_yaml
from rlv_common import contract
from rlv_common.reference_vehicle import TORQUE_LIMIT_NM

# Signals the figures show besides the ones load_series aligns for the metrics.
EXTRA_TOPICS = {
    'rate_command': contract.CONTROLLER_RATE_COMMAND,
    'disturbance': contract.DISTURBANCE_TORQUE,
    's1': contract.CONTROLLER_SLIDING_OUTER,
    's2': contract.CONTROLLER_SLIDING_INNER,
    'adaptive_estimates': contract.CONTROLLER_ADAPTIVE,
    'saturation_degree': contract.CONTROLLER_SATURATION,
}


@dataclass
class RunSettings:
    """What the run was: from summary.json and the parameter files in RUN_DIR/params/."""
    scenario: str
    controller: str
    mode: str | None
    control_rate_hz: float | None
    duration_s: float | None
    torque_limit_upper_Nm: list[float] | None
    torque_limit_lower_Nm: list[float] | None
    torque_limit_mode: str
    params: dict[str, dict] = field(default_factory=dict)   # node -> ros__parameters

    @property
    def torque_limit_text(self) -> str:
        """As the runner writes it in summary.json['torque_limit']."""
        if self.torque_limit_upper_Nm is None:
            return 'none'
        return f'{self.torque_limit_upper_Nm[0]:g} N m'

    @property
    def label(self) -> str:
        return f'{self.controller.upper()} ({self.scenario})'


@dataclass
class RunRecord:
    run_dir: str
    mcap: str
    series: RunSeries
    statuses: list
    settings: RunSettings
    summary: dict                     # summary.json as found (empty if none)
    extras: dict[str, np.ndarray | None]   # aligned on series.time_s, NaN where missing
    metrics: dict


def run_directory(path: str) -> str:
    """A run directory given itself, its bag directory or its .mcap file."""
    path = os.path.abspath(path)
    if os.path.isfile(path) and path.endswith('.mcap'):
        path = os.path.dirname(path)
    if not os.path.isdir(path):
        raise RunDataError(f'{path}: no such run directory')
    if os.path.basename(path) == BAG_DIR_NAME and not os.path.isdir(bag_directory(path)):
        return os.path.dirname(path)        # RUN_DIR/bag given: the run is its parent
    return path


def _read_yaml(path: str):
    try:
        with open(path, encoding='utf-8') as handle:
            return load_yaml(handle)
    except FileNotFoundError:
        return None
    except (OSError, yaml.YAMLError) as error:
        raise RunDataError(f'{path}: cannot read ({error})'.replace('\n', ' ')) from None


def read_summary(run_dir: str) -> dict:
    path = os.path.join(run_dir, 'summary.json')
    try:
        with open(path, encoding='utf-8') as handle:
            data = json.load(handle)
    except FileNotFoundError:
        return {}
    except (OSError, ValueError):
        return {}       # a broken summary is rewritten from the recording
    return data if isinstance(data, dict) else {}


def read_params(run_dir: str) -> dict[str, dict]:
    """``ros__parameters`` per node from RUN_DIR/params/*.yaml."""
    directory = os.path.join(run_dir, 'params')
    result: dict[str, dict] = {}
    if not os.path.isdir(directory):
        return result
    for name in sorted(os.listdir(directory)):
        if not name.endswith(('.yaml', '.yml')):
            continue
        data = _read_yaml(os.path.join(directory, name))
        if not isinstance(data, dict):
            continue
        for node, section in data.items():
            if isinstance(section, dict) and isinstance(section.get('ros__parameters'), dict):
                result.setdefault(str(node).lstrip('/'), {}).update(section['ros__parameters'])
    return result


def torque_limits(plant: dict, summary: dict):
    """(mode, upper, lower) of the plant's actuator limit; the plant node's rules."""
    if plant:
        mode = plant.get('torque_limit_mode', 'symmetric')
        if mode == 'none':
            return 'none', None, None
        upper = [float(v) for v in plant.get('torque_limit_Nm', [TORQUE_LIMIT_NM] * 3)]
        if mode == 'symmetric':
            return mode, upper, [-v for v in upper]
        lower = [float(v) for v in plant.get('torque_limit_lower_Nm', [-v for v in upper])]
        return mode, upper, lower
    upper = (summary.get('metrics') or {}).get('torque_limit_Nm')
    if upper:
        upper = [float(v) for v in upper]
        return 'symmetric', upper, [-v for v in upper]
    return 'none', None, None


def read_settings(run_dir: str, summary: dict) -> RunSettings:
    params = read_params(run_dir)
    plant = params.get('plant', {})
    controller = params.get('controller', {})
    mode, upper, lower = torque_limits(plant, summary)

    def first(*values):
        return next((v for v in values if v is not None), None)
    return RunSettings(
        scenario=str(first(summary.get('scenario'),
                           os.path.basename(os.path.normpath(os.path.abspath(run_dir))))),
        controller=str(first(controller.get('controller'), summary.get('controller'), 'unknown')),
        mode=first(plant.get('mode'), summary.get('mode')),
        control_rate_hz=first(plant.get('control_rate_hz'), summary.get('control_rate_hz')),
        duration_s=first(plant.get('duration_s'), summary.get('duration_s')),
        torque_limit_upper_Nm=upper, torque_limit_lower_Nm=lower, torque_limit_mode=mode,
        params=params)


def _aligned(by_stamp: dict, stamps_ns: np.ndarray) -> np.ndarray | None:
    if not by_stamp:
        return None
    missing = (np.nan, np.nan, np.nan)
    return np.array([by_stamp.get(int(s), missing) for s in stamps_ns], dtype=float)


def load_run(path: str, recover: bool = False) -> RunRecord:
    """Everything a report or a comparison needs from one run directory.

    ``recover``: read an unfinalized (crashed) recording up to its last chunk.
    """
    run_dir = run_directory(path)
    mcap = find_mcap(run_dir)
    # One pass over the file for every topic the report shows.
    stamped, messages = read_stamped(run_dir, SERIES_TOPICS + tuple(EXTRA_TOPICS.values()),
                                     recover, [contract.PLANT_STATUS])
    series = series_from(stamped, run_dir)
    statuses = messages[contract.PLANT_STATUS.name]
    summary = read_summary(run_dir)
    settings = read_settings(run_dir, summary)
    stamps_ns = np.round(series.time_s * 1e9).astype(np.int64)
    extras = {key: _aligned(stamped[topic.name], stamps_ns)
              for key, topic in EXTRA_TOPICS.items()}
    run_metrics = compute_metrics(series, None if settings.torque_limit_upper_Nm is None
                                  else np.array(settings.torque_limit_upper_Nm))
    return RunRecord(run_dir=run_dir, mcap=mcap, series=series, statuses=statuses,
                     settings=settings, summary=summary, extras=extras, metrics=run_metrics)
