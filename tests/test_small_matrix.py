"""rlv_common.small_matrix against numpy/scipy, and a run's state independent of the CPU's
BLAS kernel: the same digest with OpenBLAS forced to its oldest x86-64 kernel (no FMA, no
AVX) as with the one it picks for this machine. Before, the reference run's digest changed
with OPENBLAS_CORETYPE (3x3 inverse and filter products in LAPACK/BLAS)."""

from __future__ import annotations

import json
import os
import subprocess

import numpy as np
import pytest
import yaml
from conftest import REPO_ROOT
from scipy.linalg import expm

from rlv_common import small_matrix

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')


@pytest.mark.unit
def test_products_inverses_and_exponentials_agree_with_numpy():
    rng = np.random.default_rng(8)
    for _ in range(20):
        a, b = rng.normal(size=(3, 3)), rng.normal(size=(3, 4))
        np.testing.assert_allclose(small_matrix.product(a.tolist(), b.tolist()), a @ b,
                                   rtol=1e-14, atol=1e-14)
        spd = a @ a.T + 3 * np.eye(3)
        np.testing.assert_allclose(small_matrix.inverse3(spd.tolist()), np.linalg.inv(spd),
                                   rtol=1e-12)
        generator = rng.normal(scale=3.0, size=(4, 4))
        np.testing.assert_allclose(small_matrix.exponential(generator.tolist()),
                                   expm(generator), rtol=1e-10, atol=1e-12)
    assert small_matrix.exponential([[0.0, 0.0], [0.0, 0.0]]) == [[1.0, 0.0], [0.0, 1.0]]
    with pytest.raises(ValueError, match='singular'):
        small_matrix.inverse3([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]])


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
