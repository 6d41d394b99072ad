"""Order reduction of zonotopes (Girard, "Reachability of uncertain linear systems using zonotopes", HSCC 2005).

Kernels on ``(center, generators)`` arrays; :class:`~fmireach.sets.Zonotope`
exposes them as ``reduce`` and ``structured``.
"""

from __future__ import annotations

import numpy as np

from fmireach.sets._error_bounds import row_abs_sum_up


def box_radius(generators: np.ndarray) -> np.ndarray:
    """Return d with sum_j |g_ij| <= d_i: the box of these generators, returns B such that {G xi} ⊆ B; exact for diagonal G."""
    return row_abs_sum_up(generators)


def girard(center: np.ndarray, generators: np.ndarray, limit: int, keep: int):
    """Return ``(center, generators')`` with at most max(limit, keep + n) columns: returns Z' such that Z ⊆ Z'.

    Columns ``[:keep]`` are untouched and stay first. Among the others, those
    with the smallest ``|g|_1 - |g|_inf`` (the most box-like, whose boxing costs
    least) are replaced by their interval hull, appended as ``n`` diagonal
    columns; survivors keep their order. Returns the same ``generators``
    object when it already has at most ``limit`` columns.
    """
    n, p = generators.shape
    if keep < 0 or keep > p:
        raise ValueError(f"reduce: keep = {keep} but the zonotope has {p} generators")
    if p <= limit:
        return center, generators
    free = generators[:, keep:]
    survivors = max(limit - keep - n, 0)
    score = np.sum(np.abs(free), axis=0) - np.max(np.abs(free), axis=0, initial=0.0)
    order = np.argsort(score, kind="stable")
    boxed = np.zeros(free.shape[1], dtype=bool)
    boxed[order[: free.shape[1] - survivors]] = True
    radius = box_radius(free[:, boxed])
    return center, np.hstack([generators[:, :keep], free[:, ~boxed], np.diag(radius)])
