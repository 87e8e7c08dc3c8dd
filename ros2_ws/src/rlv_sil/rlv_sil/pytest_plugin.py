"""pytest plugin for a team's own SIL tests (entry point ``pytest11``: ``rlv_sil``).

With the workspace sourced (``. scripts/env.sh``) pytest loads it by itself; a test asks
for the ``sil_run`` fixture and flies a scenario::

    def test_my_gains_track(sil_run):
        run = sil_run('case2', controller_gains={'k1': [2.0, 2.0, 2.0]})
        assert run.ok, run.failure
        assert run.metrics['channels']['alpha']['max_abs_error_after_8s_deg'] < 0.5
        run.assert_within('golden/case2')          # signal by signal, compare.sh's rule

``engine`` (``rlv_sil.engines.ENGINES``): ``direct`` (default: model-in-the-loop, the
graph's digest in seconds), ``in_process`` (the four nodes in the test's own process under
an in-process executor) or ``graph`` (the four processes ``scripts/sil.sh`` starts). The
run directory is the test's ``tmp_path``; ``SilRun`` holds the outcome, summary, metrics,
series and digest. examples/sil_tests/ is a test file to copy.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import pytest


@dataclass
class SilRun:
    run_dir: str
    outcome: object            # rlv_sil.outcome.RunOutcome

    @property
    def ok(self) -> bool:
        return self.outcome.failure is None

    @property
    def failure(self) -> str | None:
        return self.outcome.failure

    @property
    def summary(self) -> dict:
        return self.outcome.summary or {}

    @property
    def metrics(self) -> dict:
        return self.summary.get('metrics', {})

    @property
    def series(self):
        """The recorded RunSeries (time, true attitude, command, torques, rates)."""
        return self.outcome.series

    @property
    def digest(self) -> str | None:
        return self.summary.get('state_digest_sha256')

    def assert_within(self, baseline_dir: str, tolerances: dict | str | None = None) -> None:
        """AssertionError naming the first violation unless every recorded signal is within
        tolerance of the run in ``baseline_dir`` (``scripts/compare.sh RUN --baseline``)."""
        assert_within_baseline(self.run_dir, baseline_dir, tolerances)


def assert_within_baseline(run_dir: str, baseline_dir: str,
                           tolerances: dict | str | None = None) -> None:
    """A golden-run comparison as an assertion; ``tolerances``: a tolerance file's path or
    its mapping (signal -> {abs, rel}) over the defaults."""
    from rlv_analysis import golden
    from rlv_analysis.run_record import load_run
    settings = (golden.load_tolerances(tolerances) if isinstance(tolerances, str) or
                tolerances is None else golden.parse_tolerances(tolerances))
    run, baseline = load_run(run_dir), load_run(baseline_dir)
    result = golden.compare_to_baseline(run.series, baseline.series,
                                        round(run.settings.period_s * 1e9),
                                        round(baseline.settings.period_s * 1e9), settings)
    if result['first'] is not None:
        raise AssertionError(f'{run_dir} against {baseline_dir}: '
                             f"{result['first'].line(settings)}")


def fly(scenario: str, run_dir: str, *, engine: str = 'direct', report: bool = False,
        plant: dict | None = None, controller_gains: dict | None = None,
        **overrides) -> SilRun:
    """Fly ``scenario`` (a shipped name or a YAML file) with ``overrides`` (those of
    ``rlv_sil.scenario.apply_overrides``: controller, guidance, duration_s, rate_hz,
    torque_limit, mode, law_torque_limit, controller_command) into ``run_dir``."""
    from rlv_sil import engines
    from rlv_sil import scenario as scenarios
    resolved = scenarios.apply_overrides(scenarios.load_scenario(scenario), plant=plant,
                                         controller_gains=controller_gains, **overrides)
    return SilRun(run_dir, engines.fly_scenario(resolved, run_dir, engine=engine,
                                                report=report))


@pytest.fixture
def sil_run(tmp_path):
    """``sil_run(scenario='case2', *, engine='direct', **overrides) -> SilRun``: each call
    flies one run into its own directory under the test's tmp_path."""
    count = [0]

    def run(scenario: str = 'case2', **options) -> SilRun:
        count[0] += 1
        return fly(scenario, os.path.join(str(tmp_path), f'run{count[0]}'), **options)
    return run
