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

import numpy as np

from fmireach.arith.rounding import ETA, U, up

#: Unit roundoff per evaluation precision.
UNIT = {"float64": U, "float32": 2.0**-24}
#: Smallest normal number per precision: the error of one operation that flushes to zero.
TINY = {"float64": 2.0**-1022, "float32": 2.0**-126}
#: Relative error margin assumed for tanh, sigmoid and softplus in the evaluator.
EVAL_FUNC_REL = {"float64": 2.0**-44, "float32": 2.0**-16}
#: Absolute error margin assumed for tanh, sigmoid and softplus in the evaluator.
EVAL_FUNC_ABS = {"float64": 2.0**-50, "float32": 2.0**-20}


def gamma(n, unit: float = U):
    """Return an upper bound of ``gamma(n) = n u / (1 - n u)`` for the unit roundoff ``unit``."""
    nu = up(np.multiply(float(n), unit))
    return float(up(nu / (1.0 - 2.0 * nu)))


def mul_up(a, b):
    """Return an upper bound of the exact elementwise product of non-negative ``a`` and ``b``."""
    return up(np.multiply(a, b) + ETA)


def add_up(a, b):
    """Return an upper bound of the exact elementwise sum of non-negative ``a`` and ``b``."""
    return up(np.add(a, b))


def absdot_up(a_abs, v):
    """Return an upper bound of the exact product ``a_abs @ v`` of non-negative arrays."""
    n = a_abs.shape[-1] if np.ndim(a_abs) else 1
    s = a_abs @ v
    factor = up(1.0 + 2.0 * gamma(max(n, 1)))
    return up(up(s + n * ETA) * factor)


def row_abs_sum_up(g):
    """Return an upper bound of ``sum_j |g_ij|`` for each row ``i`` of the matrix ``g``."""
    if g.shape[1] == 0:
        return np.zeros(g.shape[0])
    return absdot_up(np.abs(g), np.ones(g.shape[1]))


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
