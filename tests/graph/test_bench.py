"""Smoke test of the benchmark: it runs and emits valid JSON (no timing assertions)."""

from __future__ import annotations

import json
import math
import os
import subprocess

import pytest
from helpers import REPO_ROOT

KEYS = ('floor_rtt_median_ms', 'cycle_median_ms_100hz', 'cycle_median_ms_1khz', 'ratio_100hz',
        'ratio_1khz', 'rtf_100hz', 'rtf_1khz', 'startup_s', 'recorder_lost_1khz')


@pytest.mark.timing
def test_bench_quick_emits_the_figures_as_json():
    result = subprocess.run([os.path.join(REPO_ROOT, 'scripts', 'bench.sh'), '--quick', '--json'],
                            capture_output=True, text=True, timeout=600, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stderr
    figures = json.loads(result.stdout)
    for key in KEYS:
        assert isinstance(figures[key], (int, float)), key
    assert figures['machine']['cores'] >= 1
    assert figures['steps_100hz'] == 201 and figures['steps_1khz'] == 501
    assert set(figures['targets']) >= {'rtf_ge_10_100hz', 'zero_recorder_loss_1khz'}
    events = figures['message_events_per_step_100hz']
    # The plant sends its eight outputs each step; it receives the torque and the guidance
    # command each step, and an acknowledgement every ack_every_steps (10).
    assert events['plant']['sent'] == 8.0
    assert events['plant']['received'] == 2.0 + (201 // 10) / 201
    assert events['controller']['received'] == 3.0 + (201 // 10) / 201
    budget = figures['step_budget_100hz']
    assert set(budget) == {'plant', 'guidance', 'controller', 'recorder'}
    for part in budget.values():
        # A quick run steps 200 times: its stepping CPU (the run's minus a 1-step run's) is
        # within the start-up's run-to-run spread, so only its presence is checked here.
        assert math.isfinite(part['cpu_ms']) and part['compute_ms'] > 0
        assert part['threads_ms'] and 'main' in part['threads_ms']
        assert math.isfinite(part['voluntary_switches'] + part['involuntary_switches'])
