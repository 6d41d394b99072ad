"""Outward rounding: the one place that knows how float64 arithmetic errs.

Everything above this module gets its soundness from two facts used here:

1. IEEE 754 ``+ - * / sqrt`` are correctly rounded (round to nearest), so the
   exact result of one such operation lies within one ulp of the computed
   ``r``: in ``[nextafter(r, -inf), nextafter(r, +inf)]``. Overflow to ``inf``
   and gradual underflow are covered by the same step.
2. The elementary functions of the platform's libm (through numpy) are not
   correctly rounded but are accurate to a few ulps; ``LIBM_ULPS`` is the
   margin assumed for them, and the test suite checks it against mpmath.

Error bounds for sums and dot products follow Higham, "Accuracy and Stability
of Numerical Algorithms" (2002), §3.1: a recursive sum of ``n`` terms in any
order errs by at most ``gamma(n - 1) * sum(|x_i|)`` with
``gamma(k) = k u / (1 - k u)``, ``u = 2**-53``.

All functions work elementwise on numpy arrays and on Python floats.
"""

from __future__ import annotations

import math

import numpy as np

#: Unit roundoff of float64 in round-to-nearest.
U = 2.0**-53
#: Smallest positive subnormal float64: the absolute error floor of underflow.
ETA = 2.0**-1074
#: Largest finite float64.
MAX = float(np.finfo(np.float64).max)
#: Margin, in ulps, assumed for numpy's elementary functions (exp, log, sin, ...).
LIBM_ULPS = 4

_NEG_INF = -np.inf
_POS_INF = np.inf
_BELOW_MAX = float(np.nextafter(MAX, 0.0))


def down(x):
    """Return the next float64 below ``x``: a lower bound of anything that rounded to ``x``."""
    if type(x) is np.float64 or type(x) is float:  # a scalar: math.nextafter is the same step, 3x cheaper
        return np.float64(math.nextafter(x, _NEG_INF))
    return np.nextafter(x, _NEG_INF)


def up(x):
    """Return the next float64 above ``x``: an upper bound of anything that rounded to ``x``."""
    if type(x) is np.float64 or type(x) is float:
        return np.float64(math.nextafter(x, _POS_INF))
    return np.nextafter(x, _POS_INF)


# + - * as operators, not ufuncs: the same IEEE operation on arrays, and on scalars (np.float64, float)
# without a ufunc call's overhead; division stays a ufunc, for which a zero divisor of floats is no exception.


def add_down(a, b):
    """Return a lower bound of the exact ``a + b``."""
    return down(a + b)


def add_up(a, b):
    """Return an upper bound of the exact ``a + b``."""
    return up(a + b)


def sub_down(a, b):
    """Return a lower bound of the exact ``a - b``."""
    return down(a - b)


def sub_up(a, b):
    """Return an upper bound of the exact ``a - b``."""
    return up(a - b)


def mul_down(a, b):
    """Return a lower bound of the exact ``a * b``."""
    return down(a * b)


def mul_up(a, b):
    """Return an upper bound of the exact ``a * b``."""
    return up(a * b)


def div_down(a, b):
    """Return a lower bound of the exact ``a / b`` (``b`` non-zero)."""
    return down(np.divide(a, b))


def div_up(a, b):
    """Return an upper bound of the exact ``a / b`` (``b`` non-zero)."""
    return up(np.divide(a, b))


def sqrt_down(a):
    """Return a lower bound of the exact ``sqrt(a)`` for ``a >= 0``."""
    return np.maximum(down(np.sqrt(a)), 0.0)


def sqrt_up(a):
    """Return an upper bound of the exact ``sqrt(a)`` for ``a >= 0``."""
    return up(np.sqrt(a))


def widen_ulps(r, ulps: int = LIBM_ULPS):
    """Return ``(lo, hi)`` with ``lo <= r - ulps*ulp(r)`` and ``hi >= r + ulps*ulp(r)``.

    Used on results of libm functions; the extra ``nextafter`` covers the case
    where ``r +- ulps*ulp(r)`` crosses into a binade with a coarser spacing. An
    infinite ``r`` (an overflowed result) keeps its infinite end and gets the
    finite other end ``+-(MAX - ulps*ulp(MAX))``, since the exact value may lie
    within the margin below the overflow threshold.
    """
    r = np.asarray(r, dtype=np.float64)
    finite = np.clip(r, -MAX, MAX)
    # spacing(MAX) is inf (its upper neighbour overflows); the binade's spacing is that below MAX
    step = ulps * np.spacing(np.minimum(np.abs(finite), _BELOW_MAX))
    with np.errstate(over="ignore"):
        return down(np.where(r == _POS_INF, finite, r) - step), up(np.where(r == _NEG_INF, finite, r) + step)


def gamma_up(n):
    """Return an upper bound of ``gamma(n) = n u / (1 - n u)`` (requires ``n u < 1/2``)."""
    nu = up(np.multiply(n, U))  # n*U is exact for n < 2**53; up() keeps it an upper bound
    return up(nu / down(1.0 - nu))


def sum_up(x, axis=None):
    """Return an upper bound of the exact sum of the non-negative array ``x``."""
    x = np.asarray(x, dtype=np.float64)
    n = x.size if axis is None else x.shape[axis]
    s = np.sum(x, axis=axis)
    if n <= 1:
        return s
    # exact <= s + gamma(n-1) * exact  =>  exact <= s / (1 - gamma(n-1)) <= s * (1 + 2 gamma(n-1))
    factor = up(1.0 + 2.0 * gamma_up(n - 1))
    # a sum of non-negative floats is 0 only when every term is: exact
    out = np.where(s == 0.0, 0.0, up(s * factor))
    return out[()] if out.ndim == 0 else out


def abs_sum_up(x, axis=None):
    """Return an upper bound of ``sum(|x_i|)`` (exact absolute values, bounded sum)."""
    return sum_up(np.abs(np.asarray(x, dtype=np.float64)), axis=axis)


def two_sum(a, b):
    """Return ``(s, e)`` with ``s = fl(a + b)`` and ``a + b = s + e`` exactly.

    Dekker's Fast2Sum on the operands ordered by magnitude, which never
    overflows in an intermediate step: exact whenever ``s`` is finite. When
    ``a + b`` overflows, ``e`` is not finite and callers must treat the error
    as unbounded.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    swap = np.abs(b) > np.abs(a)
    big = np.where(swap, b, a)
    small = np.where(swap, a, b)
    with np.errstate(over="ignore", invalid="ignore"):
        s = big + small
        e = small - (s - big)
    if s.ndim == 0:
        return s[()], e[()]
    return s, e
