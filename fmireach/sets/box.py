"""Axis-aligned boxes ``{x : lo <= x <= hi}`` with float64 ends."""

from __future__ import annotations

import itertools

import numpy as np

from fmireach.sets._error_bounds import add_tight_up, matmul_with_error, sub_tight_up
from fmireach.sets.protocol import ConvexSet


class Box(ConvexSet):
    """The exact set ``{x in R^n : lo <= x <= hi}`` of two float64 arrays of shape (n,).

    Both ends must be finite with ``lo <= hi``. ``center`` is a float64 midpoint
    and ``radius`` an upper bound, so that ``[center - radius, center + radius]``
    (exact reals) contains the box.
    """

    def __init__(self, lo, hi):
        lo = np.array(lo, dtype=np.float64).reshape(-1)
        hi = np.array(hi, dtype=np.float64).reshape(-1)
        if lo.shape != hi.shape:
            raise ValueError(f"Box: lo has {lo.size} entries but hi has {hi.size}; give one bound pair per dimension")
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise ValueError(f"Box: bounds must be finite numbers, got lo={lo.tolist()}, hi={hi.tolist()}")
        bad = np.flatnonzero(lo > hi)
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"Box: lower bound {lo[i]} exceeds upper bound {hi[i]} in dimension {i}; swap them")
        lo.setflags(write=False)
        hi.setflags(write=False)
        self.lo = lo
        self.hi = hi

    @property
    def dim(self) -> int:
        """Return the dimension n; exact."""
        return self.lo.shape[0]

    @property
    def center(self) -> np.ndarray:
        """Return a float64 midpoint lying in the box (not necessarily the exact midpoint)."""
        with np.errstate(over="ignore"):
            mid = 0.5 * (self.lo + self.hi)
        mid = np.where(np.isfinite(mid), mid, 0.5 * self.lo + 0.5 * self.hi)
        return np.clip(mid, self.lo, self.hi)

    @property
    def radius(self) -> np.ndarray:
        """Return r with [center - r, center + r] ⊇ box (upper bound, smallest such float64 per dimension)."""
        c = self.center
        return np.maximum(sub_tight_up(self.hi, c), sub_tight_up(c, self.lo))

    def __repr__(self) -> str:
        return f"Box(lo={self.lo.tolist()}, hi={self.hi.tolist()})"

    def membership(self, points) -> np.ndarray:
        """Return +1 inside (closed box) or -1 outside per point; exact, never undecided."""
        pts, single = self._as_points(points)
        inside = np.all((pts >= self.lo) & (pts <= self.hi), axis=1)
        out = np.where(inside, 1, -1).astype(np.int8)
        return out[0] if single else out

    def interval_hull(self) -> Box:
        """Return the box itself; exact."""
        return self

    def support_function(self, directions) -> np.ndarray:
        """Return upper bounds of ``max_{x in box} d.x`` per direction (returns h with h(d) >= exact support)."""
        d = np.asarray(directions, dtype=np.float64)
        single = d.ndim == 1
        d = np.atleast_2d(d)
        if d.shape[1] != self.dim:
            raise ValueError(f"Box.support_function: directions must have {self.dim} columns, got {d.shape[1]}")
        value = np.empty(d.shape[0])
        err = np.empty(d.shape[0])
        for i, row in enumerate(d):
            # the maximising corner is exact; only its dot product with d rounds
            value[i], err[i] = matmul_with_error(row, np.where(row >= 0.0, self.hi, self.lo))
        out = add_tight_up(value, err)
        return out[0] if single else out

    def to_zonotope(self):
        """Return a Zonotope Z (centre, diagonal generators) such that box ⊆ Z."""
        from fmireach.sets.zonotope import Zonotope

        return Zonotope(self.center, np.diag(self.radius))

    def vertices(self) -> np.ndarray:
        """Return the 2^n corners as an array (2^n, n); exact."""
        corners = itertools.product(*zip(self.lo, self.hi))
        return np.array(list(corners), dtype=np.float64).reshape(-1, self.dim)

    def split(self, counts) -> list[Box]:
        """Return a grid of sub-boxes, ``counts[i]`` slices along dimension i, whose union equals the box; exact.

        Neighbouring cells share their float64 cut point, the outer cells keep
        ``lo`` and ``hi``, so the union covers the box without gaps.
        """
        counts = np.broadcast_to(np.asarray(counts, dtype=np.int64), (self.dim,))
        if np.any(counts < 1):
            raise ValueError(f"Box.split: counts must be positive integers, got {counts.tolist()}")
        cuts = []
        for lo, hi, k in zip(self.lo, self.hi, counts):
            t = np.arange(k + 1) / k
            with np.errstate(over="ignore"):
                pts = lo + (hi - lo) * t
            pts = np.where(np.isfinite(pts), pts, lo * (1.0 - t) + hi * t)
            pts = np.maximum.accumulate(np.clip(pts, lo, hi))
            pts[0], pts[-1] = lo, hi
            cuts.append(pts)
        cells = []
        for index in itertools.product(*(range(int(k)) for k in counts)):
            lo = [cuts[i][j] for i, j in enumerate(index)]
            hi = [cuts[i][j + 1] for i, j in enumerate(index)]
            cells.append(Box(lo, hi))
        return cells

    def sample(self, count: int, rng: np.random.Generator) -> np.ndarray:
        """Return ``count`` points of the box: uniform ones and corners (all exactly inside)."""
        u = rng.uniform(self.lo, self.hi, size=(count, self.dim))
        u = np.clip(u, self.lo, self.hi)
        corners = rng.integers(0, 2, size=(count // 4, self.dim)).astype(bool)
        u[: count // 4] = np.where(corners, self.hi, self.lo)
        return u
