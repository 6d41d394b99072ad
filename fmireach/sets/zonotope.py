"""Zonotopes ``{c + G xi : xi in [-1, 1]^p}`` and structured zonotopes ``[M D]``.

Rounding rule: an operation whose float64 evaluation rounds (``affine_map``,
``linear_map``, ``translate``, ``minkowski_sum``) bounds its error per
dimension rigorously (:mod:`fmireach.sets._error_bounds`) and appends exactly ``n``
diagonal generator columns holding those bounds, zero where the evaluation
was exact; the column layout thus depends on shapes only. Column order is
kept by every operation: existing columns stay first and in order, new ones
are appended (the reachability algorithm relies on the first ``q`` columns
tracking the Taylor-model domain variables). ``drop_zero_generators`` removes
the zero columns afterwards when wanted.
"""

from __future__ import annotations

import numpy as np

from fmireach.arith.rounding import add_up, two_sum
from fmireach.errors import DomainError
from fmireach.sets import membership as _membership
from fmireach.sets import reduction as _reduction
from fmireach.sets._error_bounds import add_tight_up, matmul_with_error, row_abs_sum_up, sub_tight_down
from fmireach.sets.protocol import ConvexSet
from fmireach.sets.box import Box

#: Coefficient scale of the sample points: keeps them a verifiable distance inside.
_SAMPLE_SHRINK = 1.0 - 2.0**-20


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


class Zonotope(ConvexSet):
    """The exact set ``{center + generators @ xi : xi in [-1, 1]^p}`` of float64 data, shapes (n,) and (n, p)."""

    def __init__(self, center, generators):
        c = np.array(center, dtype=np.float64).reshape(-1)
        g = np.array(generators, dtype=np.float64)
        if g.ndim == 1 and c.shape[0] == 1:
            g = g.reshape(1, -1)
        if g.ndim != 2 or g.shape[0] != c.shape[0]:
            raise ValueError(
                f"Zonotope: generators must have shape ({c.shape[0]}, p) to match the centre, got {g.shape}"
            )
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(g))):
            raise DomainError("Zonotope: centre and generators must be finite (an operation overflowed float64)")
        self.center = _readonly(c)
        self.generators = _readonly(g)

    @property
    def dim(self) -> int:
        """Return the dimension n; exact."""
        return self.center.shape[0]

    @property
    def ngens(self) -> int:
        """Return the number p of generator columns; exact."""
        return self.generators.shape[1]

    def __repr__(self) -> str:
        return f"{type(self).__name__}(center={self.center.tolist()}, generators={self.generators.tolist()})"

    # ------------------------------------------------------------ maps

    def _with_error(self, center, generators, err) -> Zonotope:
        return Zonotope(center, np.hstack([generators, np.diag(err)]))

    def linear_map(self, matrix) -> Zonotope:
        """Return Z' = {W z} ⊕ error box with n' appended diagonal columns: returns Z' such that W·Z ⊆ Z'."""
        return self.affine_map(matrix)

    def affine_map(self, matrix, offset=None) -> Zonotope:
        """Return Z' with columns W G then m diagonal error columns: returns Z' such that {W z + b : z in Z} ⊆ Z'."""
        w = np.atleast_2d(np.asarray(matrix, dtype=np.float64))
        if w.shape[1] != self.dim:
            raise ValueError(f"Zonotope.affine_map: matrix has {w.shape[1]} columns, the zonotope {self.dim} dimensions")
        with np.errstate(over="ignore", invalid="ignore"):
            c, c_err = matmul_with_error(w, self.center)
            g, g_err = matmul_with_error(w, self.generators)
            err = add_up(c_err, row_abs_sum_up(g_err))
            if offset is not None:
                b = np.asarray(offset, dtype=np.float64).reshape(-1)
                if b.shape[0] != w.shape[0]:
                    raise ValueError(f"Zonotope.affine_map: offset has {b.shape[0]} entries, the matrix {w.shape[0]} rows")
                c, e = two_sum(c, b)
                err = add_tight_up(err, np.abs(e))
        return self._with_error(c, g, err)

    def translate(self, vector) -> Zonotope:
        """Return Z' = (Z + v) with n appended diagonal columns for the centre's rounding: returns Z' such that Z + v ⊆ Z'."""
        v = np.asarray(vector, dtype=np.float64).reshape(-1)
        if v.shape[0] != self.dim:
            raise ValueError(f"Zonotope.translate: vector has {v.shape[0]} entries, the zonotope {self.dim} dimensions")
        with np.errstate(over="ignore", invalid="ignore"):
            c, e = two_sum(self.center, v)
        return self._with_error(c, self.generators, np.abs(e))

    def minkowski_sum(self, other: Zonotope) -> Zonotope:
        """Return Z' with columns [G1 G2] then n diagonal columns: returns Z' such that Z1 ⊕ Z2 ⊆ Z'."""
        if other.dim != self.dim:
            raise ValueError(f"Zonotope.minkowski_sum: dimensions differ ({self.dim} and {other.dim})")
        with np.errstate(over="ignore", invalid="ignore"):
            c, e = two_sum(self.center, other.center)
        return self._with_error(c, np.hstack([self.generators, other.generators]), np.abs(e))

    def cartesian_product(self, other: Zonotope) -> Zonotope:
        """Return Z1 × Z2 with block-diagonal columns [G1 0; 0 G2]; exact."""
        top = np.hstack([self.generators, np.zeros((self.dim, other.ngens))])
        bottom = np.hstack([np.zeros((other.dim, self.ngens)), other.generators])
        return Zonotope(np.concatenate([self.center, other.center]), np.vstack([top, bottom]))

    def project(self, dims) -> Zonotope:
        """Return the projection on the coordinates ``dims`` (in that order), columns kept; exact."""
        idx = np.asarray(dims, dtype=np.int64).reshape(-1)
        return Zonotope(self.center[idx], self.generators[idx])

    def drop_zero_generators(self, keep: int = 0) -> Zonotope:
        """Return the zonotope without all-zero columns after the first ``keep``; exact."""
        nonzero = np.any(self.generators != 0.0, axis=0)
        nonzero[:keep] = True
        return Zonotope(self.center, self.generators[:, nonzero])

    # ------------------------------------------------------------ bounds

    def interval_hull(self) -> Box:
        """Return the outward-rounded box hull: returns B such that Z ⊆ B."""
        r = row_abs_sum_up(self.generators)
        lo, hi = sub_tight_down(self.center, r), add_tight_up(self.center, r)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise DomainError("Zonotope.interval_hull: the hull overflows float64; the zonotope is too large to box")
        return Box(lo, hi)

    def support_function(self, directions) -> np.ndarray:
        """Return upper bounds of ``d.c + sum_j |d.g_j|`` per direction row: returns h such that h_Z(d) <= h."""
        d = np.asarray(directions, dtype=np.float64)
        single = d.ndim == 1
        d = np.atleast_2d(d)
        if d.shape[1] != self.dim:
            raise ValueError(f"Zonotope.support_function: directions must have {self.dim} columns, got {d.shape[1]}")
        with np.errstate(over="ignore", invalid="ignore"):
            dc, dc_err = matmul_with_error(d, self.center)
            dg, dg_err = matmul_with_error(d, self.generators)
            spread = row_abs_sum_up(add_up(np.abs(dg), dg_err))
            out = add_tight_up(add_tight_up(dc, dc_err), spread)
        return out[0] if single else out

    def membership(self, points) -> np.ndarray:
        """Return +1 proved inside, -1 proved outside, 0 undecided per point (see fmireach.sets.membership)."""
        pts, single = self._as_points(points)
        out = _membership.membership(self.center, self.generators, pts)
        return out[0] if single else out

    def to_zonotope(self) -> Zonotope:
        """Return the zonotope itself; exact."""
        return self

    # ------------------------------------------------------------ samples and pictures

    def sample(self, count: int, rng: np.random.Generator) -> np.ndarray:
        """Return ``count`` points proved inside: ``c + G xi``, xi uniform, a quarter of them near vertices.

        Coefficients are scaled by ``1 - 2**-20`` so that the rounded points
        stay a verifiable distance inside; a point that still cannot be proved
        inside (ill-conditioned or flat zonotope) is replaced by the centre.
        """
        xi = rng.uniform(-1.0, 1.0, size=(count, self.ngens))
        corners = count // 4
        xi[:corners] = rng.choice([-1.0, 1.0], size=(corners, self.ngens))
        xi *= _SAMPLE_SHRINK
        points = self.center + xi @ self.generators.T
        proved = _membership.verify_coefficients(self.center, self.generators, points, xi)
        points[~proved] = self.center
        return points

    def vertices_2d(self) -> np.ndarray:
        """Return the polygon's vertices in counter-clockwise order (n = 2), rounded to float64: for plotting only."""
        if self.dim != 2:
            raise ValueError(f"Zonotope.vertices_2d: needs a 2-dimensional zonotope, this one has {self.dim}")
        g = self.generators[:, np.any(self.generators != 0.0, axis=0)]
        if g.shape[1] == 0:
            return self.center[None, :].copy()
        flip = (g[1] < 0) | ((g[1] == 0) & (g[0] < 0))
        g = np.where(flip, -g, g)
        g = g[:, np.argsort(np.arctan2(g[1], g[0]))]
        start = self.center - g.sum(axis=1)
        steps = np.hstack([2 * g, -2 * g]).T
        return start + np.vstack([np.zeros(2), np.cumsum(steps, axis=0)[:-1]])

    # ------------------------------------------------------------ reduction

    def reduce(self, order: float | None = None, *, max_generators: int | None = None, keep: int = 0) -> Zonotope:
        """Return Girard's order reduction to at most max(order·n, keep + n) columns: returns Z' such that Z ⊆ Z'.

        The first ``keep`` columns are untouched and stay first; the boxed
        generators become ``n`` diagonal columns appended at the end.
        """
        if (order is None) == (max_generators is None):
            raise ValueError("Zonotope.reduce: give exactly one of order and max_generators")
        limit = int(np.floor(order * self.dim)) if max_generators is None else int(max_generators)
        c, g = _reduction.girard(self.center, self.generators, limit, keep)
        return self if g is self.generators else Zonotope(c, g)

    def structured(self, q: int) -> StructuredZonotope:
        """Return [M D]: M the first q columns unchanged, D the boxed rest: returns Z' such that Z ⊆ Z'."""
        if not 0 <= q <= self.ngens:
            raise ValueError(f"Zonotope.structured: q = {q} but the zonotope has {self.ngens} generators")
        return StructuredZonotope(self.center, self.generators[:, :q], _reduction.box_radius(self.generators[:, q:]))


class StructuredZonotope(Zonotope):
    """A zonotope with generators ``[M diag(d)]``: ``M`` (n, q) tracked columns, ``d`` (n,) a box (stored as |d|).

    The paper's structured zonotope ("From Structured Zonotope to Taylor
    Model"); ``q`` need not equal ``n``. Maps return plain ``Zonotope``.
    """

    def __init__(self, center, tracked, box_radius):
        m = np.array(tracked, dtype=np.float64)
        d = np.abs(np.array(box_radius, dtype=np.float64).reshape(-1))
        if m.ndim != 2 or m.shape[0] != d.shape[0]:
            raise ValueError(f"StructuredZonotope: tracked columns {m.shape} and box radius {d.shape} disagree")
        super().__init__(center, np.hstack([m, np.diag(d)]))
        self.tracked = _readonly(m)
        self.box_radius = _readonly(d)

    @property
    def q(self) -> int:
        """Return the number of tracked columns; exact."""
        return self.tracked.shape[1]

    def structured(self, q: int) -> StructuredZonotope:
        """Return itself if q is its own q (exact), else the re-boxed zonotope: returns Z' such that Z ⊆ Z'."""
        return self if q == self.q else super().structured(q)

