"""Taylor model <-> structured zonotope (Schilling, Forets, Guadalupe, AAAI 2022, §3).

``to_zonotope`` keeps the linear part of each polynomial exactly and boxes the
non-linear part together with the remainder; ``to_taylor_model`` is the exact
converse on structured zonotopes, reusing the same domain variables so that
dependencies survive a round trip through the controller.
``to_monomial_zonotope`` keeps every monomial as a generator of its own, and
its ``MonomialLift`` turns a zonotope over those back into Taylor models.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from fmireach.arith import poly
from fmireach.arith.basis import basis
from fmireach.arith.rounding import add_down, add_up, sub_down, sub_up, sum_up, two_sum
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


class LinearLift:
    """The way back from a zonotope that ``to_zonotope`` made: ``to_taylor_model`` in the same domain variables."""

    def __init__(self, b):
        self.basis = b

    @property
    def q(self) -> int:
        """Return the number of tracked columns: the domain variables."""
        return self.basis.nvars

    def taylor_models(self, z: StructuredZonotope) -> list[TaylorModel]:
        """Return ``to_taylor_model(z, order)``: exact."""
        return to_taylor_model(z, self.basis.order)


class MonomialLift:
    """The monomials of a batch of Taylor models as zonotope generators, and the way back (``to_monomial_zonotope``).

    Each monomial ``m`` of degree >= 1 that some row uses is one generator
    symbol ``s_m`` in ``[-1, 1]``: ``s_m = m(x)`` for a monomial with an odd
    exponent (its range over ``[-1, 1]^q`` is ``[-1, 1]``), ``s_m = 2 m(x) - 1``
    for one whose exponents are all even (range ``[0, 1]``). A zonotope over
    the symbols is a function of ``x`` again: ``taylor_models`` substitutes
    them back, exactly but for the constant term's rounding, which goes to the
    remainder.
    """

    def __init__(self, b, columns: np.ndarray):
        self.basis, self.columns = b, columns
        self.even = b.even[columns]

    @property
    def q(self) -> int:
        """Return the number of generator symbols (tracked columns)."""
        return int(self.columns.size)

    def taylor_models(self, z: StructuredZonotope) -> list[TaylorModel]:
        """Return, per dimension of ``z`` (tracked columns: the symbols), Taylor models T with z(s(x)) ⊆ T(x).

        Row j: ``c_j + sum_m M_jm s_m(x) + [-d_j, d_j]`` is
        ``(c_j - sum_even M_jm) + sum_odd M_jm m(x) + sum_even 2 M_jm m(x)``
        plus the box; the doubled coefficients are exact and the constant's
        sum is enclosed with directed rounding, its radius added to the
        remainder.
        """
        if z.q != self.q:
            raise ValueError(f"MonomialLift: zonotope with {z.q} tracked columns, expected the {self.q} symbols")
        b, cols, even = self.basis, self.columns, self.even
        m = z.tracked
        coeffs = np.zeros((z.dim, b.size))
        coeffs[:, cols] = np.where(even[None, :], 2.0 * m, m)
        lo = hi = np.array(z.center, dtype=np.float64)
        for k in np.flatnonzero(even):
            lo, hi = sub_down(lo, m[:, k]), sub_up(hi, m[:, k])
        c0 = 0.5 * lo + 0.5 * hi
        r = add_up(np.maximum(sub_up(hi, c0), sub_up(c0, lo)), z.box_radius)
        coeffs[:, 0] = c0
        if np.any(np.isinf(coeffs[:, cols])) or not np.all(np.isfinite(r)):
            raise DomainError("MonomialLift: a network output's coefficient overflowed; no Taylor model encloses it")
        return [TaylorModel(coeffs[j], (-float(r[j]), float(r[j])), b.nvars, b.order) for j in range(z.dim)]


def to_monomial_zonotope(tms: Iterable[TaylorModel]) -> tuple[StructuredZonotope, MonomialLift]:
    """Return ``(Z, lift)``: Z over one symbol per monomial the models use, with ``{p(x) + R} ⊆ Z(s(x))`` for every x.

    Unlike ``to_zonotope``, which boxes the degree >= 2 part, every monomial
    keeps its own column, so a map of the zonotope (a network) keeps its
    dependence on each monomial with its sign and ``lift.taylor_models``
    returns it as polynomial terms: a controller then feeds back the states'
    non-linear dependence on the initial set instead of a box of it, which
    otherwise grows as the open loop does (an unstable plant). Row j:
    ``c_j + sum_odd a_jm s_m + sum_even (a_jm / 2) (s_m + 1) + R_j``; the
    centre sums the constant, the halved even coefficients and the
    remainder's midpoint with directed rounding, the box is the remainder's
    radius plus that rounding (and the halving's, zero unless subnormal).
    """
    models = list(tms)
    if not models:
        raise ValueError("to_monomial_zonotope: needs at least one Taylor model")
    q, order = models[0].nvars, max(tm.order for tm in models)
    if any(tm.nvars != q for tm in models):
        raise ValueError("to_monomial_zonotope: the models have different numbers of domain variables")
    models = [tm if tm.order == order else tm.with_order(order) for tm in models]
    b = basis(q, order)
    c = np.array([tm.coeffs for tm in models], dtype=np.float64).reshape(len(models), b.size)
    rlo = np.array([float(tm.remainder.lo) for tm in models])
    rhi = np.array([float(tm.remainder.hi) for tm in models])
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(rlo)) and np.all(np.isfinite(rhi))):
        raise DomainError("to_monomial_zonotope: a Taylor model is not finite; no zonotope encloses it")
    cols = np.flatnonzero(np.any(c[:, 1:] != 0.0, axis=0)) + 1
    lift = MonomialLift(b, cols)
    g = c[:, cols].copy()
    g[:, lift.even] *= 0.5
    halving = np.abs(c[:, cols] - 2.0 * g)[:, lift.even]  # exact; non-zero only where a subnormal lost its last bit
    lo, hi = add_down(c[:, 0], rlo), add_up(c[:, 0], rhi)
    for k in np.flatnonzero(lift.even):
        lo, hi = add_down(lo, g[:, k]), add_up(hi, g[:, k])
    mid = 0.5 * lo + 0.5 * hi
    rad = np.maximum(sub_up(hi, mid), sub_up(mid, lo))
    if halving.size:
        rad = add_up(rad, sum_up(halving, axis=1))
    if not np.all(np.isfinite(mid)) or not np.all(np.isfinite(rad)):
        raise DomainError("to_monomial_zonotope: a Taylor model's centre overflowed; no zonotope encloses it")
    return StructuredZonotope(mid, g, rad), lift
