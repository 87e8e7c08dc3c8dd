"""The pytest plugin users' SIL tests load (rlv_sil.pytest_plugin, entry point pytest11):
the sil_run fixture on every engine, the golden-run assertion, and the example test file
run by pytest as a user runs it."""

from __future__ import annotations

import os
import subprocess
import sys

from helpers import REPO_ROOT


def test_the_three_engines_fly_the_same_run(sil_run):
    runs = {engine: sil_run('case2', duration_s=1.5, engine=engine)
            for engine in ('direct', 'in_process', 'graph')}
    for engine, run in runs.items():
        assert run.ok, (engine, run.failure)
        assert run.series.time_s.size == 151
    assert len({run.digest for run in runs.values()}) == 1
    assert runs['direct'].metrics == runs['graph'].metrics
    assert {engine: run.summary['engine'] for engine, run in runs.items()} == {
        engine: engine for engine in runs}


def test_the_example_tests_pass_under_a_plain_pytest(tmp_path):
    """pytest finds the plugin by its entry point alone (no conftest, no -p)."""
    example = os.path.join(REPO_ROOT, 'examples', 'sil_tests')
    result = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                             '--rootdir', str(tmp_path), example], capture_output=True,
                            text=True, timeout=600, cwd=str(tmp_path),
                            stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stdout + result.stderr
    assert '3 passed' in result.stdout
