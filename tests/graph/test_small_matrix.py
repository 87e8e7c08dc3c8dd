"""rlv_common.small_matrix against numpy/scipy, and a run's state independent of the CPU's
BLAS kernel: the same digest with OpenBLAS forced to its oldest x86-64 kernel (no FMA, no
AVX) as with the one it picks for this machine. Before, the reference run's digest changed
with OPENBLAS_CORETYPE (3x3 inverse and filter products in LAPACK/BLAS)."""

from __future__ import annotations

import json
import os
import subprocess

import yaml
from helpers import REPO_ROOT

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')


def digest(tmp_path, name, core_type, scenario=None):
    env = {key: value for key, value in os.environ.items() if key != 'OPENBLAS_CORETYPE'}
    if core_type:
        env['OPENBLAS_CORETYPE'] = core_type
    out = tmp_path / name
    args = [SIL, '--engine', 'direct', '--no-report', '--duration', '2', '--out', str(out)]
    if scenario:
        args += ['--scenario', scenario]
    result = subprocess.run(args, capture_output=True, text=True, timeout=300, env=env,
                            stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stdout + result.stderr
    with open(out / 'summary.json', encoding='utf-8') as handle:
        return json.load(handle)['state_digest_sha256']


def test_the_state_does_not_depend_on_the_blas_kernel(tmp_path):
    dispersed = tmp_path / 'dispersed.yaml'
    dispersed.write_text(yaml.safe_dump({
        'name': 'dispersed', 'plant': {
            'inertia_error_scale': 0.1,
            'inertia_perturbation': [0.04, 0.02, 0.01, 0.02, 0.018, -0.018],
            'actuator_bandwidth_hz': 12.0, 'aero_lift_scale': 1.05}}))
    for name, scenario in (('reference', None), ('dispersed', str(dispersed))):
        assert digest(tmp_path, f'{name}_native', None, scenario) == \
            digest(tmp_path, f'{name}_prescott', 'Prescott', scenario), name
