"""Rigorous error bounds for the float64 linear algebra of the set layer.

Kernels on raw numpy arrays. The bounds follow Higham, "Accuracy and
Stability of Numerical Algorithms" (2002), §3.1 and §3.5: a dot product of
``k`` non-zero terms, evaluated in any order (BLAS blocking, FMA), errs by at
most ``gamma(k) * sum |a_i b_i|`` plus ``k * ETA`` for gradual underflow of the
products. For non-negative terms the computed sum ``s`` of ``k`` products
satisfies ``exact <= (s + k ETA) (1 + gamma(k))``, which turns a float
evaluation of an error bound into a rigorous one.
"""

from __future__ import annotations

import math

import numpy as np

from fmireach.arith.rounding import ETA, MAX, add_up, gamma_up, mul_up, two_sum, up


def _f64(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def nonneg_dot_up(computed, terms):
    """Return an upper bound of an exact sum of ``terms`` products of non-negative floats.

    ``computed`` is the float64 result of that evaluation (any order, one level
    of products, e.g. ``abs(A) @ abs(B)``); ``terms`` its number of products
    (array-like, broadcast). Requires ``terms * u < 1/2``.
    """
    terms = _f64(terms)
    with np.errstate(over="ignore", invalid="ignore"):
        padded = add_up(computed, terms * ETA)  # terms * ETA is exact: a small multiple of ETA
        return np.where(terms > 0, mul_up(padded, add_up(1.0, gamma_up(terms))), computed)


#: Matrices up to this many entries get correctly rounded row sums; larger ones a gamma bound.
_TIGHT_SUM_ENTRIES = 100_000


def row_abs_sum_up(matrix) -> np.ndarray:
    """Return per-row upper bounds of ``sum_j |matrix[i, j]|``; the smallest float64 above it for small matrices.

    Exact sums stay exact either way for rows with at most one non-zero.
    """
    a = np.abs(_f64(matrix))
    if a.size > _TIGHT_SUM_ENTRIES:
        with np.errstate(over="ignore", invalid="ignore"):
            s = np.sum(a, axis=1)
            nonzero = np.count_nonzero(a, axis=1)
            # sums of non-negative floats never underflow inexactly: only the gamma factor is needed
            bound = mul_up(s, add_up(1.0, gamma_up(np.maximum(nonzero - 1, 0))))
        return np.where(nonzero > 1, bound, s)
    out = np.empty(a.shape[0])
    for i, row in enumerate(a.tolist()):
        # fsum is correctly rounded; the sign of the rounded residual says on which side the exact sum lies
        try:
            s = math.fsum(row)
        except OverflowError:
            s = math.inf
        out[i] = s if math.isinf(s) or math.fsum(row + [-s]) <= 0 else math.nextafter(s, math.inf)
    return out


def row_sum_down(matrix) -> np.ndarray:
    """Return per-row lower bounds of ``sum_j matrix[i, j]`` for a non-negative matrix."""
    a = _f64(matrix)
    if a.shape[1] == 0:
        return np.zeros(a.shape[0])
    with np.errstate(over="ignore"):
        s = np.sum(a, axis=1)
    nonzero = np.count_nonzero(a, axis=1)
    shrunk = np.nextafter(s * np.nextafter(1.0 - gamma_up(np.maximum(nonzero - 1, 0)), 0.0), 0.0)
    return np.where(nonzero > 1, np.maximum(shrunk, 0.0), s)


def matmul_with_error(a, b):
    """Return ``(C, E)``: ``C = fl(a @ b)`` and ``E >= |a @ b - C|`` elementwise (exact real product)."""
    a = _f64(a)
    b = _f64(b)
    c = a @ b
    abs_a = np.abs(a)
    abs_b = np.abs(b)
    # the dot product for entry (i, j) has at most min(nnz of row i, nnz of column j) non-zero terms;
    # the row count is cheap and already tight for the sparse maps (projections, diagonals) met here
    terms = np.count_nonzero(abs_a, axis=-1)
    if b.ndim == 2:
        terms = terms[..., None]
    with np.errstate(over="ignore", invalid="ignore"):
        magnitude = nonneg_dot_up(abs_a @ abs_b, terms)
        err = add_up(mul_up(gamma_up(terms), magnitude), terms * ETA)
    return c, np.where(terms > 0, err, 0.0)


def add_tight_up(a, b):
    """Return the smallest float64 ``>= a + b`` (exact real sum), by TwoSum."""
    a = _f64(a)
    b = _f64(b)
    with np.errstate(over="ignore", invalid="ignore"):
        s, e = two_sum(a, b)
        tight = np.where(e > 0, up(s), s)
    # an overflow to -inf still has a finite exact sum above -MAX
    return np.where(np.isneginf(s) & np.isfinite(a) & np.isfinite(b), -MAX, tight)


def sub_tight_up(a, b):
    """Return the smallest float64 ``>= a - b`` (exact real difference), by TwoSum."""
    return add_tight_up(a, -_f64(b))


def add_tight_down(a, b):
    """Return the largest float64 ``<= a + b`` (exact real sum), by TwoSum."""
    return -add_tight_up(-_f64(a), -_f64(b))


def sub_tight_down(a, b):
    """Return the largest float64 ``<= a - b`` (exact real difference), by TwoSum."""
    return -add_tight_up(-_f64(a), _f64(b))
