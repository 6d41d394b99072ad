"""Intervals and interval vectors over float64, outward rounded.

An :class:`Interval` holds two float64 arrays ``lo <= hi`` of one shape (0-d for
a scalar interval); it stands for the set of real arrays ``x`` with
``lo <= x <= hi`` elementwise. Ends may be infinite (``lo = -inf``,
``hi = +inf``); an interval is never empty and never holds NaN.

Every operation returns an enclosure of the exact real result, floating-point
rounding included: correctly rounded ``+ - * / sqrt`` move one ulp outwards
(:mod:`fmireach.arith.rounding`), libm results move ``LIBM_ULPS`` ulps outwards.
End products ``0 * inf`` count as 0 and division by a divisor containing 0
follows the tables of IEEE 1788-2015 §10.5.4 (the hull of the result).

The elementary functions exist both as module functions (``exp(x)``) and as
methods of the same names (``x.exp()``); that method protocol is shared with
``TaylorModel`` and numpy so one expression evaluator serves all three.
The kernels, on raw endpoint arrays and vectorised, live in
:mod:`fmireach.arith._interval_kernels`; the class wraps them.
"""

from __future__ import annotations

import numbers

import numpy as np

from fmireach.arith import _interval_kernels as _k
from fmireach.arith._interval_kernels import HALF_PI_HI, PI_HI, PI_LO
from fmireach.arith.rounding import MAX, sqrt_down, sqrt_up, sub_up
from fmireach.errors import DomainError

_INF = np.inf


def _coerce(x):
    """Return ``x`` as an Interval, or None when it is not a number, array or Interval."""
    if isinstance(x, Interval):
        return x
    if isinstance(x, (numbers.Real, np.ndarray, np.number, list, tuple)):
        return Interval(x)
    return None


def _scalar_ends(x):
    """Return ``(lo, hi)`` as Python floats for a 0-d Interval or an exact float/int, else None."""
    if isinstance(x, Interval):
        return (float(x.lo), float(x.hi)) if x.lo.ndim == 0 else None
    if isinstance(x, float):
        return (float(x), float(x)) if -_INF < x < _INF else None
    if type(x) is int and -2**53 <= x <= 2**53:
        return float(x), float(x)
    return None


def _from_floats(lo: float, hi: float) -> Interval:
    """Return a 0-d Interval from float ends known to be valid (results of scalar kernels)."""
    self = object.__new__(Interval)
    self.lo = np.array(lo)
    self.hi = np.array(hi)
    return self


# ---------------------------------------------------------------- the class


class Interval:
    """An interval (0-d) or an interval array: reals ``x`` with ``lo <= x <= hi`` elementwise.

    ``Interval(lo, hi=None)`` broadcasts ``lo`` and ``hi`` to one shape;
    ``hi=None`` gives the degenerate ``[lo, lo]``. Python ints and fractions
    that float64 cannot hold exactly are rounded outwards. Raises DomainError
    on NaN ends, ``lo > hi``, ``lo = +inf`` or ``hi = -inf``.
    """

    __slots__ = ("lo", "hi")
    __array_ufunc__ = None  # numpy defers to our reflected operators

    def __init__(self, lo, hi=None):
        if isinstance(lo, float) and (hi is None or isinstance(hi, float)):
            h = lo if hi is None else hi
            if -_INF < h and lo < _INF and lo <= h:  # also false for NaN
                self.lo, self.hi = np.array(lo, dtype=np.float64), np.array(h, dtype=np.float64)
                return
        if isinstance(lo, Interval) and hi is None:
            lo, hi = lo.lo, lo.hi
        lo_arr = _k.end_array(lo, upward=False)
        hi_arr = _k.end_array(lo if hi is None else hi, upward=True)
        lo_arr, hi_arr = np.broadcast_arrays(lo_arr, hi_arr)
        bad = np.isnan(lo_arr) | np.isnan(hi_arr) | (lo_arr > hi_arr)
        bad |= (lo_arr == _INF) | (hi_arr == -_INF)
        if bad.any():
            raise DomainError(f"Interval: ends {_k.first_bad(bad, lo_arr, hi_arr)} do not form an "
                              "interval; need lo <= hi, no NaN, lo < inf and hi > -inf")
        self.lo = np.array(lo_arr, dtype=np.float64)
        self.hi = np.array(hi_arr, dtype=np.float64)

    @classmethod
    def _raw(cls, lo, hi) -> Interval:
        """Return an Interval from ends known to be valid (no checks: results of kernels)."""
        self = object.__new__(cls)
        self.lo = np.asarray(lo, dtype=np.float64)
        self.hi = np.asarray(hi, dtype=np.float64)
        if self.lo.shape != self.hi.shape:
            self.lo, self.hi = (np.array(a) for a in np.broadcast_arrays(self.lo, self.hi))
        return self

    @classmethod
    def stack(cls, items, axis: int = 0) -> Interval:
        """Return the intervals (or numbers) of ``items`` stacked along a new axis (exact)."""
        ivs = [x if isinstance(x, Interval) else Interval(x) for x in items]
        return cls._raw(np.stack([x.lo for x in ivs], axis=axis),
                        np.stack([x.hi for x in ivs], axis=axis))

    @classmethod
    def hull_of_points(cls, x, axis: int = 0) -> Interval:
        """Return the smallest interval array containing the points of ``x`` along ``axis`` (exact)."""
        x = np.asarray(x, dtype=np.float64)
        if x.ndim == 0 or x.shape[axis] == 0:
            raise DomainError(f"hull_of_points: no points along axis {axis} of an array of shape {x.shape}")
        return cls(np.min(x, axis=axis), np.max(x, axis=axis))

    # -- shape

    @property
    def shape(self) -> tuple:
        return self.lo.shape

    @property
    def ndim(self) -> int:
        return self.lo.ndim

    @property
    def size(self) -> int:
        return self.lo.size

    def __len__(self) -> int:
        if self.lo.ndim == 0:
            raise TypeError("len() of a scalar Interval")
        return self.lo.shape[0]

    def __getitem__(self, idx) -> Interval:
        return Interval._raw(self.lo[idx], self.hi[idx])

    def __iter__(self):
        for i in range(len(self)):
            yield self[i]

    # -- measures and predicates

    @_k.quiet
    def mid(self) -> np.ndarray:
        """Return a float array inside the interval, close to its midpoint (0 for the whole line)."""
        lo, hi = self.lo, self.hi
        m = np.where(np.isfinite(lo + hi), 0.5 * (lo + hi), 0.5 * lo + 0.5 * hi)
        m = np.where(lo == -_INF, np.where(hi == _INF, 0.0, -MAX), np.where(hi == _INF, MAX, m))
        return np.minimum(np.maximum(m, lo), hi)

    @_k.quiet
    def rad(self) -> np.ndarray:
        """Return an upper bound ``r`` of the radius: ``[mid() - r, mid() + r]`` contains self."""
        m = self.mid()
        return np.maximum(sub_up(m, self.lo), sub_up(self.hi, m))

    @_k.quiet
    def width(self) -> np.ndarray:
        """Return an upper bound of ``hi - lo``."""
        return sub_up(self.hi, self.lo)

    def mag(self) -> np.ndarray:
        """Return ``max |x|`` over the interval (exact)."""
        return np.maximum(np.abs(self.lo), np.abs(self.hi))

    def mig(self) -> np.ndarray:
        """Return ``min |x|`` over the interval (exact)."""
        inside = (self.lo <= 0) & (self.hi >= 0)
        return np.where(inside, 0.0, np.minimum(np.abs(self.lo), np.abs(self.hi)))

    def is_degenerate(self) -> np.ndarray:
        """Return where ``lo == hi`` (elementwise)."""
        return self.lo == self.hi

    def contains(self, x) -> np.ndarray:
        """Return where ``x`` (points or an Interval) lies inside self (elementwise, exact).

        Points that are not floats (ints, fractions, mpmath numbers) are compared
        exactly, through Python's mixed comparisons, never rounded to float64 first.
        """
        if isinstance(x, Interval):
            return (self.lo <= x.lo) & (x.hi <= self.hi)
        arr = np.asarray(x)
        if arr.dtype.kind == "f":
            return (self.lo <= arr) & (arr <= self.hi)
        arr = np.asarray(x, dtype=object)
        inside = (self.lo.astype(object) <= arr) & (arr <= self.hi.astype(object))
        return np.asarray(inside, dtype=bool)

    def subset(self, other) -> np.ndarray:
        """Return where self lies inside ``other`` (elementwise)."""
        return _as_interval(other, "subset").contains(self)

    def isdisjoint(self, other) -> np.ndarray:
        """Return where self and ``other`` have no point in common (elementwise)."""
        o = _as_interval(other, "isdisjoint")
        return (self.hi < o.lo) | (o.hi < self.lo)

    def hull(self, other) -> Interval:
        """Return the smallest interval containing self and ``other`` (exact)."""
        o = _as_interval(other, "hull")
        return Interval._raw(np.minimum(self.lo, o.lo), np.maximum(self.hi, o.hi))

    def intersect(self, other) -> Interval:
        """Return the intersection (exact); raises DomainError where it is empty."""
        o = _as_interval(other, "intersect")
        lo, hi = np.maximum(self.lo, o.lo), np.minimum(self.hi, o.hi)
        empty = lo > hi
        if empty.any():
            raise DomainError(f"intersect: the intervals are disjoint (ends {_k.first_bad(empty, lo, hi)} "
                              "would be empty)")
        return Interval._raw(lo, hi)

    def __eq__(self, other) -> bool:
        """Return whether both are intervals of one shape with identical ends (exact)."""
        if not isinstance(other, Interval):
            return NotImplemented
        return (self.shape == other.shape and bool(np.array_equal(self.lo, other.lo))
                and bool(np.array_equal(self.hi, other.hi)))

    __hash__ = None

    def __repr__(self) -> str:
        if self.ndim == 0:
            return f"Interval({float(self.lo)!r}, {float(self.hi)!r})"
        return f"Interval({self.lo.tolist()!r}, {self.hi.tolist()!r})"

    # -- arithmetic

    def __pos__(self) -> Interval:
        return self

    def __neg__(self) -> Interval:
        """Return ``-self`` (exact)."""
        return Interval._raw(-self.hi, -self.lo)

    def __abs__(self) -> Interval:
        """Return ``{|x|}`` (exact)."""
        return Interval._raw(self.mig(), self.mag())

    def abs(self) -> Interval:
        """Return ``{|x|}`` (exact)."""
        return abs(self)

    def __add__(self, other):
        """Return Z such that ``{a + b} ⊆ Z``."""
        if self.lo.ndim == 0 and (b := _scalar_ends(other)) is not None:
            return _from_floats(*_k.add_s(float(self.lo), float(self.hi), *b))
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return Interval._raw(*_k.add(self.lo, self.hi, o.lo, o.hi))

    __radd__ = __add__

    def __sub__(self, other):
        """Return Z such that ``{a - b} ⊆ Z``."""
        if self.lo.ndim == 0 and (b := _scalar_ends(other)) is not None:
            return _from_floats(*_k.add_s(float(self.lo), float(self.hi), -b[1], -b[0]))
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return Interval._raw(*_k.add(self.lo, self.hi, -o.hi, -o.lo))

    def __rsub__(self, other):
        if self.lo.ndim == 0 and (b := _scalar_ends(other)) is not None:
            return _from_floats(*_k.add_s(b[0], b[1], -float(self.hi), -float(self.lo)))
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return o - self

    def __mul__(self, other):
        """Return Z such that ``{a * b} ⊆ Z``."""
        if self.lo.ndim == 0 and (b := _scalar_ends(other)) is not None:
            return _from_floats(*_k.imul(float(self.lo), float(self.hi), *b))
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return Interval._raw(*_k.imul(self.lo, self.hi, o.lo, o.hi))

    __rmul__ = __mul__

    def __truediv__(self, other):
        """Return Z such that ``{a / b : b != 0} ⊆ Z``; raises DomainError for a divisor ``[0, 0]``."""
        if self.lo.ndim == 0 and (b := _scalar_ends(other)) is not None and (b[0] > 0 or b[1] < 0):
            return _from_floats(*_k.div_s(float(self.lo), float(self.hi), *b))
        o = _coerce(other)
        if o is None:
            return NotImplemented
        zero = (o.lo == 0) & (o.hi == 0)
        if zero.any():
            raise DomainError(f"division: the divisor {_k.first_bad(zero, o.lo, o.hi)} is [0, 0], "
                              "so the quotient is undefined; bound the divisor away from 0")
        return Interval._raw(*_k.div(self.lo, self.hi, o.lo, o.hi))

    def __rtruediv__(self, other):
        if self.lo.ndim == 0 and (b := _scalar_ends(other)) is not None and (self.lo > 0 or self.hi < 0):
            return _from_floats(*_k.div_s(b[0], b[1], float(self.lo), float(self.hi)))
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return o / self

    @_k.quiet
    def __pow__(self, other):
        """Return Z such that ``{x ** y} ⊆ Z``: integer, real (base >= 0) or interval exponents."""
        if type(other) is int and 0 < other < 2**31 and self.lo.ndim == 0:
            return _from_floats(*_k.ipow_s(float(self.lo), float(self.hi), other))
        if isinstance(other, (numbers.Integral, np.integer)) and not isinstance(other, bool):
            return Interval._raw(*_k.ipow(self.lo, self.hi, int(other)))
        if isinstance(other, (float, np.floating)):
            r = float(other)
            if r.is_integer() and abs(r) < 2**31:
                return Interval._raw(*_k.ipow(self.lo, self.hi, int(r)))
            return self._real_pow(Interval(r))
        # Other exponents (fractions, arrays, intervals) are enclosed, never rounded.
        o = _coerce(other)
        if o is None:
            return NotImplemented
        if o.ndim == 0 and o.is_degenerate() and float(o.lo).is_integer() and abs(float(o.lo)) < 2**31:
            return Interval._raw(*_k.ipow(self.lo, self.hi, int(o.lo)))
        return self._real_pow(o)

    def __rpow__(self, other):
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return o ** self

    def _real_pow(self, y: Interval) -> Interval:
        """Return Z such that ``{x ** e : x in self, e in y} ⊆ Z`` for ``x >= 0`` (``x > 0`` if some e <= 0)."""
        bad = (self.lo < 0) | ((self.lo == 0) & (y.lo <= 0))
        if np.any(bad):
            raise DomainError(f"power: the base {_k.first_bad(bad, self.lo, self.hi)} leaves the domain "
                              "of a real power, which needs a base >= 0 (> 0 for exponents <= 0)")
        # x ** e is monotone in each argument separately, so its extrema lie at the corners.
        if np.array_equal(y.lo, y.hi):
            (l1, h1), (l2, h2) = _k.rpow_corner(self.lo, y.lo), _k.rpow_corner(self.hi, y.lo)
            return Interval._raw(np.minimum(l1, l2), np.maximum(h1, h2))
        return Interval._raw(*_k.corner_hull(_k.rpow_corner, self.lo, self.hi, y.lo, y.hi))

    # -- elementary functions (the protocol shared with TaylorModel and numpy)

    @_k.quiet
    def square(self) -> Interval:
        """Return Z such that ``{x**2} ⊆ Z`` (non-negative, tight for ranges straddling 0)."""
        return Interval._raw(*_k.ipow(self.lo, self.hi, 2))

    def pow(self, r) -> Interval:
        """Return Z such that ``{x ** r} ⊆ Z`` (see ``__pow__``)."""
        return self ** r

    @_k.quiet
    def sqrt(self) -> Interval:
        """Return Z such that ``{sqrt(x)} ⊆ Z``; raises DomainError if the interval reaches below 0."""
        self._require(self.lo < 0, "sqrt", "reaches below 0")
        return Interval._raw(sqrt_down(self.lo), sqrt_up(self.hi))

    @_k.quiet
    def exp(self) -> Interval:
        """Return Z such that ``{exp(x)} ⊆ Z`` (overflow gives an upper end of inf)."""
        return Interval._raw(*_k.monotone(np.exp, self.lo, self.hi, lower=0.0))

    @_k.quiet
    def log(self) -> Interval:
        """Return Z such that ``{log(x)} ⊆ Z``; raises DomainError if the interval reaches 0 or below."""
        self._require(self.lo <= 0, "log", "reaches 0 or below")
        return Interval._raw(*_k.monotone(np.log, self.lo, self.hi))

    @_k.quiet
    def sin(self) -> Interval:
        """Return Z such that ``{sin(x)} ⊆ Z ⊆ [-1, 1]``."""
        return Interval._raw(*_k.trig(self.lo, self.hi, np.sin, np.cos, 0.5))

    @_k.quiet
    def cos(self) -> Interval:
        """Return Z such that ``{cos(x)} ⊆ Z ⊆ [-1, 1]``."""
        return Interval._raw(*_k.trig(self.lo, self.hi, np.cos, _k.neg_sin, 0.0))

    @_k.quiet
    def tan(self) -> Interval:
        """Return Z such that ``{tan(x)} ⊆ Z``; raises DomainError unless no pole can lie inside."""
        lo, hi = self.lo, self.hi
        self._require(_k.tan_pole_possible(lo, hi), "tan", "may contain a pole (pi/2 + n pi)")
        return Interval._raw(*_k.monotone(np.tan, lo, hi))

    @_k.quiet
    def atan(self) -> Interval:
        """Return Z such that ``{atan(x)} ⊆ Z ⊆ [-pi/2, pi/2]`` (float bounds of pi/2)."""
        return Interval._raw(*_k.monotone(np.arctan, self.lo, self.hi, -HALF_PI_HI, HALF_PI_HI))

    @_k.quiet
    def tanh(self) -> Interval:
        """Return Z such that ``{tanh(x)} ⊆ Z ⊆ [-1, 1]``."""
        return Interval._raw(*_k.monotone(np.tanh, self.lo, self.hi, -1.0, 1.0))

    @_k.quiet
    def sigmoid(self) -> Interval:
        """Return Z such that ``{1 / (1 + exp(-x))} ⊆ Z ⊆ [0, 1]``."""
        return Interval._raw(*_k.sigmoid(self.lo, self.hi))

    def _require(self, bad, name: str, what: str) -> None:
        if np.any(bad):
            raise DomainError(f"{name}: the interval {_k.first_bad(bad, self.lo, self.hi)} {what}; "
                              f"{name} is undefined there")


def _as_interval(x, name: str) -> Interval:
    o = _coerce(x)
    if o is None:
        raise TypeError(f"{name}: expected an Interval, a number or an array, got {type(x).__name__}")
    return o


#: The unary methods shared with ``TaylorModel`` (and, under numpy names, with
#: float arrays) on which one expression evaluator relies; ``pow(x, r)`` joins them.
ELEMENTARY_FUNCTIONS = ("sqrt", "exp", "log", "sin", "cos", "tan", "atan", "tanh", "sigmoid", "square")


def _unary(name: str):
    method = getattr(Interval, name)

    def f(x) -> Interval:
        return method(_as_interval(x, name))

    f.__name__ = f.__qualname__ = name
    f.__doc__ = method.__doc__
    return f


sqrt = _unary("sqrt")
exp = _unary("exp")
log = _unary("log")
sin = _unary("sin")
cos = _unary("cos")
tan = _unary("tan")
atan = _unary("atan")
tanh = _unary("tanh")
sigmoid = _unary("sigmoid")
square = _unary("square")


def pow(x, r) -> Interval:  # noqa: A001 - the protocol's name
    """Return Z such that ``{x ** r} ⊆ Z`` (see ``Interval.__pow__``)."""
    return _as_interval(x, "pow") ** r


__all__ = ["Interval", "ELEMENTARY_FUNCTIONS", "PI_LO", "PI_HI", "sqrt", "exp", "log", "sin", "cos", "tan", "atan",
           "tanh", "sigmoid", "square", "pow"]
