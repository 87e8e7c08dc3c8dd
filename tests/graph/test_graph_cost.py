"""The graph's cost, measured (issue 27): per-thread CPU and context switches in each node's
status, the profile's layers, and a graph whose guidance runs in the plant's process."""

from __future__ import annotations

import json
import os
import subprocess

import pytest
from helpers import REFERENCE_DURATION_S, REPO_ROOT

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')


def test_guidance_in_the_plants_process_flies_the_same_run(tmp_path, reference_run):
    out = tmp_path / 'run'
    result = subprocess.run([SIL, '--duration', str(REFERENCE_DURATION_S), '--out', str(out),
                             '--no-report', '--one-process', 'plant,guidance'],
                            capture_output=True, text=True, timeout=300, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stderr
    assert (out / 'logs' / 'guidance+plant.log').exists()
    digests = [json.loads((run / 'summary.json').read_text())['state_digest_sha256']
               for run in (out, reference_run)]
    assert digests[0] == digests[1]
    from rlv_common import status_file
    plant = status_file.read(str(out / 'status'), 'plant')
    assert plant['voluntary_switches'] > 0 and plant['thread_cpu_s']['main'] > 0.0
    assert any(kind.startswith('dds') for kind in plant['thread_cpu_s'])


@pytest.mark.timing
def test_the_profile_of_a_short_run_has_every_process_by_layer(tmp_path):
    out = tmp_path / 'profile'
    result = subprocess.run([os.path.join(REPO_ROOT, 'scripts', 'profile.sh'), '--duration',
                             '8', '--out', str(out)], capture_output=True, text=True,
                            timeout=300, stdin=subprocess.DEVNULL)
    if result.returncode != 0 and 'needs ptrace' in result.stderr:
        pytest.skip(f'py-spy cannot attach here: {result.stderr.strip()}')
    assert result.returncode == 0, result.stderr
    figures = json.loads((out / 'profile.json').read_text())
    assert set(figures['layers']) == {'plant', 'guidance', 'controller', 'recorder'}
    for role, layers in figures['layers'].items():
        assert sum(layers.values()) > 0, role
        assert (out / f'{role}.txt').stat().st_size > 0
    assert 'our Python (nodes, stepping, law, plant, bag writer)' in figures['layers']['plant']
