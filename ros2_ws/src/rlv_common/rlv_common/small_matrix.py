"""Small dense matrices in scalar floats, in a fixed order of operations (no numpy).

numpy hands a 3x3 product, inverse or eigen-decomposition to OpenBLAS/LAPACK, whose kernel is
chosen by the CPU (FMA or not, AVX2 or AVX-512) and rounds differently from one kernel to the
next: the same run then leaves a different state digest on another machine (measured: the
reference run's digest changed with OPENBLAS_CORETYPE). The numbers that set a run's state
(the plant's inertia and its inverse, the filters' transitions) are computed here instead,
with IEEE additions and multiplications in a fixed order only, so they are the same bits on
every machine (tests/graph/test_small_matrix.py).

Matrices are lists of row lists of floats.
"""

from __future__ import annotations

import math

Matrix = list[list[float]]


def as_rows(matrix) -> Matrix:
    """Rows of Python floats (from a numpy array or nested sequences)."""
    return [[float(value) for value in row] for row in matrix]


def identity(size: int) -> Matrix:
    return [[1.0 if i == j else 0.0 for j in range(size)] for i in range(size)]


def product(a: Matrix, b: Matrix) -> Matrix:
    """a b, each element summed left to right."""
    columns = len(b[0])
    result = []
    for row in a:
        out = []
        for j in range(columns):
            total = row[0] * b[0][j]
            for k in range(1, len(row)):
                total += row[k] * b[k][j]
            out.append(total)
        result.append(out)
    return result


def scaled(a: Matrix, factor: float) -> Matrix:
    return [[value * factor for value in row] for row in a]


def added(a: Matrix, b: Matrix) -> Matrix:
    return [[x + y for x, y in zip(row_a, row_b)] for row_a, row_b in zip(a, b)]


def inverse3(m: Matrix) -> Matrix:
    """The inverse of a 3x3 matrix by its adjugate (ValueError when singular)."""
    (a, b, c), (d, e, f), (g, h, i) = m
    cofactors = [[e * i - f * h, c * h - b * i, b * f - c * e],
                 [f * g - d * i, a * i - c * g, c * d - a * f],
                 [d * h - e * g, b * g - a * h, a * e - b * d]]
    determinant = a * cofactors[0][0] + b * cofactors[1][0] + c * cofactors[2][0]
    if determinant == 0.0 or not math.isfinite(determinant):
        raise ValueError('matrix is singular')
    return [[value / determinant for value in row] for row in cofactors]


def exponential(m: Matrix) -> Matrix:
    """exp(m) by scaling and squaring of a 20-term Taylor series."""
    norm = max(sum(abs(value) for value in row) for row in m)
    squarings = max(0, int(math.ceil(math.log2(norm))) + 4) if norm > 0.0 else 0
    small = scaled(m, 1.0 / (2.0 ** squarings))
    result = identity(len(m))
    term = identity(len(m))
    for order in range(1, 20):
        term = [[value / order for value in row] for row in product(term, small)]
        result = added(result, term)
    for _ in range(squarings):
        result = product(result, result)
    return result
