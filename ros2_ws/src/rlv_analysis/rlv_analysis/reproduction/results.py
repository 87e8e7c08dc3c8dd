"""The reproduction's runs as results: what each planned spec gave (no ROS graph).

The driver (``rlv_experiments.reproduction``) records the planned runs through the SIL
runner; this module holds what the claims, figures and the report read of each
(``RunResult``), reads a recording (``load_record``) and groups the cases and sweeps
(``collect``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from rlv_recording.run_layout import RunDataError

from rlv_analysis.reproduction.plan import CASE_KEYS, PAPER_CASE_KEYS, RunSpec
from rlv_analysis.run_record import load_run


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


def collect(specs: list[RunSpec], done: dict[str, RunResult]):
    """The cases by key, and the sweep members per group (a point equal to a case is
    that case's run, relabelled with the point's spec)."""
    runs = {key: done[key] for key in (*CASE_KEYS, *PAPER_CASE_KEYS) if key in done}
    sweeps: dict[str, list[RunResult]] = {}
    for spec in specs:
        if spec.group == 'case' or (spec.same_as or spec.key) not in done:
            continue
        base = done[spec.same_as or spec.key]
        member = base if base.spec is spec else RunResult(**{**base.__dict__, 'spec': spec})
        sweeps.setdefault(spec.group, []).append(member)
    return runs, sweeps
