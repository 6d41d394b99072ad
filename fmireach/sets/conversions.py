"""Taylor model <-> structured zonotope (Schilling, Forets, Guadalupe, AAAI 2022, §3).

``to_zonotope`` keeps the linear part of each polynomial exactly and boxes the
non-linear part together with the remainder; ``to_taylor_model`` is the exact
converse on structured zonotopes, reusing the same domain variables so that
dependencies survive a round trip through the controller.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from fmireach.arith import poly
from fmireach.arith.basis import basis
from fmireach.arith.rounding import two_sum
from fmireach.arith.taylor_model import TaylorModel
from fmireach.errors import DomainError
from fmireach.sets._error_bounds import add_tight_down, add_tight_up, sub_tight_up
from fmireach.sets.zonotope import StructuredZonotope, Zonotope


def to_zonotope(tms: TaylorModel | Iterable[TaylorModel]) -> StructuredZonotope:
    """Return [M D] over the models' q domain variables: returns Z such that {p(x) + R : x ∈ [-1,1]^q} ⊆ Z.

    Row j: centre = constant term + midpoint of (range of the degree >= 2 part
    ⊕ remainder), M_j = the linear coefficients (exactly), D_jj = radius of
    that sum plus the centre's rounding error (TwoSum, so an exact centre adds
    nothing). ``rows_to_zonotope`` does the same on a batch.
    """
    models = [tms] if isinstance(tms, TaylorModel) else list(tms)
    if not models:
        raise ValueError("to_zonotope: needs at least one Taylor model")
    q = models[0].nvars
    for j, tm in enumerate(models):
        if tm.nvars != q:
            raise ValueError(f"to_zonotope: model {j} has {tm.nvars} domain variables, model 0 has {q}")
    orders = {tm.order for tm in models}
    order = max(orders)
    models = [tm if tm.order == order else tm.with_order(order) for tm in models]
    c = np.array([tm.coeffs for tm in models]).reshape(len(models), -1)
    lo = np.array([float(tm.remainder.lo) for tm in models])
    hi = np.array([float(tm.remainder.hi) for tm in models])
    return rows_to_zonotope(basis(q, order), c, lo, hi)


def rows_to_zonotope(b, c, lo, hi) -> StructuredZonotope:
    """Return ``to_zonotope`` of the batch of Taylor models ``(c, lo, hi)`` over the plain basis ``b``.

    Returns Z such that {p_j(x) + R_j : x ∈ [-1,1]^q} ⊆ Z_j for every row j.
    """
    q = b.nvars
    head = min(1 + q, b.size)
    nonlinear = np.array(c, dtype=np.float64)
    nonlinear[:, :head] = 0.0
    ranges = np.array([poly.range_bound(row, b) for row in nonlinear], dtype=np.float64).reshape(-1, 2)
    # one pass of elementwise float operations over all rows (the same operations, row by row, as a loop)
    lo = add_tight_down(ranges[:, 0], np.asarray(lo, dtype=np.float64))
    hi = add_tight_up(ranges[:, 1], np.asarray(hi, dtype=np.float64))
    unbounded = ~(np.isfinite(lo) & np.isfinite(hi))
    if unbounded.any():
        j = int(np.argmax(unbounded))
        raise DomainError(
            f"to_zonotope: Taylor model {j} has an unbounded non-linear part or remainder "
            f"[{float(lo[j])}, {float(hi[j])}]; no zonotope encloses it"
        )
    mid = 0.5 * lo + 0.5 * hi
    rad = np.maximum(sub_tight_up(hi, mid), sub_tight_up(mid, lo))
    center, shift_err = two_sum(np.array(c[:, 0], dtype=np.float64), mid)
    tracked = np.zeros((c.shape[0], q)) if b.order < 1 else np.array(c[:, 1:1 + q], dtype=np.float64)
    radius = add_tight_up(rad, np.abs(shift_err))
    return StructuredZonotope(center, tracked, radius)


def to_taylor_model(z: Zonotope, order: int, q: int | None = None) -> list[TaylorModel]:
    """Return one TaylorModel per dimension, p_j = c_j + sum_k M_jk x_k with remainder [-d_j, d_j]; exact.

    ``z`` is a :class:`StructuredZonotope` (its own ``q`` unless given), or
    any zonotope with ``q`` given, which is first made structured by
    ``z.structured(q)`` (an over-approximation: the columns after ``q`` are
    boxed). The models live in the q domain variables of the tracked columns.
    """
    if q is None:
        if not isinstance(z, StructuredZonotope):
            raise ValueError("to_taylor_model: give q, the number of tracked columns, for a plain Zonotope")
        q = z.q
    s = z.structured(q)
    if order < 1 and np.any(s.tracked != 0.0):
        raise ValueError(f"to_taylor_model: order {order} cannot hold the linear terms; use order >= 1")
    size = basis(q, order).size
    models = []
    for j in range(s.dim):
        coeffs = np.zeros(size)
        coeffs[0] = s.center[j]
        if order >= 1:
            coeffs[1 : 1 + q] = s.tracked[j]
        d = float(s.box_radius[j])
        models.append(TaylorModel(coeffs, (-d, d), q, order))
    return models
