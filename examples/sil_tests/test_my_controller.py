"""A team's own SIL tests, to copy: the bench's pytest plugin (rlv_sil.pytest_plugin,
loaded by pytest once the workspace is sourced) gives the ``sil_run`` fixture.

    . scripts/env.sh && python -m pytest examples/sil_tests
"""

import numpy as np


def test_case2_tracks_after_8_s(sil_run):
    """The reference scenario in the direct engine (model-in-the-loop, the graph's digest)."""
    run = sil_run('case2', duration_s=10.0)
    assert run.ok, run.failure
    error_deg = np.degrees(np.abs(run.series.attitude_rad - run.series.command_rad))
    assert error_deg[run.series.time_s >= 8.0].max() < 0.5


def test_a_gain_change_stays_within_the_golden_run(sil_run):
    """A golden run and a candidate: here the same gains, so every signal is within."""
    golden = sil_run('case2', duration_s=2.0)
    candidate = sil_run('case2', duration_s=2.0)
    candidate.assert_within(golden.run_dir)
    assert candidate.digest == golden.digest


def test_the_nodes_in_this_process_fly_the_same_run(sil_run):
    """The four nodes under an in-process executor give the direct engine's digest."""
    direct = sil_run('case2', duration_s=1.0)
    in_process = sil_run('case2', duration_s=1.0, engine='in_process')
    assert in_process.ok, in_process.failure
    assert in_process.digest == direct.digest
