"""Flowpipes: time-stamped segments of a validated integration, and the Taylor models they carry."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from fmireach.arith.rounding import abs_sum_up, add_up, down, mul_down, mul_up, sub_down, two_sum, up
from fmireach.errors import InputError
from fmireach.arith import tmarray as tm


@dataclass(frozen=True)
class TMVector:
    """A vector of Taylor models over the same domain variables ``[-1, 1]^nvars``.

    ``coeffs`` has shape ``(m, ncoef)`` in the graded layout of
    ``fmireach.arith.basis.basis(nvars, order)``; ``lo``, ``hi`` (shape
    ``(m,)``) are the remainder intervals. Component ``i`` stands for every
    function ``g`` with ``g(xi) - p_i(xi)`` in ``[lo[i], hi[i]]`` on the box.
    """

    coeffs: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    nvars: int
    order: int
    extra: int = 0

    @property
    def basis(self) -> tm.Basis:
        """Return the monomial basis of the coefficients."""
        return tm.basis(self.nvars, self.order, self.extra)

    def project(self) -> "TMVector":
        """Return the Taylor models with the linear-only extra variables bounded into the remainder."""
        if self.extra == 0:
            return self
        plain = self.basis.plain
        s = abs_sum_up(self.coeffs[:, plain:], axis=1)
        return TMVector(self.coeffs[:, :plain].copy(), sub_down(self.lo, s), add_up(self.hi, s), self.nvars, self.order)

    def unfold(self) -> "TMVector":
        """Return the same Taylor models with the extra variables as plain ones (``nvars + extra`` of them): exact.

        Every monomial of ``basis(nvars, order, extra)`` is a monomial of total
        degree at most ``order`` in the ``nvars + extra`` variables, so the
        coefficients only move.
        """
        if self.extra == 0:
            return self
        wide = tm.basis(self.nvars + self.extra, self.order)
        c = np.zeros((self.coeffs.shape[0], wide.ncoef))
        c[:, _fold_index(self.nvars, self.order, self.extra)] = self.coeffs
        return TMVector(c, self.lo.copy(), self.hi.copy(), self.nvars + self.extra, self.order)

    def fold(self, extra: int) -> "TMVector":
        """Return Z over ``nvars - extra`` plain and ``extra`` linear-only variables such that X ⊆ Z.

        The converse of :meth:`unfold`: the last ``extra`` plain variables
        become extra ones; monomials that ``basis(nvars - extra, order, extra)``
        lacks (products of two extra variables, and of an extra one with a plain
        one below order 3) are bounded into the remainder; exact when there are none.
        """
        if extra == 0:
            return self
        if self.extra or not 0 < extra <= self.nvars:
            raise InputError(f"fold: cannot make {extra} of {self.nvars} plain variables extra "
                             f"(the vector already has {self.extra} extra ones)")
        q = self.nvars - extra
        index = _fold_index(q, self.order, extra)
        rest = self.coeffs.copy()
        rest[:, index] = 0.0
        s = abs_sum_up(rest, axis=1)
        lo = np.where(s > 0, sub_down(self.lo, s), self.lo)
        hi = np.where(s > 0, add_up(self.hi, s), self.hi)
        return TMVector(self.coeffs[:, index].copy(), lo, hi, q, self.order, extra)

    def lohi(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the remainder ends ``(lo, hi)``: exact."""
        return self.lo, self.hi

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(lo, hi)`` such that every component's range over the box lies in ``[lo, hi]``."""
        return tm.bound(self.basis, self.coeffs, self.lo, self.hi)

    @classmethod
    def from_taylor_models(cls, models) -> "TMVector":
        """Return the vector of ``fmireach.arith.TaylorModel`` s (same nvars and order): exact."""
        models = list(models)
        if not models:
            raise InputError("from_taylor_models: expected at least one Taylor model")
        nvars, order = models[0].nvars, models[0].order
        if any(m.nvars != nvars or m.order != order for m in models):
            raise InputError("from_taylor_models: the Taylor models differ in nvars or order; embed them first")
        lo = np.array([float(m.remainder.lo) for m in models])
        hi = np.array([float(m.remainder.hi) for m in models])
        return cls(np.array([m.coeffs for m in models], dtype=np.float64), lo, hi, nvars, order)

    def to_taylor_models(self) -> list:
        """Return one ``fmireach.arith.TaylorModel`` per component (extra variables bounded): exact."""
        from fmireach.arith import TaylorModel

        x = self.project()
        return [TaylorModel(x.coeffs[i], (float(x.lo[i]), float(x.hi[i])), x.nvars, x.order)
                for i in range(x.coeffs.shape[0])]

    @classmethod
    def from_box(cls, lo, hi, order: int) -> "TMVector":
        """Return Taylor models Z of a box, one domain variable per non-degenerate side, such that box ⊆ Z."""
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        if lo.shape != hi.shape or lo.ndim != 1 or np.any(~(lo <= hi)) or not np.all(np.isfinite(lo + hi)):
            raise InputError(f"box [{lo.tolist()}, {hi.tolist()}]: expected finite lower <= upper bounds")
        wide = np.flatnonzero(hi > lo)
        b = tm.basis(len(wide), order)
        c, rl, rh = tm.constant(b, lo, hi)
        for v, i in enumerate(wide):
            c[i], rl[i], rh[i] = tm.affine(b, lo[i], hi[i], v)
        return cls(c, np.asarray(rl, dtype=np.float64), np.asarray(rh, dtype=np.float64), len(wide), order)


@lru_cache(maxsize=64)
def _fold_index(nvars: int, order: int, extra: int) -> np.ndarray:
    """Return the position of each monomial of ``basis(nvars, order, extra)`` in ``basis(nvars + extra, order)``.

    Cached, so the array is read-only.
    """
    index = tm.basis(nvars + extra, order).index(tm.basis(nvars, order, extra).exponents)
    index.flags.writeable = False
    return index


@dataclass(frozen=True)
class Segment:
    """One validated step over ``t = (t0, t1)``: interval hull ``lo``, ``hi`` and its Taylor models.

    The Taylor models are a polynomial in the local time ``s = t - t0``:
    every true solution from the initial set satisfies, for ``t`` in
    ``[t0, t1]``, ``x(t) = sum_k x_k(xi) s^k + s^(K+1) e`` with ``x_k`` the
    Taylor models ``jet[k]`` over the domain variables and ``e`` in
    ``[lagrange_lo, lagrange_hi]`` (the Lagrange factor of order ``K + 1``).
    """

    t: tuple[float, float]
    lo: np.ndarray
    hi: np.ndarray
    jet: tuple[TMVector, ...] = field(repr=False)
    lagrange_lo: np.ndarray = field(repr=False)
    lagrange_hi: np.ndarray = field(repr=False)

    def at(self, t: float) -> TMVector:
        """Return Taylor models in the domain variables enclosing the solutions at time ``t`` in the segment."""
        t0, t1 = self.t
        if not (t0 <= t <= t1):
            raise InputError(f"time {t} lies outside the segment [{t0}, {t1}]")
        d = float(t) - t0
        total, err = two_sum(t0, d)
        sl, sh = (d, d) if total == t and err == 0 else (max(float(down(d)), 0.0), float(up(d)))
        j = self.jet
        c, lo, hi = j[-1].coeffs, j[-1].lo, j[-1].hi
        for x in reversed(j[:-1]):
            c, lo, hi = tm.add(*tm.scale(c, lo, hi, sl, sh), x.coeffs, x.lo, x.hi)
        pl, ph = sl, sh
        for _ in range(len(j) - 1):  # (t - t0) ** (K + 1)
            pl, ph = float(mul_down(pl, sl)), float(mul_up(ph, sh))
        el, eh = tm.imul(self.lagrange_lo, self.lagrange_hi, pl, ph)
        x0 = j[0]
        return TMVector(c, down(lo + el), up(hi + eh), x0.nvars, x0.order, x0.extra).project()


@dataclass
class Flowpipe:
    """The result of a validated integration: segments in time order, status and reason.

    ``status`` is "ok" when the whole horizon was covered, "unknown" when a
    step could not be validated (``reason`` names the time and cause; the
    segments cover ``[t_start, segments[-1].t[1]]``). ``final`` holds the
    Taylor models at the last time reached.
    """

    states: tuple[str, ...]
    segments: list[Segment]
    status: str = "ok"
    reason: str = ""
    final: TMVector | None = None

    def at(self, t: float) -> TMVector:
        """Return Taylor models in the domain variables enclosing the states at time ``t``."""
        for s in self.segments:
            if s.t[0] <= t <= s.t[1]:
                return s.at(t)
        raise InputError(f"time {t} is not covered by the flowpipe "
                         f"[{self.segments[0].t[0] if self.segments else None}, "
                         f"{self.segments[-1].t[1] if self.segments else None}]")

    def lagrange(self) -> np.ndarray | None:
        """Return the magnitudes of the last segment's Lagrange factors (one per variable), None without segments."""
        if not self.segments:
            return None
        s = self.segments[-1]
        return np.maximum(np.abs(s.lagrange_lo), np.abs(s.lagrange_hi))

    def covering(self, t: float) -> list[Segment]:
        """Return the segments whose time interval contains ``t``."""
        return [s for s in self.segments if s.t[0] <= t <= s.t[1]]
