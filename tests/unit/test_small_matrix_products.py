"""rlv_common.small_matrix against numpy/scipy (tests/graph/test_small_matrix.py: the
state independent of the BLAS kernel)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from rlv_common import small_matrix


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


