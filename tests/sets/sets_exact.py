"""Exact rational arithmetic and strategies shared by the set tests.

Containment is checked by exhibiting an exact witness: a point ``x`` lies in
``{c + G xi}`` when a coefficient vector with ``|xi_j| <= 1`` reproduces it in
``fractions.Fraction`` arithmetic. Operations keep column order and append
diagonal columns, so the witness is the input's coefficients followed by
exactly computed ratios on the appended diagonal.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import strategies as st

from fmireach.sets import Zonotope


def fr(x) -> list:
    """Return a float array as a nested list of Fractions (exact)."""
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 0:
        return Fraction(float(a))
    return [fr(v) for v in a]


def matvec(m, v) -> list:
    """Return the exact product of a Fraction matrix (list of rows) and vector."""
    return [sum((a * b for a, b in zip(row, v)), Fraction(0)) for row in m]


def vadd(a, b) -> list:
    return [x + y for x, y in zip(a, b)]


def vsub(a, b) -> list:
    return [x - y for x, y in zip(a, b)]


def exact_point(z: Zonotope, xi) -> list:
    """Return c + G xi exactly for float coefficients xi."""
    return vadd(fr(z.center), matvec(fr(z.generators), fr(xi)))


def diag_witness_ok(z: Zonotope, x, xi_head) -> bool:
    """Return whether x = c + G[:, :k] xi_head + D eta with |eta| <= 1, D the trailing n x n diagonal block.

    Exact: the trailing block must be diagonal and each residual coordinate at
    most its diagonal entry in absolute value.
    """
    n, k = z.dim, len(xi_head)
    g = z.generators
    tail = g[:, k:]
    assert tail.shape[1] == n, f"expected {n} appended diagonal columns, got {tail.shape[1]}"
    assert np.all(tail == np.diag(np.diag(tail)))
    head = Zonotope(z.center, g[:, :k]) if k else Zonotope(z.center, np.zeros((n, 0)))
    residual = vsub(x, exact_point(head, xi_head)) if k else vsub(x, fr(z.center))
    return all(abs(r) <= Fraction(float(abs(tail[i, i]))) for i, r in enumerate(residual))


def exact_inside_2d3d(center, gens, x):
    """Return whether x lies in the zonotope (n <= 3) by exact half-spaces; None if it has no interior.

    Coordinates that no generator moves must equal the centre; the rest must
    form a full-dimensional zonotope, whose facet normals are exact cross
    products of generators.
    """
    center, gens = np.asarray(center), np.asarray(gens)
    flat = ~np.any(gens != 0.0, axis=1)
    if any(x[i] != Fraction(float(center[i])) for i in np.flatnonzero(flat)):
        return False
    c = fr(center[~flat])
    g = [fr(col) for col in gens[~flat].T]
    y = vsub([v for v, f in zip(x, flat) if not f], c)
    n = len(c)
    if n == 0:
        return True
    if n == 1:
        return abs(y[0]) <= sum((abs(v[0]) for v in g), Fraction(0))
    if n == 2:
        normals = [[-v[1], v[0]] for v in g]
    else:
        normals = []
        for i in range(len(g)):
            for j in range(i + 1, len(g)):
                a, b = g[i], g[j]
                normals.append([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])

    def dot(a, b):
        return sum((p * q for p, q in zip(a, b)), Fraction(0))

    support = [(a, sum((abs(dot(a, v)) for v in g), Fraction(0))) for a in normals if any(a)]
    if not any(h > 0 for _, h in support):
        return None
    return all(abs(dot(a, y)) <= h for a, h in support)


def exact_slack(center, gens, x) -> Fraction:
    """Return min over facet candidates of (h(a) - |a.y|)/(|a|_1 (|y|_1 + sum |g|_1)), exact (n = 2)."""
    c = fr(center)
    g = [fr(col) for col in np.asarray(gens).T]
    y = vsub(x, c)
    scale = sum((abs(v) for v in y), Fraction(0)) + sum((abs(e) for v in g for e in v), Fraction(0))
    best = None
    for v in g:
        a = [-v[1], v[0]]
        norm = abs(a[0]) + abs(a[1])
        if norm == 0:
            continue
        h = sum((abs(a[0] * w[0] + a[1] * w[1]) for w in g), Fraction(0))
        s = (h - abs(a[0] * y[0] + a[1] * y[1])) / (norm * scale)
        best = s if best is None else min(best, s)
    return best


def floats(lo_exp: int = -30, hi_exp: int = 30):
    """Return a strategy of finite floats with magnitudes within 2**lo_exp .. 2**hi_exp (or zero), both signs."""
    mag = st.floats(min_value=2.0**lo_exp, max_value=2.0**hi_exp, allow_nan=False, allow_infinity=False)
    return st.one_of(st.just(0.0), mag, mag.map(lambda v: -v))


@st.composite
def zonotopes(draw, dims=(1, 4), gens=(0, 6), elements=None):
    """Return a strategy of zonotopes with the given dimension and generator-count ranges."""
    elements = floats() if elements is None else elements
    n = draw(st.integers(*dims))
    p = draw(st.integers(*gens))
    c = draw(st.lists(elements, min_size=n, max_size=n))
    g = draw(st.lists(elements, min_size=n * p, max_size=n * p))
    return Zonotope(c, np.array(g, dtype=np.float64).reshape(n, p))


def coefficient_samples(rng: np.random.Generator, p: int, count: int) -> np.ndarray:
    """Return coefficient vectors in [-1, 1]^p: uniform ones, vertices (all +-1), and the zero vector."""
    uniform = rng.uniform(-1.0, 1.0, size=(count, p))
    corners = rng.choice([-1.0, 1.0], size=(count, p))
    return np.vstack([uniform, corners, np.zeros((1, p))])
