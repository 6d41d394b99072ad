"""Network bounds over a grid of pieces of the tracked variables' box, joined into one affine enclosure.

A DeepZ relaxation of a smooth activation errs by about the square of its
input's width, and the errors of a layer's neurons add up even where the
network's output barely moves (the quadrotor's sigmoid controller: its torque
outputs vary by 0.005 over the benchmark's initial box, their relaxation by
0.7). Cutting a variable's range into ``2^k`` pieces cuts its share of that
error up to about ``4^k``-fold (64 pieces: 0.7 to 0.0125 for the quadrotor),
without splitting the set the integrator carries: the pieces' bounds are
joined into one affine function of the tracked variables, fitted to samples
of the network, plus the largest deviation from it that a piece's zonotope
allows (bounded with outward rounding, so the fit only decides how tight the
result is, never whether it is sound).
"""

from __future__ import annotations

import itertools

import numpy as np

from fmireach.arith.rounding import add_down, add_up, mul_down, mul_up, sub_down, sub_up, two_sum
from fmireach.sets import StructuredZonotope, Zonotope
from fmireach.sets._error_bounds import add_tight_up, matmul_with_error, row_abs_sum_up, sub_tight_up

#: Variables tried as split directions: those with the widest reach into the input, at most this many.
CANDIDATES = 8

#: Network evaluations per tracked variable (plus one) for the least-squares fit of the affine part.
SAMPLES_PER_VARIABLE = 16


def propagate_pieces(network, zonotope: Zonotope, q: int, pieces: int, options) -> StructuredZonotope:
    """Return [M D] over the first ``q`` generators of ``zonotope``: returns Z such that N(x) ∈ Z for every x of it.

    That is, for every ``x = c + G_q xi + G_rest e`` with ``xi`` in ``[-1, 1]^q``
    and ``e`` in the box, ``N(x)`` lies in ``center + M xi`` plus the box. Per
    output, the tighter of the whole box's bound and the pieces' joined bound
    is kept; with ``pieces <= 1``, or when no split direction helps, the
    result is the whole box's (``network.propagate(zonotope).structured(q)``).
    """
    whole = network.propagate(zonotope, options).structured(q)
    counts = _grid(network, zonotope, q, pieces, whole, options)
    if counts is None:
        return whole
    c, G = zonotope.center, zonotope.generators
    a0, a1 = _fit(network, c, G[:, :q], counts)
    lo, hi = None, None
    for mid, rad in _cells(counts):
        part = _restrict(zonotope, q, mid, rad)
        s = network.propagate(part, options).structured(q)
        rl, rh = _deviation(s, a0, a1, mid, rad)
        lo = rl if lo is None else np.minimum(lo, rl)
        hi = rh if hi is None else np.maximum(hi, rh)
    m = 0.5 * lo + 0.5 * hi
    radius = np.maximum(sub_tight_up(hi, m), sub_tight_up(m, lo))
    center, shift = two_sum(a0, m)
    radius = add_tight_up(radius, np.abs(shift))
    better = radius < whole.box_radius
    return StructuredZonotope(np.where(better, center, whole.center),
                              np.where(better[:, None], a1, whole.tracked),
                              np.where(better, radius, whole.box_radius))


def _grid(network, zonotope: Zonotope, q: int, pieces: int, whole: StructuredZonotope, options):
    """Return pieces per tracked variable (powers of two, product at most ``pieces``), or None for no split.

    A variable's score is how much halving its range alone shrinks the
    outputs' boxes, relative to each output's width; the budget goes, one
    doubling at a time, to the variable with the largest score over the square
    of its current count (the relaxation error falls with the width squared).
    """
    if pieces < 2 or q == 0:
        return None
    reach = np.abs(zonotope.generators[:, :q]).sum(axis=0)
    candidates = [int(d) for d in np.argsort(-reach, kind="stable")[:CANDIDATES] if reach[d] > 0]
    scale = np.abs(whole.tracked).sum(axis=1) + whole.box_radius
    scale = np.where(scale > 0, scale, 1.0)
    score = np.zeros(q)
    for d in candidates:
        rad = np.ones(q)
        rad[d] = 0.5
        narrow = network.propagate(_restrict(zonotope, q, np.zeros(q), rad), options).structured(q)
        score[d] = np.sum((whole.box_radius - narrow.box_radius) / scale)
    counts = np.ones(q, dtype=np.int64)
    while 2 * int(np.prod(counts)) <= pieces:
        gain = score / counts.astype(np.float64) ** 2
        d = int(np.argmax(gain))
        if not gain[d] > 0:
            break
        counts[d] *= 2
    return counts if np.prod(counts) > 1 else None


def _cells(counts):
    """Return ``(mid, rad)`` of every piece of the grid of ``[-1, 1]^q``: exact dyadic floats, union the box."""
    axes = [[(-1.0 + (2 * i + 1) / n, 1.0 / n) for i in range(n)] for n in counts.tolist()]
    for combo in itertools.product(*axes):
        yield np.array([m for m, _ in combo]), np.array([r for _, r in combo])


def _restrict(zonotope: Zonotope, q: int, mid, rad) -> Zonotope:
    """Return Z' with first q columns ``G_q diag(rad)``: returns Z' such that {c + G_q xi + G_rest e} ⊆ Z'.

    Over ``xi = mid + rad * xi'`` with ``xi'`` in ``[-1, 1]^q``; the rest unchanged.
    """
    G = zonotope.generators
    p = G.shape[1]
    centre = np.concatenate([mid, np.zeros(p - q)])
    scale = np.diag(np.concatenate([rad, np.ones(p - q)]))
    return Zonotope(centre, scale).affine_map(G, zonotope.center)


def _fit(network, c, Gq, counts):
    """Return ``(a0, a1)``: a least-squares affine fit ``a0 + a1 xi`` of N(c + Gq xi) on seeded samples of the box."""
    q = Gq.shape[1]
    rng = np.random.default_rng(0)
    xi = rng.uniform(-1.0, 1.0, (SAMPLES_PER_VARIABLE * (q + 1), q))
    xi = np.vstack([xi] + [mid[None, :] for mid, _ in _cells(counts)])
    y = network.evaluate(c[None, :] + xi @ Gq.T).astype(np.float64)
    design = np.hstack([np.ones((xi.shape[0], 1)), xi])
    coef = np.linalg.lstsq(design, y, rcond=None)[0]
    return coef[0], coef[1:].T.copy()


def _deviation(s: StructuredZonotope, a0, a1, mid, rad):
    """Return ``(lo, hi)`` with ``s(xi') - a0 - a1 (mid + rad xi')`` in ``[lo, hi]`` for xi' in [-1, 1]^q.

    ``s(xi') = center + M xi' + box``; outward rounding throughout.
    """
    v, err = matmul_with_error(a1, mid)
    base_lo = sub_down(sub_down(s.center, a0), add_up(v, err))
    base_hi = sub_up(sub_up(s.center, a0), sub_down(v, err))
    d_lo = sub_down(s.tracked, mul_up(a1, rad[None, :]))
    d_hi = sub_up(s.tracked, mul_down(a1, rad[None, :]))
    slope = row_abs_sum_up(np.maximum(np.abs(d_lo), np.abs(d_hi)))
    spread = add_up(slope, s.box_radius)
    return sub_down(base_lo, spread), add_up(base_hi, spread)
