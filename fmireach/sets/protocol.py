"""The protocol every bounded convex set of fmireach implements.

A concrete set class defines these methods (the test suite checks that every
class exported by :mod:`fmireach.sets` does):

- ``dim`` (property): the ambient dimension ``n``;
- ``membership(points)``: per point +1 proved inside, -1 proved outside, 0
  undecided, never a guess;
- ``interval_hull()``: a :class:`~fmireach.sets.Box` containing the set;
- ``support_function(directions)``: an upper bound of ``max_{x in X} d.x``;
- ``to_zonotope()``: a :class:`~fmireach.sets.Zonotope` containing the set;
- ``sample(count, rng)``: points proved inside the set.

Derived here: ``contains(points)`` (proved inside) and ``_as_points``.
"""

from __future__ import annotations

import abc

import numpy as np


class ConvexSet(abc.ABC):
    """A bounded convex subset of R^n given by float64 data (see the module docstring for the protocol)."""

    @property
    @abc.abstractmethod
    def dim(self) -> int:
        """Return the ambient dimension; exact."""

    @abc.abstractmethod
    def membership(self, points) -> np.ndarray:
        """Return int8 per point: +1 proved inside, -1 proved outside, 0 undecided."""

    @abc.abstractmethod
    def interval_hull(self):
        """Return a Box B such that X ⊆ B."""

    @abc.abstractmethod
    def support_function(self, directions) -> np.ndarray:
        """Return upper bounds of ``max_{x in X} d.x`` per direction row ``d``."""

    @abc.abstractmethod
    def to_zonotope(self):
        """Return a Zonotope Z such that X ⊆ Z."""

    @abc.abstractmethod
    def sample(self, count: int, rng: np.random.Generator) -> np.ndarray:
        """Return an array (count, n) of points proved inside X."""

    def contains(self, points) -> np.ndarray:
        """Return a bool per point: True where the point is proved inside; exact decision, no guess."""
        return self.membership(points) == 1

    def _as_points(self, points) -> tuple[np.ndarray, bool]:
        """Return ``(array (N, n), was_single_point)`` after checking the dimension."""
        pts = np.asarray(points, dtype=np.float64)
        single = pts.ndim == 1
        pts = np.atleast_2d(pts)
        if pts.ndim != 2 or pts.shape[1] != self.dim:
            raise ValueError(
                f"{type(self).__name__}: points must have shape (N, {self.dim}) or ({self.dim},), got {np.shape(points)}"
            )
        return pts, single
