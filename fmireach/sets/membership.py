"""Rigorous point membership in a zonotope: +1 proved inside, -1 proved outside, 0 undecided.

Decision procedure for ``Z = {c + G xi : |xi|_inf <= 1}`` and points ``x``:

1. Interval hull: a point outside the outward-rounded hull is outside (-1).
   Then (unless there are no more facet candidates than generators) the
   minimum-norm coefficients ``pinv(G) (x - c)``, verified as in 3., settle
   most points that lie well inside (+1).
2. Few facet candidates (``C(p, n-1) <= MAX_FACETS`` and a bounded cost of
   computing them, always the case for small ``n`` and ``p``): the
   half-space representation. Every facet normal of a full-dimensional
   zonotope is the generalised cross product ``a`` of ``n - 1`` generators, and
   ``Z = {x : |a.(x - c)| <= h(a) = sum_j |a.g_j|  for every such a != 0}``.
   The normals are computed exactly (integer arithmetic on the float64
   entries), then rounded to float64 with a known error; ``a.(x - c)`` and
   ``h(a)`` are enclosed with rigorous error bounds (:mod:`._error_bounds`). A point
   is inside if every constraint holds on the bounds, outside if one fails on
   them. Margin: a point is undecided only if, for some facet, the slack
   ``h(a) - |a.(x - c)|`` is below about ``n u |a|.|x - c| + (n + p) u h(a)``
   (``u = 2**-53``), i.e. within a few ulps of a facet's hyperplane.
3. Otherwise: per point, a coefficient vector ``xi`` (the minimum-norm
   solution, else a linear program ``min |xi|_inf  s.t.  G xi = x - c``) is
   *verified*: with a basis ``B`` of ``n`` generator columns, an approximate
   inverse ``R`` and ``alpha >= |I - R B|_inf < 1`` (which proves ``B``
   invertible), the exact residual ``r = x - c - G xi`` is corrected by
   ``B^-1 r``, of norm at most ``|R r|_inf / (1 - alpha)``; ``x`` is inside if
   ``|xi|_inf`` plus that bound is at most 1. Outside is proved by a separating
   direction ``d`` (the least-squares residual when ``x - c`` leaves the
   column space of ``G``, normals of random ``n - 1`` generator subsets, else
   the linear program's dual), checked rigorously:
   ``|d.(x - c)| > sum_j |d.g_j|`` on outward bounds. Margin: undecided only
   when the gauge ``min |xi|_inf`` is within about ``n cond(B) u`` of 1.

A zonotope that is not proved full-dimensional has no interior: its points are
never proved inside (0), only proved outside.
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np

from fmireach.arith.rounding import ETA, U, add_up, div_up, gamma_up, mul_up, sub_down, two_sum
from fmireach.sets._error_bounds import (
    add_tight_up,
    matmul_with_error,
    nonneg_dot_up,
    row_abs_sum_up,
    row_sum_down,
    sub_tight_down,
)

#: Largest number of facet candidates for the half-space method (else linear programs).
MAX_FACETS = 50_000
#: Largest integer-arithmetic work (candidates x minors x elimination steps) spent on exact normals.
_MAX_NORMAL_WORK = 3_000_000
#: Random approximate facet normals tried as separating directions before linear programs.
_SAMPLED_NORMALS = 2_000
#: Entries of one point-by-facet block evaluated at once (bounds memory).
_BLOCK = 2_000_000


def membership(center: np.ndarray, generators: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Return +1 (proved inside), -1 (proved outside) or 0 (undecided) per row of ``points``."""
    result = np.zeros(points.shape[0], dtype=np.int8)
    finite = np.all(np.isfinite(points), axis=1)
    center, gens, points, off_flat = _drop_flat_rows(center, generators, points)
    n = center.shape[0]
    radius = row_abs_sum_up(gens)
    lo = sub_tight_down(center, radius)
    hi = add_tight_up(center, radius)
    outside_hull = np.any((points < lo) | (points > hi), axis=1) | off_flat
    result[outside_hull & finite] = -1
    todo = np.flatnonzero((result == 0) & finite)
    if todo.size == 0:
        return result
    if n == 0:
        # every coordinate is fixed and the point matches them all
        result[todo] = 1
        return result
    few_facets = _few_facets(n, gens.shape[1])
    if not (few_facets and math.comb(gens.shape[1], n - 1) <= gens.shape[1]):
        # cheap first (unless the facets are as few as the generators): the minimum-norm
        # coefficients, verified, settle most points well inside
        y, y_err = _difference(points[todo], center)
        with np.errstate(over="ignore", invalid="ignore"):
            xi = y @ np.linalg.pinv(gens).T
        result[todo[_verify_inside(gens, _Basis(gens), y, y_err, xi)]] = 1
        todo = todo[result[todo] == 0]
    if todo.size and few_facets:
        result[todo] = _by_facets(center, gens, points[todo])
    elif todo.size:
        result[todo] = _by_coefficients(center, gens, points[todo])
    return result


def verify_coefficients(center: np.ndarray, generators: np.ndarray, points: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """Return, per point, whether it is proved inside using ``xi`` (rows, |xi| < 1) as approximate coefficients."""
    center, gens, points, off_flat = _drop_flat_rows(center, generators, points, drop_columns=False)
    if center.shape[0] == 0:
        return ~off_flat
    y, y_err = _difference(points, center)
    return _verify_inside(gens, _Basis(gens), y, y_err, xi) & ~off_flat


def _difference(points, center):
    """Return ``(y, e)``: ``y = fl(points - center)`` and ``|e|`` its exact error (TwoSum; inf on overflow)."""
    with np.errstate(over="ignore", invalid="ignore"):
        y, e = two_sum(points, -center)
    return y, np.where(np.isfinite(e), np.abs(e), np.inf)


def _drop_flat_rows(center, generators, points, drop_columns=True):
    """Return the problem without the coordinates every generator leaves fixed, and who leaves them.

    Along such a coordinate the set is the single float64 ``center[i]``, so the
    test there is an exact comparison; zero generator columns are dropped unless told not to.
    """
    flat = ~np.any(generators != 0.0, axis=1)
    off_flat = np.any(points[:, flat] != center[flat], axis=1)
    gens = generators[~flat]
    if drop_columns:
        gens = gens[:, np.any(gens != 0.0, axis=0)]
    return center[~flat], gens, points[:, ~flat], off_flat


# ---------------------------------------------------------------- facets


def _few_facets(n: int, p: int) -> bool:
    count = math.comb(p, n - 1)
    return count <= MAX_FACETS and count * n * (n - 1) ** 3 <= _MAX_NORMAL_WORK


def _exact_normals(gens: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(A, EA)``: float64 facet-normal candidates and bounds of their distance to exact normals.

    Candidate ``a`` is the generalised cross product of ``n - 1`` generators
    (its entries are the signed ``(n-1)``-minors), computed exactly on integers,
    scaled by a power of two and correctly rounded; zero products are dropped.
    """
    n, p = gens.shape
    if n == 1:
        return np.ones((1, 1)), np.zeros((1, 1))
    if n == 2:
        # rotating by 90 degrees is exact in floating point
        return np.stack([-gens[1], gens[0]], axis=1), np.zeros((p, 2))
    ints = _to_integers(gens)
    rows, errors = [], []
    for subset in itertools.combinations(range(p), n - 1):
        cols = [ints[j] for j in subset]
        a = [(-1) ** k * _det([[col[i] for col in cols] for i in range(n) if i != k]) for k in range(n)]
        if any(a):
            shift = max(abs(v).bit_length() for v in a)
            rounded = [v / (1 << shift) for v in a]  # int / int is correctly rounded
            rows.append(rounded)
            errors.append([_up_float(abs(Fraction(v, 1 << shift) - Fraction(r))) for v, r in zip(a, rounded)])
    return np.array(rows, dtype=np.float64).reshape(-1, n), np.array(errors, dtype=np.float64).reshape(-1, n)


def _det(m: list[list[int]]) -> int:
    """Return the determinant of an integer matrix exactly (Bareiss' fraction-free elimination)."""
    m = [row[:] for row in m]
    size = len(m)
    sign, prev = 1, 1
    for k in range(size - 1):
        if m[k][k] == 0:
            swap = next((i for i in range(k + 1, size) if m[i][k] != 0), None)
            if swap is None:
                return 0
            m[k], m[swap] = m[swap], m[k]
            sign = -sign
        for i in range(k + 1, size):
            for j in range(k + 1, size):
                m[i][j] = (m[i][j] * m[k][k] - m[i][k] * m[k][j]) // prev
        prev = m[k][k]
    return sign * m[-1][-1]


def _up_float(x: Fraction) -> float:
    """Return the smallest float64 >= the non-negative rational x."""
    f = float(x)
    return f if Fraction(f) >= x else math.nextafter(f, math.inf)


def _to_integers(gens: np.ndarray) -> list[list[int]]:
    """Return the columns of ``gens`` as integer vectors, all scaled by one power of two (exact)."""
    ratios = [[float(v).as_integer_ratio() for v in col] for col in gens.T]
    scale = max(den for col in ratios for _, den in col)
    return [[num * (scale // den) for num, den in col] for col in ratios]


def _by_facets(center: np.ndarray, gens: np.ndarray, points: np.ndarray) -> np.ndarray:
    normals, normal_err = _exact_normals(gens)
    if normals.shape[0] == 0:
        return _by_coefficients(center, gens, points)
    inside, outside, full_dimensional = _half_spaces(center, gens, points, normals, normal_err)
    if not full_dimensional:
        # not proved full-dimensional: no interior to prove, but the witnesses still prove outside
        return _by_coefficients(center, gens, points)
    return np.where(outside, -1, np.where(inside, 1, 0)).astype(np.int8)


def _half_spaces(center, gens, points, normals, normal_err):
    """Return ``(inside, outside, full_dimensional)`` from the slabs ``|a.(x - c)| <= h(a)``.

    ``normals`` are float64 rows within ``normal_err`` of exact vectors ``a``.
    ``outside[k]``: some slab excludes point k, proved (valid for any ``a``).
    ``inside[k]``: every slab holds on the bounds, which proves membership only
    when the rows are all the facet normals of a full-dimensional zonotope.
    """
    n = center.shape[0]
    q, q_err = matmul_with_error(normals, gens)
    q_err = add_up(q_err, nonneg_dot_up(normal_err @ np.abs(gens), n))
    abs_q = np.abs(q)
    h_hi = row_abs_sum_up(add_up(abs_q, q_err))
    h_lo = row_sum_down(np.maximum(sub_down(abs_q, q_err), 0.0))
    # |a.y - fl(a~.y~)| <= |y~|.(ea + gamma_n |a~|) + |e|.(ea + |a~|) + n ETA, where y = y~ + e exactly
    weight_y = add_up(normal_err, mul_up(gamma_up(n), np.abs(normals)))
    weight_e = add_up(normal_err, np.abs(normals))
    # The hot loop avoids nextafter: for x >= 0 away from underflow, fl(x (1 + 2**-51)) >= x / (1 - u)
    # bounds one rounding from above, and the error sum of 2n products (plus the one addition joining
    # the two matrix products) is inflated once by factor >= (1 + gamma(2n + 1)) / (1 - u)**2, with
    # an absolute (2n + 4) ETA for underflow.
    grow = 1.0 + 2.0**-51
    shrink = 1.0 - 2.0**-51
    factor = float(add_up(add_up(1.0, gamma_up(2 * n + 1)), 2.0**-50))
    floor = (2 * n + 4) * ETA
    inside = np.zeros(points.shape[0], dtype=bool)
    outside = np.zeros(points.shape[0], dtype=bool)
    block = max(1, _BLOCK // normals.shape[0])
    for start in range(0, points.shape[0], block):
        rows = slice(start, start + block)
        y, e = _difference(points[rows], center)
        with np.errstate(over="ignore", invalid="ignore"):
            v = np.abs(y @ normals.T)
            err = (np.abs(y) @ weight_y.T + e @ weight_e.T) * factor + floor
            upper = (v + err) * grow
            lower = (v - err) * shrink
        ok = np.all(np.isfinite(upper), axis=1)
        outside[rows] = np.any(lower > h_hi, axis=1) & ok
        inside[rows] = np.all(upper <= h_lo, axis=1) & ok
    return inside, outside, bool(np.any(h_lo > 0.0))


def _sampled_normals(gens: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """Return float64 normals of ``count`` random ``(n-1)``-subsets of generators (approximate facet normals)."""
    n, p = gens.shape
    subsets = np.argsort(rng.random((count, p)), axis=1)[:, : n - 1]
    blocks = gens[:, subsets].transpose(1, 0, 2)  # (count, n, n - 1)
    left, _, _ = np.linalg.svd(blocks, full_matrices=True)
    return left[:, :, -1]


# ---------------------------------------------------------------- coefficient witnesses (any n)


class _Basis:
    """A verified basis of generator columns: ``R ~ B^-1`` and ``factor >= |B^-1 r|_inf / |R r|_inf``."""

    def __init__(self, gens: np.ndarray):
        n, p = gens.shape
        self.inverse = None
        if p < n:
            return
        import scipy.linalg  # imported on first use: a short run may never need it

        _, _, perm = scipy.linalg.qr(gens, pivoting=True, mode="economic")
        basis = gens[:, perm[:n]]
        try:
            inverse = np.linalg.inv(basis)
        except np.linalg.LinAlgError:
            return
        prod, prod_err = matmul_with_error(inverse, basis)
        eye = np.eye(n)
        dist = np.maximum(add_tight_up(eye, -prod), add_tight_up(prod, -eye))
        alpha = float(np.max(row_abs_sum_up(add_up(dist, prod_err))))
        if not alpha < 1.0:
            return
        self.inverse = inverse
        self.abs_inverse = np.abs(inverse)
        self.factor = float(div_up(1.0, sub_down(1.0, alpha)))


def _verify_inside(gens, basis: _Basis, y, y_err, xi) -> np.ndarray:
    """Return, per row, whether ``y + [-y_err, y_err]`` is proved to equal ``G xi'`` with ``|xi'| <= 1``."""
    if basis.inverse is None:
        return np.zeros(y.shape[0], dtype=bool)
    n = y.shape[1]
    with np.errstate(over="ignore", invalid="ignore"):
        image, image_err = matmul_with_error(xi, gens.T)
        residual = y - image
        residual_bound = add_up(
            add_up(np.abs(residual), mul_up(2 * U, np.abs(residual))), add_up(y_err, image_err)
        )
        correction = nonneg_dot_up(residual_bound @ basis.abs_inverse.T, n)
        total = add_up(np.max(np.abs(xi), axis=1), mul_up(basis.factor, np.max(correction, axis=1)))
    return np.isfinite(total) & (total <= 1.0)


def _verify_outside(gens, y, y_err, directions) -> np.ndarray:
    """Return, per row, whether ``|d.y| > sum_j |d.g_j|`` holds for the row's direction ``d`` on outward bounds."""
    n = y.shape[1]
    with np.errstate(over="ignore", invalid="ignore"):
        dot = np.abs(np.sum(directions * y, axis=1))
        abs_d = np.abs(directions)
        dot_err = add_up(
            nonneg_dot_up(np.sum(abs_d * add_up(mul_up(gamma_up(n), np.abs(y)), y_err), axis=1), n), n * ETA
        )
        proj, proj_err = matmul_with_error(directions, gens)
        support = row_abs_sum_up(add_up(np.abs(proj), proj_err))
        lower = sub_down(dot, dot_err)
    return np.isfinite(lower) & (lower > support)


def _by_coefficients(center: np.ndarray, gens: np.ndarray, points: np.ndarray) -> np.ndarray:
    y, y_err = _difference(points, center)
    basis = _Basis(gens)
    out = np.zeros(points.shape[0], dtype=np.int8)
    pinv = np.linalg.pinv(gens)
    xi = y @ pinv.T
    out[_verify_inside(gens, basis, y, y_err, xi)] = 1
    perp = y - xi @ gens.T
    out[(out == 0) & _verify_outside(gens, y, y_err, perp)] = -1
    todo = np.flatnonzero(out == 0)
    if todo.size and gens.shape[1] >= center.shape[0] > 1:
        # separating directions are cheap to try in bulk; any direction proves what it separates
        normals = _sampled_normals(gens, _SAMPLED_NORMALS, np.random.default_rng(0))
        _, outside, _ = _half_spaces(center, gens, points[todo], normals, np.zeros_like(normals))
        out[todo[outside]] = -1
    for i in np.flatnonzero(out == 0):
        out[i] = _by_linear_program(gens, basis, y[i : i + 1], y_err[i : i + 1])
    return out


def _by_linear_program(gens, basis: _Basis, y, y_err) -> int:
    """Return +1/-1/0 for one point from ``min t  s.t.  G xi = y, -t <= xi_j <= t``, verified."""
    n, p = gens.shape
    cost = np.zeros(p + 1)
    cost[-1] = 1.0
    eye = np.eye(p)
    a_ub = np.block([[eye, -np.ones((p, 1))], [-eye, -np.ones((p, 1))]])
    a_eq = np.hstack([gens, np.zeros((n, 1))])
    bounds = [(None, None)] * p + [(0.0, None)]
    import scipy.optimize  # only points the cheaper tests leave undecided get here; the import is slow

    res = scipy.optimize.linprog(
        cost, A_ub=a_ub, b_ub=np.zeros(2 * p), A_eq=a_eq, b_eq=y[0], bounds=bounds, method="highs"
    )
    if res.status != 0:
        return 0
    xi = res.x[:p]
    if res.x[-1] <= 1.0:
        return 1 if _verify_inside(gens, basis, y, y_err, np.clip(xi, -1.0, 1.0)[None, :])[0] else 0
    direction = np.asarray(res.eqlin.marginals, dtype=np.float64)[None, :]
    return -1 if _verify_outside(gens, y, y_err, direction)[0] else 0
