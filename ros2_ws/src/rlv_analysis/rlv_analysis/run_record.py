"""One recorded run, loaded for reports and comparisons (no ROS graph).

``load_run(RUN_DIR)`` reads the MCAP through :mod:`rlv_analysis.run_data`, the
run's summary.json and its resolved settings (``settings.json``,
``rlv_common.run_settings``), and computes the metrics with
:func:`rlv_analysis.metrics.compute_metrics` (docs/design.md §7, Metrics).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
from rlv_recording.bag_reader import loss_line, say_losses
from rlv_recording.run_layout import BAG_DIR_NAME, RunDataError, bag_directory, find_mcap

from rlv_analysis import run_summary
from rlv_analysis.metrics import RunSeries
from rlv_analysis.run_data import SERIES_TOPICS, read_stamped, series_from
from rlv_common import contract, run_settings
from rlv_common.owned_paths import PathRefused, check_owned_directory
from rlv_common.run_settings import RunSettings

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
class RunRecord:
    run_dir: str
    mcap: str
    series: RunSeries
    statuses: list
    settings: RunSettings             # what every node was started with
    summary: dict                     # summary.json as found (empty if none)
    extras: dict[str, np.ndarray | None]   # aligned on series.time_s, NaN where missing
    metrics: dict
    recovery: str | None = None       # with recover: the line saying what could not be read


def run_directory(path: str) -> str:
    """A run directory given itself, its bag directory or its .mcap file; RunDataError if it
    holds a link out of itself (docs/reliability.md "Path safety")."""
    path = os.path.abspath(path)
    if os.path.isfile(path) and path.endswith('.mcap'):
        path = os.path.dirname(path)
    if not os.path.isdir(path):
        raise RunDataError(f'{path}: no such run directory')
    if os.path.basename(path) == BAG_DIR_NAME and not os.path.isdir(bag_directory(path)):
        path = os.path.dirname(path)        # RUN_DIR/bag given: the run is its parent
    try:
        return check_owned_directory(path)
    except PathRefused as error:
        raise RunDataError(str(error)) from None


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
    recovery = []

    def heard(mcap_path: str, losses: list) -> None:
        say_losses(mcap_path, losses)
        recovery.append(loss_line(mcap_path, losses))
    # One pass over the file for every topic the report shows.
    stamped, messages = read_stamped(mcap, SERIES_TOPICS + tuple(EXTRA_TOPICS.values()),
                                     recover, [contract.PLANT_STATUS], on_loss=heard)
    series = series_from(stamped, run_dir)
    statuses = messages[contract.PLANT_STATUS.name]
    summary = run_summary.read(run_dir)
    try:
        settings = run_settings.read(run_dir)
    except run_settings.SettingsError as error:
        raise RunDataError(str(error)) from None
    stamps_ns = np.round(series.time_s * 1e9).astype(np.int64)
    extras = {key: _aligned(stamped[topic.name], stamps_ns)
              for key, topic in EXTRA_TOPICS.items()}
    # With a sensor model on, the series is the truth and these are what the controller saw.
    measured = bool(stamped[contract.TRUTH_ATTITUDE.name])
    extras['measured_attitude'] = (_aligned(stamped[contract.ATTITUDE.name], stamps_ns)
                                   if measured else None)
    extras['measured_body_rate'] = (_aligned(stamped[contract.BODY_RATE.name], stamps_ns)
                                    if measured else None)
    run_metrics = run_summary.metrics_of(series, settings)
    return RunRecord(run_dir=run_dir, mcap=mcap, series=series, statuses=statuses,
                     settings=settings, summary=summary, extras=extras, metrics=run_metrics,
                     recovery=recovery[0] if recovery else None)
