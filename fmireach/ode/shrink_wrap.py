"""Shrink wrapping: absorb a Taylor model's remainder into its polynomial by enlarging the domain.

Reference: Berz & Makino, "Suppression of the wrapping effect by Taylor
model-based verified integrators: long-term stabilization by shrink wrapping"
(2005); Bünger, "Shrink wrapping for Taylor models revisited" (Numerical
Algorithms, 2018). Long horizons blow up when interval remainders are pushed
through the flow on their own (the wrapping effect); after shrink wrapping the
uncertainty lives in the polynomial, which the next step transports exactly.

Proof used here (a Krawczyk-type fixed-point argument). Let ``p`` be the
polynomial of the square block of rows ``S`` (one row per domain variable),
``r`` its symmetric remainder radius, ``A ~ (Dp(0))^-1`` and ``M`` an upper
bound of ``|I - A Dp(eta)|`` over the enlarged box ``(1 + d)[-1, 1]^n``. If
``|A| r + M d <= d`` (componentwise, ``d > 0``), then for every ``xi`` in the box
and ``e`` with ``|e| <= r`` the map ``delta -> delta - A (p(xi + delta) - p(xi) - e)``
sends ``[-d, d]`` into itself (mean-value form), so by Brouwer it has a fixed
point; ``M d < d`` gives spectral radius of ``M`` below 1, so ``A`` is regular and
``p(xi + delta) = p(xi) + e``. Hence ``{p(xi) + e}`` is contained in
``{p((1 + d) xi')}``: the polynomial with variable ``j`` scaled by ``1 + d_j``,
no remainder beyond rounding. Rows outside ``S`` keep their remainder, widened
by ``|Dp_i| d`` for the moved point.
"""

from __future__ import annotations

import numpy as np

from fmireach.arith.rounding import ETA, add_up, down, gamma_up, mul_down, mul_up, sub_down, sub_up, sum_up, up
from fmireach.arith import tmarray as tm

_TRIES = 6


def _abs_matmul_up(p, q):
    """Return an upper bound of ``p @ q`` for non-negative ``p``, ``q``."""
    return up(up(p @ q) * up(1.0 + 2.0 * gamma_up(p.shape[-1] + 1)))


def _derivative_bounds(b: tm.Basis, c, grow: float, linear: bool):
    """Return upper bounds of ``|d p_i / d xi_j|`` over ``(1 + grow)[-1, 1]^n`` (nonlinear part only unless ``linear``)."""
    deg = b.degrees
    keep = deg >= (1 if linear else 2)
    scale = up(np.power(up(1.0 + grow), np.maximum(deg - 1, 0)) * up(1.0 + 4.0 * gamma_up(b.order + 1)))
    w = np.abs(c[:, keep])[:, None, :] * (scale[keep] * b.exponents[keep].T)[None, :, :]
    return up(up(w.sum(axis=2)) * up(1.0 + 2.0 * gamma_up(b.ncoef + 1)))


#: A pivot must beat the runner-up by this fraction of the largest row norm to be taken without LAPACK.
_CLEAR_PIVOT = 1e-6


def block_rows(lin: np.ndarray) -> np.ndarray:
    """Return the sorted rows ``S``: the first ``n`` pivots of a column-pivoted QR of ``lin.T`` (LAPACK's dgeqp3).

    ``lin`` is ``(m, n)`` with ``m >= n``. Each pivot is the row of largest norm
    orthogonal to those chosen (Businger and Golub, 1965). They are found here by
    Householder steps in numpy when every pivot beats the runner-up by
    ``_CLEAR_PIVOT`` of the largest norm: LAPACK's own norm updates err by about
    ``sqrt(eps)`` of a norm, so it picks the same rows. Otherwise (ties, near
    ties) LAPACK decides, through scipy.
    """
    m, n = lin.shape
    if m == n:
        return np.arange(n)
    r = np.array(lin.T, dtype=np.float64)  # columns are the candidates
    margin = _CLEAR_PIVOT * float(np.max(np.sqrt((r * r).sum(axis=0))))
    free = np.ones(m, dtype=bool)
    chosen = []
    for i in range(n):
        norms = np.where(free, np.sqrt((r[i:] * r[i:]).sum(axis=0)), -np.inf)
        best, second = np.argsort(-norms, kind="stable")[:2]
        if not norms[best] - norms[second] > margin:
            chosen = None
            break
        chosen.append(int(best))
        free[best] = False
        x = r[i:, best]
        v = x.copy()
        v[0] += np.copysign(np.sqrt(x @ x), x[0])
        r[i:] -= np.outer(v, (2.0 / (v @ v)) * (v @ r[i:]))
    if chosen is None:
        import scipy.linalg  # near ties only: LAPACK's choice (scipy.linalg is a slow import)

        chosen = scipy.linalg.qr(lin.T, pivoting=True, mode="economic")[2][:n]
    return np.sort(np.asarray(chosen, dtype=np.int64))


def shrink_wrap(b: tm.Basis, c, lo, hi):
    """Return ``(c, lo, hi)`` with the remainder absorbed, or None when it cannot be proved.

    Returns Z such that X ⊆ Z for the set X of values of the input Taylor
    models, over new domain variables (the old ones are rescaled).
    """
    n, m = b.nvars, c.shape[0]
    if n == 0 or m < n or b.order < 1:
        return None
    mid = 0.5 * lo + 0.5 * hi
    c = c.copy()
    c0 = c[:, 0] + mid
    shift_err = mul_up(np.abs(c0), 2.0**-53)
    r = np.maximum(add_up(sub_up(hi, mid), shift_err), add_up(sub_up(mid, lo), shift_err))
    c[:, 0] = c0
    lin = c[:, 1:1 + n]
    rows = block_rows(lin)
    others = np.setdiff1d(np.arange(m), rows)
    L = lin[rows]
    try:
        A = np.linalg.inv(L)
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(A)):
        return None
    absA = np.abs(A)
    # |I - A L| with the rounding of the product bounded by gamma_n |A| |L|
    resid = add_up(up(np.abs(np.eye(n) - A @ L) * up(1.0 + 4.0 * 2.0**-53)),
                   up(_abs_matmul_up(absA, np.abs(L)) * gamma_up(n + 1)))
    s = np.maximum(_abs_matmul_up(absA, r[rows]), ETA)
    d = s
    for _ in range(_TRIES):
        grow = float(np.max(d))
        if not grow < 1.0:
            return None
        M = add_up(resid, _abs_matmul_up(absA, _derivative_bounds(b, c[rows], grow, linear=False)))
        d_new = add_up(s, _abs_matmul_up(M, d))
        if np.all(d_new <= d):
            break
        d = up(d_new * 1.5)
    else:
        return None
    grow_lo = down(1.0 + d)
    grow_hi = up(1.0 + d)
    fl = np.ones(b.ncoef)
    fh = np.ones(b.ncoef)
    for j in range(n):
        e = b.exponents[:, j]
        for _ in range(int(e.max())):
            more = e > 0
            fl = np.where(more, mul_down(fl, grow_lo[j]), fl)
            fh = np.where(more, mul_up(fh, grow_hi[j]), fh)
            e = e - more
    fm = 0.5 * fl + 0.5 * fh
    fr = np.maximum(sub_up(fh, fm), sub_up(fm, fl))
    cn = c * fm
    err = add_up(sum_up(np.abs(cn) * 2.0**-53 + mul_up(np.abs(c), fr), axis=1), b.ncoef * ETA)
    new_lo = -err
    new_hi = err.copy()
    if len(others):
        moved = _abs_matmul_up(_derivative_bounds(b, c[others], float(np.max(d)), linear=True), d)
        extra = add_up(r[others], moved)
        new_lo[others] = sub_down(new_lo[others], extra)
        new_hi[others] = add_up(new_hi[others], extra)
    return cn, down(new_lo), up(new_hi)
