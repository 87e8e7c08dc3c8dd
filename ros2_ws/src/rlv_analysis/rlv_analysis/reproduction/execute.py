"""Running the planned specs through the injected ``run_scenario``, and loading them.

``run_scenario`` is the SIL runner's Python API (provided by rlv_sil, injected by
its caller so that this package does not depend on rlv_sil)::

    run_scenario(base, run_dir, *, duration_s, plant, controller_gains,
                 law_torque_limit_Nm, log_path) -> outcome

with ``outcome.exit_code`` (0 ok, 1 failed, 130 interrupted), ``outcome.failure``
(one line or None), ``outcome.wall_s`` and ``outcome.run_dir``. A run that fails
outside the control loop (a peer lost, a start-up timeout) is recorded again, up to
:data:`RETRIES` times; a plant validity abort is a result and is kept. With
``reuse``, a run directory that already holds a recording is read, not run again.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
from dataclasses import dataclass, field

from rlv_analysis.reproduction.plan import CASE_KEYS, RunSpec
from rlv_analysis.run_data import RunDataError, find_mcap
from rlv_analysis.run_record import load_run
from rlv_common.exit_codes import EXIT_INTERRUPTED

RETRIES = 2                       # a run failing outside the control loop is run again
RESULT_FAILURE = 'plant state invalid'   # the plant stopped on a validity limit: a result
SAVED_OUTCOME = 'reproduce_run.json'


class RunFailed(RuntimeError):
    """A case run that could not be recorded or read: no report without it."""


@dataclass
class RunResult:
    spec: RunSpec
    run_dir: str
    request: dict = field(default_factory=dict)   # the run_scenario arguments
    exit_code: int | None = None
    wall_s: float | None = None
    failure: str | None = None    # the runner's one-line reason when it failed
    retried_after: str | None = None   # the first attempt's failure, if it was repeated
    reused: bool = False
    recovered: bool = False
    record: object = None         # rlv_analysis.run_record.RunRecord
    read_error: str | None = None

    @property
    def metrics(self) -> dict:
        return self.record.metrics

    @property
    def final_status(self) -> str:
        statuses = self.record.statuses if self.record is not None else []
        return statuses[-1].message if statuses else '—'


def is_result(exit_code, failure) -> bool:
    """True for a completed run or a plant validity abort (nothing to repeat)."""
    return exit_code in (0, None) or RESULT_FAILURE in (failure or '')


def saved_outcome(run_dir: str) -> dict | None:
    """The outcome saved beside a reusable recording; None: record the run (again)."""
    try:
        find_mcap(run_dir)
    except RunDataError:
        return None
    try:
        with open(os.path.join(run_dir, SAVED_OUTCOME), encoding='utf-8') as handle:
            saved = json.load(handle)
    except (OSError, ValueError):
        saved = {}
    if not isinstance(saved, dict):
        saved = {}
    if not is_result(saved.get('exit_code'), saved.get('failure')):
        shutil.rmtree(run_dir)    # failed outside the control loop: record it again
        return None
    return saved


def set_aside(run_dir: str, attempt: int) -> None:
    aside = f'{run_dir}.failed-{attempt}'
    if os.path.isdir(run_dir):
        if os.path.exists(aside):
            shutil.rmtree(aside)
        os.replace(run_dir, aside)


def call_runner(run_scenario, spec: RunSpec, run_dir: str, log_path: str):
    """One attempt; exit code 130 (the runner was interrupted) stops everything."""
    outcome = run_scenario(spec.base, run_dir, duration_s=float(spec.duration_s),
                           plant=dict(spec.plant), controller_gains=dict(spec.controller_gains),
                           law_torque_limit_Nm=spec.law_torque_limit_Nm, log_path=log_path)
    if outcome.exit_code == EXIT_INTERRUPTED:
        raise KeyboardInterrupt
    return outcome


def record_run(run_scenario, result: RunResult, log_path: str) -> None:
    """Run the spec, repeating a failure outside the control loop; save the outcome."""
    spec, run_dir = result.spec, result.run_dir
    for attempt in range(1 + RETRIES):
        outcome = call_runner(run_scenario, spec, run_dir, log_path)
        result.exit_code, result.wall_s = outcome.exit_code, outcome.wall_s
        result.failure = (outcome.failure or '').split(' (logs in ')[0].strip() or None
        if is_result(result.exit_code, result.failure) or attempt == RETRIES:
            break
        result.retried_after = result.failure
        print(f'reproduce:     {spec.key} failed outside the control loop '
              f'({result.failure}); recording it again', flush=True)
        set_aside(run_dir, attempt + 1)
    if os.path.isdir(run_dir):
        with open(os.path.join(run_dir, SAVED_OUTCOME), 'w', encoding='utf-8') as handle:
            json.dump({'request': result.request, 'exit_code': result.exit_code,
                       'wall_s': result.wall_s, 'failure': result.failure,
                       'retried_after': result.retried_after}, handle, indent=2)


def load_record(result: RunResult) -> None:
    """Read the recording; an unfinalized one (the recorder died) up to its last chunk."""
    try:
        result.record = load_run(result.run_dir)
    except RunDataError:
        try:
            result.record = load_run(result.run_dir, recover=True)
            result.recovered = True
        except (RunDataError, OSError) as error:
            result.read_error = str(error)
    except OSError as error:
        result.read_error = str(error)


def run_one(run_scenario, spec: RunSpec, work_dir: str, reuse: bool) -> RunResult:
    run_dir = os.path.join(work_dir, spec.key)
    log_path = os.path.join(work_dir, f'{spec.key}.sil.log')
    result = RunResult(spec=spec, run_dir=run_dir, request=spec.request(run_dir, log_path))
    saved = saved_outcome(run_dir) if reuse else None
    if saved is not None:
        result.reused = True
        result.exit_code, result.wall_s = saved.get('exit_code'), saved.get('wall_s')
        result.failure = saved.get('failure')
        result.retried_after = saved.get('retried_after')
    else:
        record_run(run_scenario, result, log_path)
    load_record(result)
    return result


def state_text(result: RunResult) -> str:
    state = ('reused' if result.reused else
             f'exit {result.exit_code}, {result.wall_s or 0.0:.1f} s wall')
    if result.failure:
        state += f'; sil: {result.failure}'
    return state


def execute_plan(specs: list[RunSpec], work_dir: str, reuse: bool,
                 run_scenario) -> tuple[dict[str, RunResult], list[str]]:
    """Record (or reuse) every distinct run, one after the other.

    Returns the results by key and the sweep points dropped for want of a readable
    recording; raises :class:`RunFailed` for an unreadable case run and
    KeyboardInterrupt when a run was interrupted.
    """
    unique = [s for s in specs if s.same_as is None]
    done: dict[str, RunResult] = {}
    dropped: list[str] = []
    for index, spec in enumerate(unique, 1):
        print(f'reproduce: [{index}/{len(unique)}] {spec.key}: {spec.title} '
              f'({spec.duration_s:g} s)', flush=True)
        result = run_one(run_scenario, spec, work_dir, reuse)
        print(f'reproduce:     {state_text(result)}', flush=True)
        if result.record is not None:
            done[spec.key] = result
            continue
        message = f'{spec.key}: cannot read the recording: {result.read_error}'
        if spec.group == 'case':
            raise RunFailed(message)
        print(f'reproduce: error: {message}', file=sys.stderr, flush=True)
        dropped.append(f'{spec.key} ({result.failure or result.read_error})')
    return done, dropped


def collect(specs: list[RunSpec], done: dict[str, RunResult]):
    """The cases by key, and the sweep members per group (a point equal to a case is
    that case's run, relabelled with the point's spec)."""
    runs = {key: done[key] for key in CASE_KEYS if key in done}
    sweeps: dict[str, list[RunResult]] = {}
    for spec in specs:
        if spec.group == 'case' or (spec.same_as or spec.key) not in done:
            continue
        base = done[spec.same_as or spec.key]
        member = base if base.spec is spec else RunResult(**{**base.__dict__, 'spec': spec})
        sweeps.setdefault(spec.group, []).append(member)
    return runs, sweeps
