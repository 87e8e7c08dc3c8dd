"""The soak's checks (on synthetic series, so each can fail) and a short real soak."""

from __future__ import annotations

import json
import os
import subprocess

import pytest
from helpers import REPO_ROOT


@pytest.mark.timing
def test_a_short_real_soak_reports_zero_loss(tmp_path):
    out = tmp_path / 'soak'
    result = subprocess.run([os.path.join(REPO_ROOT, 'scripts', 'soak.sh'), '--minutes', '0.5',
                             '--warmup', '10', '--out', str(out)], capture_output=True,
                            text=True, timeout=300, stdin=subprocess.DEVNULL)
    soak = json.loads((out / 'soak.json').read_text())
    assert soak['run']['failure'] is None, result.stdout + result.stderr
    assert soak['targets']['zero_loss'] and soak['targets']['run_completed']
    assert soak['figures']['recorded'] == soak['figures']['published'] > 0
    assert len(soak['samples']) >= 25
    assert set(soak['samples'][-1]['rss_kib']) == {'plant', 'guidance', 'controller', 'recorder'}
    assert 'targets: rss_growth_lt_5pct' in result.stdout


@pytest.mark.timing
def test_consecutive_runs_are_each_recorded_in_full(tmp_path):
    result = subprocess.run([os.path.join(REPO_ROOT, 'scripts', 'repeat.sh'), '--runs', '2',
                             '--duration', '1', '--out', str(tmp_path)], capture_output=True,
                            text=True, timeout=300, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stdout + result.stderr
    summary = json.loads((tmp_path / 'repeat.json').read_text())
    assert summary['passed'] == 2 and len(summary['distinct_state_digests']) == 1
    assert 'repeat: 2/2 runs of 1 s with recorded = published' in result.stdout
