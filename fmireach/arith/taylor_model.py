"""Taylor models on [-1, 1]^n: a float64 polynomial plus an interval remainder.

A ``TaylorModel`` (p, R) in ``nvars`` variables of order ``d`` stands for every
function f on [-1, 1]^nvars with ``f(x) - p(x) ∈ R`` for all x (Makino and Berz,
"Taylor models and other validated functional inclusion methods", 2003). Every
operation returns a Taylor model of the exact real result: truncated terms and
the rounding error of each float operation on the coefficients are bounded
rigorously (``poly``: Higham's gamma bounds, an underflow floor of ``ETA`` per
operation, upward-rounded sums) and added to the remainder.

Elementary functions (``tm_functions``) expand the univariate function around
the constant term and bound the Lagrange remainder; the method names follow the
protocol shared with ``Interval`` and numpy.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from fmireach.arith import poly, tm_functions
from fmireach.arith._interval_kernels import imul
from fmireach.arith.basis import basis
from fmireach.arith.interval import Interval
from fmireach.arith.rounding import MAX, gamma_up, mul_up, two_sum, up
from fmireach.errors import DomainError

__all__ = ["TaylorModel", "compose"]

compose = tm_functions.compose
_INF = math.inf


def _dn(x: float) -> float:
    return math.nextafter(x, -_INF)


def _upf(x: float) -> float:
    return math.nextafter(x, _INF)


def _lo_sum(a: float, b: float) -> float:
    """Return a lower bound of the exact ``a + b`` (exact sums stay exact)."""
    s = a + b
    if s == _INF:
        return MAX
    if math.isinf(s):
        return s
    bb = s - a
    return s if (a - (s - bb)) + (b - bb) >= 0 else _dn(s)


def _hi_sum(a: float, b: float) -> float:
    """Return an upper bound of the exact ``a + b`` (exact sums stay exact)."""
    return -_lo_sum(-a, -b)


def _r_add(alo, ahi, blo, bhi):
    return _lo_sum(alo, blo), _hi_sum(ahi, bhi)


def _err_sum(a: float, b: float) -> float:
    """Return an upper bound of a + b for non-negative a, b (0 stays 0)."""
    total = a + b
    return total if total == 0 else _upf(total)


def _sym(e: float):
    return -e, e


def _scalar(value):
    """Return ``(lo, hi)`` float bounds of a real number (exact for floats)."""
    if isinstance(value, (float, np.floating)):
        f = float(value)
        if math.isnan(f):
            raise ValueError("Taylor model arithmetic: the operand is NaN")
        return f, f
    if isinstance(value, Interval):
        if value.ndim != 0:
            raise ValueError(f"Taylor model arithmetic needs a scalar Interval, got shape {value.shape}")
        return float(value.lo), float(value.hi)
    iv = Interval(value)
    return float(iv.lo), float(iv.hi)


def _exact_scaling(c, result, k) -> np.ndarray:
    """Return where ``result`` = c * k or c / k is exact: c = 0, or k a power of two and no underflow."""
    return (c == 0) | ((np.frexp(k)[0] == 0.5) & (np.abs(result) >= 2.0**-1022))


def _is_operand(x) -> bool:
    return isinstance(x, (numbers.Real, np.floating, np.integer, Interval)) and not isinstance(x, bool)


class TaylorModel:
    """A polynomial p over [-1, 1]^nvars plus a remainder R: the functions f with f(x) - p(x) ∈ R.

    ``TaylorModel(coeffs, remainder, nvars, order)``: ``coeffs`` has one float per
    monomial of degree <= order in graded order (see ``poly``); ``remainder`` is a
    scalar ``Interval``, a number, or a pair ``(lo, hi)``.
    """

    __slots__ = ("coeffs", "nvars", "order", "_rlo", "_rhi", "_table")
    __array_ufunc__ = None  # numpy scalars defer to our reflected operators

    def __init__(self, coeffs, remainder, nvars: int, order: int):
        table = basis(int(nvars), int(order))
        c = np.array(coeffs, dtype=np.float64)
        if c.shape != (table.size,):
            raise ValueError(f"TaylorModel in {nvars} variables of order {order} needs {table.size} "
                             f"coefficients, got shape {c.shape}")
        if isinstance(remainder, tuple):
            rlo, rhi = _scalar(Interval(*remainder))
        else:
            rlo, rhi = _scalar(remainder)
        self._init(c, rlo, rhi, table)

    def _init(self, c, rlo, rhi, table) -> None:
        if not np.all(np.isfinite(c)) or math.isnan(rlo) or math.isnan(rhi):
            # an overflowed coefficient carries no information: the model of "any function"
            c, rlo, rhi = np.zeros(table.size), -_INF, _INF
        self.coeffs = c
        self.nvars = table.nvars
        self.order = table.order
        self._rlo = float(rlo)
        self._rhi = float(rhi)
        self._table = table

    def _new(self, c, rlo, rhi, table=None) -> TaylorModel:
        out = object.__new__(TaylorModel)
        out._init(c, rlo, rhi, self._table if table is None else table)
        return out

    # ---------------------------------------------------------------- constructors

    @classmethod
    def rows(cls, b, c, lo, hi) -> list[TaylorModel]:
        """Return one Taylor model per row of the batch ``(c, lo, hi)`` over the plain basis ``b``: exact.

        The models are views: they share the batch's coefficient rows, which
        no operation writes.
        """
        if b.extra or c.shape[-1] != b.size:
            raise ValueError(f"rows: a batch of {c.shape[-1]} coefficients over {b!r}; project the remainder "
                             "coordinates (or unfold them) first")
        out = []
        for i in range(c.shape[0]):
            tm = object.__new__(cls)
            tm._init(c[i], float(lo[i]), float(hi[i]), b)
            out.append(tm)
        return out

    @classmethod
    def constant(cls, value, nvars: int, order: int) -> TaylorModel:
        """Return the constant ``value`` (a float exactly; an Interval as midpoint plus remainder)."""
        lo, hi = _scalar(value)
        table = basis(int(nvars), int(order))
        c = np.zeros(table.size)
        iv = Interval(lo, hi)
        mid = float(iv.mid())
        c[0] = mid
        out = object.__new__(cls)
        out._init(c, *_r_add(lo, hi, -mid, -mid), table)
        return out

    @classmethod
    def variable(cls, i: int, nvars: int, order: int) -> TaylorModel:
        """Return the domain variable x_i (exact)."""
        if not 0 <= i < nvars or order < 1:
            raise ValueError(f"variable x_{i} needs 0 <= i < nvars = {nvars} and order >= 1 (got {order})")
        table = basis(int(nvars), int(order))
        c = np.zeros(table.size)
        c[1 + i] = 1.0
        out = object.__new__(cls)
        out._init(c, 0.0, 0.0, table)
        return out

    @classmethod
    def affine(cls, lo: float, hi: float, i: int, nvars: int, order: int) -> TaylorModel:
        """Return mid + rad·x_i mapping x_i ∈ [-1, 1] onto a superset of [lo, hi] (rounding in the remainder)."""
        if not lo <= hi:
            raise ValueError(f"affine: need lo <= hi, got [{lo}, {hi}]")
        iv = Interval(lo, hi)  # ends that float64 cannot hold are rounded outwards
        if iv.lo == iv.hi:
            return cls.constant(iv, nvars, order)
        lo, hi = float(iv.lo), float(iv.hi)
        tm = cls.variable(i, nvars, order)
        mid = float(iv.mid())
        rad = 0.5 * float(hi) - 0.5 * float(lo)
        tm.coeffs[0] = mid
        tm.coeffs[1 + i] = rad
        # mid + rad*x covers [mid - rad, mid + rad]; widen the remainder by what that misses.
        miss_lo = max(0.0, _hi_sum(_hi_sum(mid, -rad), -lo)) if lo > -_INF else _INF
        miss_hi = max(0.0, _hi_sum(hi, -_lo_sum(mid, rad))) if hi < _INF else _INF
        tm._rlo, tm._rhi = -miss_lo, miss_hi
        return tm

    # ---------------------------------------------------------------- accessors

    @property
    def remainder(self) -> Interval:
        """Return the remainder interval R (exact)."""
        return Interval(self._rlo, self._rhi)

    @property
    def exponents(self) -> np.ndarray:
        """Return the exponent rows of the monomials, one per coefficient, shape (size, nvars) (read-only)."""
        return self._table.exponents

    @property
    def constant_term(self) -> float:
        """Return the coefficient of the monomial 1 (exact)."""
        return float(self.coeffs[0])

    def linear_coefficients(self) -> np.ndarray:
        """Return the coefficients of x_0 .. x_{n-1}, shape (nvars,) (exact)."""
        if self.order < 1:
            return np.zeros(self.nvars)
        return self.coeffs[1:1 + self.nvars].copy()

    def nonlinear_part(self) -> TaylorModel:
        """Return the terms of degree >= 2 with a zero remainder (exact)."""
        c = self.coeffs.copy()
        c[:min(1 + self.nvars, c.size)] = 0.0
        return self._new(c, 0.0, 0.0)

    def polynomial_bound(self) -> Interval:
        """Return Z such that {p(x) : x ∈ [-1, 1]^n} ⊆ Z."""
        lo, hi = poly.range_bound(self.coeffs, self._table)
        return Interval(lo, hi)

    def _bound(self):
        lo, hi = poly.range_bound(self.coeffs, self._table)
        return _r_add(float(lo), float(hi), self._rlo, self._rhi)

    def bound(self) -> Interval:
        """Return Z such that {f(x) : x ∈ [-1, 1]^n} ⊆ Z for every f in the model (remainder included)."""
        return Interval(*self._bound())

    def truncate(self, order: int) -> TaylorModel:
        """Return the model with the terms of degree > ``order`` bounded into the remainder (same shape)."""
        if order >= self.order:
            return self.copy()
        start = int(self._table.starts[order + 1])
        dropped = self.coeffs.copy()
        dropped[:start] = 0.0
        lo, hi = poly.range_bound(dropped, self._table)
        c = self.coeffs.copy()
        c[start:] = 0.0
        return self._new(c, *_r_add(self._rlo, self._rhi, float(lo), float(hi)))

    def with_order(self, order: int) -> TaylorModel:
        """Return the model as one of order ``order``: truncated into the remainder, or zero-padded (exact)."""
        table = basis(self.nvars, int(order))
        if order >= self.order:
            c = np.zeros(table.size)
            c[:self.coeffs.size] = self.coeffs
            return self._new(c, self._rlo, self._rhi, table)
        t = self.truncate(order)
        return self._new(t.coeffs[:table.size].copy(), t._rlo, t._rhi, table)

    def centred(self) -> TaylorModel:
        """Return the same model with the remainder's midpoint moved into the constant term.

        Then the constant term is a value the model attains (at x = 0), the point
        the elementary functions expand around.
        """
        if self._rlo == -self._rhi or not (math.isfinite(self._rlo) and math.isfinite(self._rhi)):
            return self.copy()
        m = 0.5 * self._rlo + 0.5 * self._rhi
        c = self.coeffs.copy()
        c[0] = self.coeffs[0] + m
        # new remainder: R + (c0 - c0'), exactly R - m plus the rounding of c0 + m
        shift = Interval(float(self.coeffs[0])) - float(c[0])
        r = Interval(self._rlo, self._rhi) + shift
        return self._new(c, float(r.lo), float(r.hi))

    def copy(self) -> TaylorModel:
        """Return an independent copy (exact)."""
        return self._new(self.coeffs.copy(), self._rlo, self._rhi)

    def __repr__(self) -> str:
        return (f"TaylorModel(nvars={self.nvars}, order={self.order}, constant={self.constant_term!r}, "
                f"remainder=[{self._rlo!r}, {self._rhi!r}])")

    # ---------------------------------------------------------------- arithmetic

    def _check(self, other: TaylorModel) -> None:
        if other.nvars != self.nvars or other.order != self.order:
            raise ValueError(f"Taylor models of different shapes: {self.nvars} variables order {self.order} "
                             f"vs {other.nvars} variables order {other.order}; use embed() or with_order()")

    def __pos__(self) -> TaylorModel:
        return self

    def __neg__(self) -> TaylorModel:
        """Return -self (exact)."""
        return self._new(-self.coeffs, -self._rhi, -self._rlo)

    def __add__(self, other):
        """Return a TM of self + other (TM, number or Interval), rounding errors in the remainder."""
        if isinstance(other, TaylorModel):
            self._check(other)
            c, e = two_sum(self.coeffs, other.coeffs)
            err = float(poly.nonneg_sum_up(np.abs(e)))  # TwoSum errors are exact: their sum bounds the rounding
            rlo, rhi = _r_add(self._rlo, self._rhi, other._rlo, other._rhi)
            return self._new(c, *_r_add(rlo, rhi, *_sym(err)))
        if not _is_operand(other):
            return NotImplemented
        lo, hi = _scalar(other)
        if isinstance(other, Interval) or lo != hi:
            return self._new(self.coeffs.copy(), *_r_add(self._rlo, self._rhi, lo, hi))
        c = self.coeffs.copy()
        s, e = two_sum(c[0], lo)
        c[0] = s
        return self._new(c, *_r_add(self._rlo, self._rhi, float(min(e, 0.0)), float(max(e, 0.0))))

    __radd__ = __add__

    def __sub__(self, other):
        """Return a TM of self - other."""
        if isinstance(other, TaylorModel) or _is_operand(other):
            return self + (-other)
        return NotImplemented

    def __rsub__(self, other):
        if _is_operand(other):
            return (-self) + other
        return NotImplemented

    def __mul__(self, other):
        """Return a TM of self * other, truncated at the order; rounding and truncation in the remainder."""
        if isinstance(other, TaylorModel):
            self._check(other)
            return self._mul_tm(other)
        if not _is_operand(other):
            return NotImplemented
        lo, hi = _scalar(other)
        mid = lo if lo == hi else float(Interval(lo, hi).mid())
        c, err = self._scaled(mid)
        # (p + R) * S = p*mid + p*(S - mid) + R*S
        r = _r_add(*imul(self._rlo, self._rhi, lo, hi), *_sym(err))
        if lo != hi:
            plo, phi = poly.range_bound(self.coeffs, self._table)
            r = _r_add(*r, *imul(float(plo), float(phi), _dn(lo - mid), _upf(hi - mid)))
        return self._new(c, *r)

    __rmul__ = __mul__

    def _scaled(self, s: float):
        """Return ``(c, err)``: the coefficients times ``s`` and a bound of their rounding error."""
        c = self.coeffs * s
        if s == 0:
            return c, 0.0
        # a power of two scales exactly unless a product lands in the subnormal range
        nz = np.abs(self.coeffs[self.coeffs != 0])
        if abs(math.frexp(s)[0]) == 0.5 and (nz.size == 0 or float(nz.min()) * abs(s) >= 2.0**-1021):
            return c, 0.0
        return c, float(poly.rounding_bound(c))

    def _mul_tm(self, other: TaylorModel) -> TaylorModel:
        # a factor without variables is a number or an interval: the cheap scalar path
        if not other.coeffs[1:].any():
            return self * Interval(*other._bound())
        if not self.coeffs[1:].any():
            return other * Interval(*self._bound())
        c, err, tlo, thi, (plo, phi), (qlo, qhi) = poly.mul(self.coeffs, other.coeffs, self._table)
        # (p + R)(q + S) = pq + p S + q R + R S
        r = _r_add(float(tlo), float(thi), *_sym(float(err)))
        r = _r_add(*r, *imul(float(plo), float(phi), other._rlo, other._rhi))
        r = _r_add(*r, *imul(float(qlo), float(qhi), self._rlo, self._rhi))
        r = _r_add(*r, *imul(self._rlo, self._rhi, other._rlo, other._rhi))
        return self._new(c, *r)

    def square(self) -> TaylorModel:
        """Return a TM of self**2."""
        return self._mul_tm(self)

    def __truediv__(self, other):
        """Return a TM of self / other (other a TM via its reciprocal, a number or an Interval)."""
        if isinstance(other, TaylorModel):
            self._check(other)
            return self * other.reciprocal()
        if not _is_operand(other):
            return NotImplemented
        lo, hi = _scalar(other)
        if lo == hi and lo != 0:
            c = self.coeffs / lo
            r = Interval(self._rlo, self._rhi) / lo
            return self._new(c, *_r_add(float(r.lo), float(r.hi), *_sym(float(poly.rounding_bound(c)))))
        return self * (1.0 / Interval(lo, hi))

    def __rtruediv__(self, other):
        if _is_operand(other):
            return self.reciprocal() * other
        return NotImplemented

    def __pow__(self, k):
        """Return a TM of self**k: integers by repeated squaring, other reals by ``pow``."""
        if isinstance(k, (numbers.Integral, np.integer)) and not isinstance(k, bool):
            return self._ipow(int(k))
        if isinstance(k, (numbers.Real, np.floating)) and float(k).is_integer():
            return self._ipow(int(k))
        return self.pow(k)

    def _ipow(self, k: int) -> TaylorModel:
        if k < 0:
            return self.reciprocal()._ipow(-k)
        result = None
        base = self
        while True:
            if k & 1:
                result = base if result is None else result._mul_tm(base)
            k >>= 1
            if not k:
                break
            base = base._mul_tm(base)
        if result is None:
            return TaylorModel.constant(1.0, self.nvars, self.order)
        return result

    # ---------------------------------------------------------------- elementary functions

    def reciprocal(self) -> TaylorModel:
        """Return a TM of 1/self; raises DomainError if the range reaches 0."""
        return tm_functions.reciprocal(self)

    def pow(self, r) -> TaylorModel:
        """Return a TM of self**r (integers by squaring; other reals need a range > 0)."""
        return tm_functions.power(self, r)

    def sqrt(self) -> TaylorModel:
        """Return a TM of sqrt(self); raises DomainError if the range reaches below 0."""
        return tm_functions.sqrt(self)

    def exp(self) -> TaylorModel:
        """Return a TM of exp(self)."""
        return tm_functions.exp(self)

    def log(self) -> TaylorModel:
        """Return a TM of log(self); raises DomainError if the range reaches 0 or below."""
        return tm_functions.log(self)

    def sin(self) -> TaylorModel:
        """Return a TM of sin(self)."""
        return tm_functions.sin(self)

    def cos(self) -> TaylorModel:
        """Return a TM of cos(self)."""
        return tm_functions.cos(self)

    def tan(self) -> TaylorModel:
        """Return a TM of tan(self); raises DomainError if the range may contain a pole."""
        return tm_functions.tan(self)

    def atan(self) -> TaylorModel:
        """Return a TM of atan(self)."""
        return tm_functions.atan(self)

    def tanh(self) -> TaylorModel:
        """Return a TM of tanh(self)."""
        return tm_functions.tanh(self)

    def sigmoid(self) -> TaylorModel:
        """Return a TM of 1 / (1 + exp(-self))."""
        return tm_functions.sigmoid(self)

    # ---------------------------------------------------------------- evaluation and substitution

    def _domain_box(self, lo, hi, what: str):
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        if lo.shape[-1:] != (self.nvars,):
            raise ValueError(f"{what}: expected {self.nvars} coordinates per point, got shape {lo.shape}")
        if not (np.all(lo >= -1.0) and np.all(hi <= 1.0) and np.all(lo <= hi)):
            raise DomainError(f"{what}: the point or box leaves the domain [-1, 1]^{self.nvars} of the "
                              "Taylor model; rescale it into the domain")
        return lo, hi

    def evaluate(self, point) -> Interval:
        """Return Z ∋ f(x) for every f in the model: point (nvars,) gives a scalar, (N, nvars) shape (N,).

        Coordinates that float64 cannot hold exactly (fractions, large integers) are
        enclosed in their two neighbouring floats and evaluated as a box.
        """
        raw = np.asarray(point)
        if raw.dtype == object:
            ends = [Interval(v) for v in raw.ravel()]
            lo = np.array([float(e.lo) for e in ends]).reshape(raw.shape)
            hi = np.array([float(e.hi) for e in ends]).reshape(raw.shape)
            lo, hi = self._domain_box(lo, hi, "evaluate")
            rows = (lo[None, :], hi[None, :]) if raw.ndim == 1 else (lo, hi)
            vlo, vhi = poly.box_bounds(self.coeffs, self._table, *rows)
            out = Interval(vlo, vhi) + Interval(self._rlo, self._rhi)
            return out[0] if raw.ndim == 1 else out
        pts = np.asarray(point, dtype=np.float64)
        lo, hi = self._domain_box(pts, pts, "evaluate")
        vlo, vhi = poly.point_bounds(self.coeffs, self._table, lo[None, :] if pts.ndim == 1 else lo)
        out = Interval(vlo, vhi) + Interval(self._rlo, self._rhi)
        return out[0] if pts.ndim == 1 else out

    def evaluate_box(self, box: Interval) -> Interval:
        """Return Z such that {f(x) : x ∈ box} ⊆ Z for every f in the model (box ⊆ [-1, 1]^nvars)."""
        lo, hi = self._domain_box(box.lo, box.hi, "evaluate_box")
        vlo, vhi = poly.box_bounds(self.coeffs, self._table, lo[None, :], hi[None, :])
        return Interval(vlo[0], vhi[0]) + Interval(self._rlo, self._rhi)

    def _weighted(self, i: int, lo: float, hi: float):
        """Return ``(w, err)``: c_k times a float inside [lo, hi]^(e_k) (e_k the exponent of x_i), error bound.

        ``err`` bounds, over [-1, 1]^n, both the rounding of the products and the gap
        between v^e and the float used for it, for any v in [lo, hi].
        """
        e = self._table.exponents[:, i]
        plo, phi = poly.power_bounds(np.array([lo]), np.array([hi]), self.order)
        plo, phi = plo[0, e], phi[0, e]
        mid = np.clip(0.5 * plo + 0.5 * phi, plo, phi)
        rad = np.maximum(up(mid - plo), up(phi - mid))
        c = self.coeffs
        w = np.where(e > 0, c * mid, c)
        moved = (e > 0) & (c != 0)
        err = 0.0
        if moved.any():
            err = _err_sum(float(poly.rounding_bound(w[moved])),
                           float(poly.nonneg_sum_up(mul_up(np.abs(c[moved]), rad[moved]))))
        return w, err

    def substitute(self, i: int, value) -> TaylorModel:
        """Return a TM (same nvars) of the model with x_i fixed to ``value`` (float or Interval ⊆ [-1, 1])."""
        self._check_var(i, "substitute")
        lo, hi = _scalar(value)
        if not -1.0 <= lo <= hi <= 1.0:
            raise DomainError(f"substitute: x_{i} = [{lo}, {hi}] leaves the domain [-1, 1]")
        w, err = self._weighted(i, lo, hi)
        target = self._table.without(i)
        c = np.bincount(target, weights=w, minlength=self._table.size)
        # each new coefficient sums at most order + 1 terms
        err = _err_sum(err, float(up(gamma_up(self.order) * poly.nonneg_sum_up(np.abs(w)))))
        return self._new(c, *_r_add(self._rlo, self._rhi, *_sym(float(err))))

    def scale_variable(self, i: int, factor) -> TaylorModel:
        """Return a TM of the model with x_i replaced by factor·x_i (|factor| <= 1; a number or an Interval)."""
        self._check_var(i, "scale_variable")
        lo, hi = _scalar(factor)
        if not -1.0 <= lo <= hi <= 1.0:
            raise DomainError(f"scale_variable: factor [{lo}, {hi}] is not within [-1, 1]; x_i would leave "
                              "the domain")
        w, err = self._weighted(i, lo, hi)
        return self._new(w, *_r_add(self._rlo, self._rhi, *_sym(err)))

    def drop_variable(self, i: int) -> TaylorModel:
        """Return the model as one in nvars - 1 variables (exact); x_i must not appear in p."""
        self._check_var(i, "drop_variable")
        e = self._table.exponents
        if np.any(self.coeffs[e[:, i] > 0] != 0):
            raise ValueError(f"drop_variable: x_{i} still appears in the polynomial; substitute it first")
        table = basis(self.nvars - 1, self.order)
        keep = e[:, i] == 0
        c = np.zeros(table.size)
        c[table.index(np.delete(e[keep], i, axis=1))] = self.coeffs[keep]
        return self._new(c, self._rlo, self._rhi, table)

    def embed(self, nvars_new: int, index_map) -> TaylorModel:
        """Return the model in ``nvars_new`` variables, x_j becoming x_{index_map[j]} (exact)."""
        idx = np.asarray(index_map, dtype=np.int64)
        if idx.shape != (self.nvars,) or len(set(idx.tolist())) != self.nvars or \
                (idx.size and (idx.min() < 0 or idx.max() >= nvars_new)):
            raise ValueError(f"embed: index_map must give {self.nvars} distinct positions in "
                             f"0..{nvars_new - 1}, got {list(index_map)}")
        table = basis(int(nvars_new), self.order)
        e = np.zeros((self._table.size, nvars_new), dtype=np.int64)
        e[:, idx] = self._table.exponents
        c = np.zeros(table.size)
        c[table.index(e)] = self.coeffs
        return self._new(c, self._rlo, self._rhi, table)

    def derivative(self, i: int) -> TaylorModel:
        """Return a TM of ∂p/∂x_i for the polynomial p alone (a remainder bounds values, not slopes)."""
        self._check_var(i, "derivative")
        target = self._table.lowered(i)
        has = target >= 0
        k = self._table.exponents[has, i]
        w = self.coeffs[has] * k
        c = np.zeros(self._table.size)
        c[target[has]] = w
        err = float(poly.rounding_bound(w[~_exact_scaling(self.coeffs[has], w, k)]))
        return self._new(c, *_sym(err))

    def integrate(self, i: int) -> TaylorModel:
        """Return a TM of the antiderivative ∫_0^{x_i} f dx_i (zero at x_i = 0), terms above the order in R."""
        self._check_var(i, "integrate")
        target = self._table.raised(i)
        k = self._table.exponents[:, i] + 1
        q = self.coeffs / k
        kept = target >= 0
        c = np.zeros(self._table.size)
        c[target[kept]] = q[kept]
        # |x^a| <= 1 on the domain; the quotients' exact values lie within one ulp of q
        dropped = np.where(self.coeffs[~kept] == 0, 0.0, up(np.abs(q[~kept])))  # q may have underflowed
        over = float(poly.nonneg_sum_up(dropped))
        inexact = kept & ~_exact_scaling(self.coeffs, q, k)
        err = _err_sum(float(poly.rounding_bound(q[inexact])), over)
        # ∫_0^{x_i} r ds = x_i * (mean of r) with |x_i| <= 1
        m = max(abs(self._rlo), abs(self._rhi))
        return self._new(c, *_r_add(-m, m, *_sym(float(err))))

    def _check_var(self, i: int, what: str) -> None:
        if not 0 <= i < self.nvars:
            raise ValueError(f"{what}: variable index {i} outside 0..{self.nvars - 1}")
