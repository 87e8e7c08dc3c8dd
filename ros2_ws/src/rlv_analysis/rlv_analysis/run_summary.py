"""summary.json: composed and written in one place (no ROS graph).

The runner calls ``summarise`` once its run has ended (with the run's timing
and verdict); ``scripts/report.sh`` refreshes the metrics of the same document
with ``refreshed`` (or composes it from the recording where the runner could
not). Both write it with ``write``. The run's settings come from its
``settings.json`` (``rlv_common.run_settings``), never from ``params/``.
"""

from __future__ import annotations

import json
import os

from rlv_recording.run_layout import find_mcap

from rlv_analysis.metrics import compute_metrics
from rlv_analysis.run_data import published_and_recorded, published_counts, series_digest
from rlv_common.files import write_atomic
from rlv_common.run_settings import RunSettings

SUMMARY_FILE = 'summary.json'
# Plant status values that are not counters: timing and bookkeeping of the run.
NOT_COUNTERS = ('stepping_wall_s', 'startup_wall_s', 'sim_time_s', 'period_ns', 'final_step',
                'recorder_in_window')


def status_values(statuses: list) -> tuple[str | None, dict]:
    """(message, key -> value) of the plant's final status (None, {} without one)."""
    final = statuses[-1] if statuses else None
    return (final.message if final else None,
            {item.key: item.value for item in final.values} if final else {})


def plant_counters(values: dict) -> dict:
    """The counters of the plant's final status values."""
    return {key: value for key, value in values.items()
            if not key.startswith('published:') and key not in NOT_COUNTERS}


def metrics_of(series, settings: RunSettings) -> dict:
    """The run's metrics, judged against the limit the plant applied."""
    import numpy as np
    upper = settings.torque_limits.upper_Nm
    return compute_metrics(series, None if upper is None else np.array(upper))


def summarise(run_dir: str, settings: RunSettings, series, statuses: list,
              timing: dict | None = None, engine: str = 'graph',
              recorded: dict[str, int] | None = None, recover: bool = False) -> dict:
    """What summary.json holds: the settings, the plant's last word, metrics, digest,
    recorded against published messages; ``timing`` (wall, start-up, stepping) where the
    runner measured it. ``recorded``: messages per topic of a run held in memory (the
    direct engine without a bag); else they are counted in the run's MCAP."""
    final_message, values = status_values(statuses)
    if recorded is None:
        counts = published_and_recorded(run_dir, recover, statuses=statuses)
    else:
        counts = {topic: (published, recorded.get(topic, 0))
                  for topic, published in published_counts(statuses).items()}
    summary = {
        **settings.summary_fields(),
        'engine': engine,
        'plant_final_status': final_message,
        'plant_counters': plant_counters(values),
    }
    if timing is not None:
        summary['timing'] = timing
    summary.update({
        'metrics': metrics_of(series, settings),
        'state_digest_sha256': series_digest(series),
        'messages': {topic: {'published': published, 'recorded': recorded}
                     for topic, (published, recorded) in counts.items()},
        'recorded_equals_published': all(published == recorded
                                         for published, recorded in counts.values()),
        'mcap': find_mcap(run_dir) if recorded is None else None,
    })
    return summary


def read(run_dir: str) -> dict:
    """summary.json as found ({} when absent or unreadable: it is rewritten then)."""
    try:
        with open(os.path.join(run_dir, SUMMARY_FILE), encoding='utf-8') as handle:
            data = json.load(handle)
    except (OSError, ValueError, RecursionError):
        return {}
    return data if isinstance(data, dict) else {}


def refreshed(run_dir: str, settings: RunSettings, series, statuses: list,
              summary: dict, recover: bool = False) -> dict:
    """``summary`` with the metrics computed anew; composed from the recording when the
    runner left none (its verdict and timing stay those of the runner; ``recover``: the
    recording is read as the report read it)."""
    if not summary:
        return summarise(run_dir, settings, series, statuses, recover=recover)
    return {**summary, 'metrics': metrics_of(series, settings)}


def write(run_dir: str, summary: dict) -> str:
    path = os.path.join(run_dir, SUMMARY_FILE)
    write_atomic(path, json.dumps(summary, indent=2, allow_nan=True) + '\n')
    return path
