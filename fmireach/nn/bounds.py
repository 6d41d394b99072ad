"""Rounding-error bounds for the network kernels: gamma factors per precision, bounded matrix products.

Two kinds of error are bounded here, both by Higham, "Accuracy and Stability of
Numerical Algorithms" (2002), §3.1 (a dot product of ``n`` terms, summed in any
order, with or without FMA, errs by at most ``gamma(n) * sum |a_i b_i|``):

1. the rounding of our own float64 analysis (``U64``), and
2. the rounding of the network's evaluation in its own precision (``float32`` or
   ``float64``), so that propagated sets also contain what onnxruntime computes,
   not only the real-arithmetic output. Flush-to-zero is allowed for: every
   operation may additionally err by the smallest normal number of its precision.

Transcendental activations in the evaluator are not correctly rounded; the margin
assumed for them (``EVAL_FUNC_REL``, ``EVAL_FUNC_ABS``) is far above the few ulps
of libm and MLAS approximations, and the test suite checks it against onnxruntime.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from fmireach.arith.rounding import U, up

#: Unit roundoff per evaluation precision.
UNIT = {"float64": U, "float32": 2.0**-24}
#: Smallest normal number per precision: the error of one operation that flushes to zero.
TINY = {"float64": 2.0**-1022, "float32": 2.0**-126}
#: Relative error margin assumed for tanh, sigmoid and softplus in the evaluator.
EVAL_FUNC_REL = {"float64": 2.0**-44, "float32": 2.0**-16}
#: Absolute error margin assumed for tanh, sigmoid and softplus in the evaluator.
EVAL_FUNC_ABS = {"float64": 2.0**-50, "float32": 2.0**-20}


@lru_cache(maxsize=None)
def gamma(n, unit: float = U):
    """Return an upper bound of ``gamma(n) = n u / (1 - n u)`` for the unit roundoff ``unit``."""
    nu = up(np.multiply(float(n), unit))
    return float(up(nu / (1.0 - 2.0 * nu)))


#: Inflation factor covering the rounding of any chain of at most ``MAX_CHAIN`` float64 ``+`` and ``*``
#: on non-negative numbers: ``(1 + u)**k <= 1 + 2 k u <= INFLATE`` for ``k <= 2**22``.
INFLATE = 1.0 + 2.0**-30
MAX_CHAIN = 2**22
#: Absolute floor added with the inflation: covers underflow of up to 2**70 operations (each errs by ETA / 2).
FLOOR = 2.0**-1000


def inflate(x, chain: int | None = None):
    """Return an upper bound of the exact value of a non-negative expression computed as ``x``.

    ``x`` must come from at most ``chain`` (default ``MAX_CHAIN``) chained roundings
    of ``+`` and ``*`` on non-negative float64 operands that are themselves upper
    bounds. A known short ``chain`` (a sum of ``n`` terms: ``n``) keeps large
    values tight: the factor is then ``1 + 2 gamma(chain)``.
    """
    if chain is None:
        return x * INFLATE + FLOOR
    return x * _chain_factor(chain) + FLOOR


@lru_cache(maxsize=None)
def _chain_factor(chain: int) -> float:
    """Return ``fl(1 + 2 gamma(max(chain, 3)))``; with its own rounding it still exceeds ``1 + gamma``."""
    return 1.0 + 2.0 * gamma(max(chain, 3))


#: Largest matrix product (multiply-adds) done in one BLAS call; OpenBLAS goes multi-threaded above
#: about 2.6e5, which on the small matrices here costs far more than it saves (by 100x on busy cores).
_GEMM_CHUNK = 2**18


def dot(a, b):
    """Return ``a @ b`` for a matrix ``a`` and a matrix or vector ``b``, in single-threaded chunks."""
    if b.ndim == 1 or a.shape[0] * a.shape[1] * b.shape[1] <= _GEMM_CHUNK:
        return a @ b
    m, k = a.shape
    n = b.shape[1]
    if m >= n:
        step = max(1, _GEMM_CHUNK // max(k * n, 1))
        return np.vstack([a[i : i + step] @ b for i in range(0, m, step)])
    step = max(1, _GEMM_CHUNK // max(m * k, 1))
    return np.hstack([a @ b[:, j : j + step] for j in range(0, n, step)])


def eval_error(magnitude, n_ops: int, precision: str):
    """Return a bound of the evaluator's rounding error on a value of size ``<= magnitude``.

    ``n_ops`` is the length of the longest chain of roundings that formed the
    value (for a dot product of ``k`` terms plus bias: ``k + 1``).
    """
    g = gamma(n_ops, UNIT[precision])
    return up(up(np.multiply(magnitude, g)) + n_ops * TINY[precision])


def func_eval_error(magnitude, precision: str):
    """Return the margin assumed for one transcendental activation of value size ``<= magnitude``."""
    return up(up(np.multiply(magnitude, EVAL_FUNC_REL[precision])) + EVAL_FUNC_ABS[precision])
