"""How a run ends, whichever engine flew it (no rclpy): the outcome, the failure kinds, the
timing figures of summary.json and ``conclude`` (the verdict, the report, FAILED)."""

from __future__ import annotations

import os
import signal
from dataclasses import dataclass

from rlv_analysis import run_summary
from rlv_common.exit_codes import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK
from rlv_common.files import write_atomic
from rlv_common.run_settings import RunSettings

# Whose failure it is: the run's (the plant ended it - a diverging state, a bad torque, a
# crashed law: a result about the controller) or the bench's (recorder, start-up, a node
# killed from outside: the run says nothing about the controller, a retry may give one).
FAILURE_RUN, FAILURE_INFRASTRUCTURE = 'run', 'infrastructure'
FAILED_FILE = 'FAILED'


@dataclass
class RunOutcome:
    exit_code: int                 # EXIT_OK, EXIT_FAILED or EXIT_INTERRUPTED
    failure: str | None            # one-line reason when the run failed
    run_dir: str
    wall_s: float
    summary: dict | None           # what summary.json holds (None: nothing recorded)
    failure_kind: str | None = None    # FAILURE_RUN or FAILURE_INFRASTRUCTURE when failed
    series: object = None          # the recorded RunSeries the summary was computed from
    settings: RunSettings | None = None   # what every node was started with


def describe_exit(code: int) -> str:
    if code is not None and code < 0:
        try:
            return f'killed by {signal.Signals(-code).name}'
        except ValueError:
            return f'killed by signal {-code}'
    return f'exit code {code}'


def plant_failure_kind(exit_code: int, status: dict) -> str:
    """A plant that ended the run itself gave a result, unless the recorder was the peer
    it lost, the graph never started, or something outside killed it."""
    if exit_code < 0 or status.get('lost_peer') == 'recorder' or str(
            status.get('message', '')).startswith(('start-up', 'configuration error')):
        return FAILURE_INFRASTRUCTURE
    return FAILURE_RUN


def run_timing(statuses: list, wall_s: float, startup_s: float | None = None) -> dict:
    """summary.json's timing: wall, start-up (the plant's own figure unless measured from
    the launch), stepping, real-time factors, from the plant's final status."""
    _, values = run_summary.status_values(statuses)
    stepping_s = float(values.get('stepping_wall_s', 'nan'))
    if startup_s is None:
        startup_s = float(values.get('startup_wall_s', 'nan'))
    sim_s = float(values.get('sim_time_s', 'nan'))
    return {'wall_s': wall_s, 'startup_s': startup_s, 'stepping_s': stepping_s,
            'rtf_stepping': sim_s / stepping_s if stepping_s > 0 else float('nan'),
            'rtf_wall': sim_s / wall_s if wall_s > 0 else float('nan')}


def write_run_file(path: str, write, log) -> None:
    """``write()`` a run's own file; a full disk costs that file, not the verdict."""
    try:
        write()
    except OSError as error:
        log(f'warning: cannot write {path}: {error.strerror or error}')


def conclude(run_dir: str, settings: RunSettings, failure: str | None, kind: str | None,
             interrupted: bool, wall_s: float, summary: dict | None, series, *,
             report: bool, on_summary=None, log=lambda line: None) -> RunOutcome:
    """The end of every run, whichever engine flew it: the verdict into summary.json,
    ``on_summary``, the report, FAILED beside the data of a failed run."""
    if summary is not None:
        summary['result'] = 'ok' if failure is None else f'failed: {failure}'
        summary['failure_kind'] = kind
        write_run_file(os.path.join(run_dir, run_summary.SUMMARY_FILE),
                       lambda: run_summary.write(run_dir, summary), log)
        if on_summary is not None:
            on_summary(summary)
        if report:
            write_report_or_warn(run_dir, log)
    if failure is not None:
        # A failed run never looks like a success: the reason sits beside the data.
        path = os.path.join(run_dir, FAILED_FILE)
        write_run_file(path, lambda: write_atomic(path, failure + '\n'), log)
    exit_code = (EXIT_OK if failure is None else EXIT_INTERRUPTED if interrupted
                 else EXIT_FAILED)
    return RunOutcome(exit_code, failure, run_dir, wall_s, summary, kind, series, settings)


def write_report_or_warn(run_dir: str, log) -> None:
    """The run's report.md and figures; a report problem must not hide the verdict."""
    # The report draws with matplotlib: loaded only for runs that want one.
    from rlv_analysis.report import write_report
    try:
        write_report(run_dir)
        log(f'report {os.path.join(run_dir, "report.md")}')
    except Exception as error:  # noqa: BLE001
        log(f'warning: no report: {error}')
