"""The summary of a run the recorder node wrote (the graph and the in-process engines)."""

from __future__ import annotations

import os

from rlv_recording.bag_reader import iter_raw_messages
from rlv_recording.run_layout import bag_directory

from rlv_analysis import run_summary
from rlv_analysis.run_data import load_series
from rlv_common import contract
from rlv_common.run_settings import RunSettings
from rlv_sil.outcome import FAILURE_INFRASTRUCTURE, run_timing


def summarise_recording(run_dir: str, settings: RunSettings, wall_s: float,
                        failure: str | None, kind: str | None,
                        launch_time_ns: int | None = None, engine: str = 'graph'):
    """(failure, kind, summary, series): what summary.json holds and the recorded RunSeries,
    from one pass over the bag; a run that recorded nothing, or a bag that cannot be
    summarised, fails as the bench's fault unless the run had already failed."""
    if not os.path.isdir(bag_directory(run_dir)):
        if failure is None:
            failure, kind = 'nothing recorded', FAILURE_INFRASTRUCTURE
        return failure, kind, None, None
    try:
        series, statuses = load_series(run_dir)
        startup_s = None
        if launch_time_ns is not None:
            # Publish time is the plant's wall clock at the first /clock (log time: sim time).
            for _, first_clock in iter_raw_messages(run_dir, [contract.CLOCK.name]):
                startup_s = (first_clock.publish_time - launch_time_ns) * 1e-9
                break
        summary = run_summary.summarise(run_dir, settings, series, statuses,
                                        run_timing(statuses, wall_s, startup_s), engine=engine)
    except Exception as error:  # noqa: BLE001 - the run's verdict must still be given
        if failure is None:
            failure, kind = f'cannot summarise the recording: {error}', FAILURE_INFRASTRUCTURE
        return failure, kind, None, None
    return failure, kind, summary, series
