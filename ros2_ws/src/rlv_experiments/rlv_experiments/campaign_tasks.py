"""A campaign's work on a Dask worker: one run, flown and judged, as its result fields.

``run_task`` is the one task the client submits per run (``campaign_run``): it writes the
run's scenario, flies it (``rlv_sil.engines``, the graph or the direct engine),
checks that the dispersed values reached the nodes, evaluates the criteria
(``rlv_analysis.criteria``) and returns the row's fields; a Ctrl-C of the client reaches it
through a Dask ``Event`` (``StopFlag``). docs/design.md §10, docs/campaigns.md.
"""

from __future__ import annotations

import os
import shutil
import socket
import threading
import time

import numpy as np
from rlv_recording.run_layout import bag_directory

from rlv_analysis import criteria as run_criteria
from rlv_analysis.campaign_results import metric_columns
from rlv_common import status_file
from rlv_common.exit_codes import EXIT_INTERRUPTED
from rlv_common.files import write_atomic
from rlv_sil import engines
from rlv_sil.engines.direct import load_kernels
from rlv_sil.outcome import FAILURE_INFRASTRUCTURE
from rlv_sil.scenario import load_scenario

# The measured margins a row keeps, per axis, where the criterion stability_margins is judged.
MARGIN_COLUMNS = ('lower_gain_margin_db', 'upper_gain_margin_db', 'phase_margin_deg',
                  'delay_margin_s', 'disk_margin')
STOP_CHECK_S = 0.5                      # a worker's wait on the stop Event, per ask


def _reset_run_dir(run_dir: str) -> None:
    """A retried or resumed run starts clean: only its scenario.yaml survives."""
    os.makedirs(run_dir, exist_ok=True)
    for name in os.listdir(run_dir):
        if name != 'scenario.yaml':
            path = os.path.join(run_dir, name)
            shutil.rmtree(path) if os.path.isdir(path) else os.remove(path)


class StopFlag:
    """The campaign's stop Event, watched by a thread of its own on the worker.

    ``check`` is the run's on_progress callback: it raises KeyboardInterrupt (the
    runner's clean stop) once the client set the Event, and only reads a local flag,
    so a slow or unreachable scheduler can delay a stop but never hold up a run.
    """

    def __init__(self, event_name: str):
        from distributed import Event, get_client
        self.stop = threading.Event()
        self.done = threading.Event()
        try:
            client = get_client()       # the task's thread knows its worker's client
        except ValueError:
            return                      # not on a worker: nothing can ask for a stop
        self.event = Event(event_name, client=client)
        threading.Thread(target=self._watch, name='campaign-stop', daemon=True).start()

    def _watch(self) -> None:
        while not self.done.is_set():
            try:
                if self.event.wait(timeout=STOP_CHECK_S):
                    self.stop.set()
                    return
            except Exception:  # noqa: BLE001 - the scheduler is away: ask again later
                self.done.wait(STOP_CHECK_S)

    def check(self, _status) -> None:
        if self.stop.is_set():
            raise KeyboardInterrupt('campaign stopped')

    def close(self) -> None:
        self.done.set()


def _worker_name() -> str:
    from distributed import get_worker
    try:
        return str(get_worker().address)
    except ValueError:
        return f'{socket.gethostname()}:{os.getpid()}'


def prepare_direct_worker() -> None:
    """A worker's one-time start for direct runs: the compiled kernels and every module a
    run and its row import (seconds once, against ~0.4 s per run)."""
    import scipy.signal  # noqa: F401 - the oscillation metric's filter, 1.3 s to import
    load_kernels()


def run_task(task: dict) -> dict:
    started = time.monotonic()
    fields = _run_task(task)
    fields['task_wall_s'] = time.monotonic() - started     # the run plus the worker's part
    return fields


def _run_task(task: dict) -> dict:
    """One run on a Dask worker: its result fields (status ok/aborted/infrastructure or
    interrupted, failure, metrics, verdicts, margins, digest, counts, wall time, worker).

    ``task['engine']`` direct: the run is held in memory and its row computed from it; its
    MCAP is written only where recordings are kept (a failed run is flown again, recorded:
    the engine is deterministic, so it is the same run)."""
    run_dir = task['run_dir']
    engine = task.get('engine', 'graph')
    fields = {'worker': _worker_name(), 'status': 'infrastructure', 'failure': None,
              'engine': engine}
    stop = None
    try:
        _reset_run_dir(run_dir)
        scenario_file = os.path.join(run_dir, 'scenario.yaml')
        write_atomic(scenario_file, task['scenario_yaml'])
        stop = StopFlag(task['stop_event'])
        scenario = load_scenario(scenario_file)
        record = engine == engines.GRAPH or task['keep_recordings'] == 'all'
        outcome = engines.fly_scenario(scenario, run_dir, report=False,
                                       on_progress=stop.check, engine=engine, record=record)
        if not record and outcome.summary is not None and not _passed(
                task, outcome, _metrics(task, scenario, run_dir, outcome, engine)):
            _reset_run_dir(run_dir)
            outcome = engines.fly_scenario(scenario, run_dir, report=False,
                                           on_progress=stop.check, engine=engine, record=True)
    except Exception as error:  # noqa: BLE001 - no result: an infrastructure failure
        fields['failure'] = f'{type(error).__name__}: {error}'.splitlines()[0]
        return fields
    finally:
        if stop is not None:
            stop.close()
    fields['wall_s'] = outcome.wall_s
    if outcome.exit_code == EXIT_INTERRUPTED:
        return {**fields, 'status': 'interrupted', 'failure': outcome.failure}
    if outcome.summary is None or outcome.failure_kind == FAILURE_INFRASTRUCTURE:
        fields['failure'] = outcome.failure or 'nothing recorded'
        return fields
    try:
        fields['effective'] = effective_sample(run_dir, task.get('sample', {}),
                                               outcome.settings.external_controller)
    except DispersionNotFlown as error:
        fields['failure'] = str(error)
        return fields
    try:
        fields.update(_result_fields(task, run_dir, outcome, _metrics(task, scenario, run_dir,
                                                                      outcome, engine)))
    except Exception as error:  # noqa: BLE001 - a recording that cannot be read
        fields['failure'] = f'cannot evaluate the recording: {error}'.splitlines()[0]
    return fields


class DispersionNotFlown(RuntimeError):
    """A run whose nodes were built with another value than the one sampled for it."""


def effective_sample(run_dir: str, sample: dict, external_controller: bool) -> dict:
    """The sampled key paths as the nodes report they flew them (their status files'
    effective parameters, after defaults and validation); DispersionNotFlown naming the
    first key whose value differs from its sample. An external controller's gains are its
    own: not checked."""
    status_dir = os.path.join(run_dir, 'status')
    effective = {role: (status_file.read(status_dir, role) or {}).get(
        status_file.EFFECTIVE_PARAMETERS) for role in ('plant', 'controller')}
    flown = {}
    for path, sampled in sample.items():
        section, _, name = path.partition('.')
        if section == 'controller_gains':
            role, key = 'controller', name
            if external_controller:
                continue
        elif section == 'plant':
            role, key = 'plant', name
        else:
            role, key = ('controller', 'controller') if path == 'controller' else ('plant', path)
        values = effective[role]
        if values is None:
            raise DispersionNotFlown(f'dispersion {path}: the {role} reported no effective '
                                     f'parameters (status/{role}.json)')
        if key not in values:
            continue        # not a node parameter (e.g. the guidance profile's name)
        value = values[key]
        if not _equal_values(sampled, value):
            raise DispersionNotFlown(f'dispersion {path} did not reach the run: sampled '
                                     f'{sampled!r}, the {role} flew {value!r}')
        flown[path] = value
    return flown


def _equal_values(sampled, flown) -> bool:
    if isinstance(sampled, str) or isinstance(flown, str):
        return sampled == flown
    try:
        sampled_array, flown_array = np.asarray(sampled, float), np.asarray(flown, float)
    except (TypeError, ValueError):
        return sampled == flown
    if sampled_array.shape != flown_array.shape:
        sampled_array = np.broadcast_to(sampled_array, flown_array.shape) \
            if sampled_array.size == 1 else sampled_array
    return sampled_array.shape == flown_array.shape and bool(np.all(sampled_array == flown_array))


def _metrics(task: dict, scenario, run_dir: str, outcome, engine: str) -> dict:
    """The run's metrics the criteria judge: its summary's, and, for the criterion
    stability_margins, the margins of the sampled scenario measured by excitation runs of
    their own (docs/margins.md; kept under run_dir/margins with every recording only)."""
    metrics = outcome.summary['metrics']
    settings = task['criteria'].get(run_criteria.STABILITY_MARGINS)
    if settings is None or outcome.failure is not None:
        return metrics
    if 'stability_margins' not in task:        # measured once, whatever judges it
        from rlv_experiments.margins import Window, scenario_margins
        window = Window(at_s=settings['at_s'], period_s=settings['period_s'],
                        periods=int(settings['periods']), min_hz=settings['min_hz'])
        work_dir = os.path.join(run_dir, 'margins')
        try:
            task['stability_margins'] = scenario_margins(scenario, window,
                                                         settings['amplitude_Nm'], work_dir,
                                                         engine)
        except (RuntimeError, ValueError) as error:
            # An excitation run that fails or a loop without margins: nothing to judge.
            task['stability_margins'] = {}
            task['stability_margins_failure'] = str(error).splitlines()[0]
        if task['keep_recordings'] != 'all':
            shutil.rmtree(work_dir, ignore_errors=True)
    return {**metrics, run_criteria.STABILITY_MARGINS: task['stability_margins']}


def _passed(task: dict, outcome, metrics: dict) -> bool:
    verdicts = run_criteria.evaluate(task['criteria'], metrics, outcome.series)
    return outcome.failure is None and all(verdicts.values())


def _result_fields(task: dict, run_dir: str, outcome, metrics: dict) -> dict:
    summary = outcome.summary
    verdicts = run_criteria.evaluate(task['criteria'], metrics, outcome.series)
    margins = run_criteria.margins(task['criteria'], metrics, outcome.series)
    values = run_criteria.values_of(task['criteria'], metrics, outcome.series)
    counts = summary['messages']
    status = 'ok' if outcome.failure is None else 'aborted'
    measured = {f'stability_margins.{axis}.{key}': value
                for axis, axis_margins in metrics.get(run_criteria.STABILITY_MARGINS,
                                                      {}).items()
                for key, value in axis_margins.items() if key in MARGIN_COLUMNS}
    passed = status == 'ok' and all(verdicts.values())
    if task['keep_recordings'] == 'failed' and passed and os.path.isdir(bag_directory(run_dir)):
        shutil.rmtree(bag_directory(run_dir))     # the whole bag: metadata.yaml too
    return {'status': status, 'failure': outcome.failure, 'passed': passed,
            **{f'pass.{name}': value for name, value in verdicts.items()},
            **{f'margin.{name}': value for name, value in margins.items()},
            **{f'value.{name}': value for name, value in values.items()},
            **{f'limit.{name}': settings['limit']
               for name, settings in task['criteria'].items()},
            **metric_columns(summary['metrics']), **measured,
            'state_digest': summary['state_digest_sha256'],
            'recorded': sum(count['recorded'] for count in counts.values()),
            'published': sum(count['published'] for count in counts.values()),
            'recorded_equals_published': summary['recorded_equals_published']}
