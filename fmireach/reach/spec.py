"""Specifications: a condition over the states required always, never, eventually or at a time.

A ``Spec`` holds a kind, a closed time window ``[t0, t1]`` (``t0 == t1`` for
``at``) and a conjunction of inequalities ``g_i(x) >= 0`` / ``g_i(x) > 0``
(``fmireach.expr.parse_condition``). It is checked two ways:

- on trajectories (float samples): satisfied or not, and a robustness margin,
  the minimum over conjuncts of ``g_i`` (positive inside the condition, negative
  outside), combined over the window by min (always), max (eventually), the
  negated max (never) or the value at the time (at), as in signal temporal logic
  (Donzé and Maler, "Robust satisfaction of temporal logic over real-valued
  signals", FORMATS 2010);
- on reach segments: three-valued ("holds", "violated", "unknown"). A segment
  is a time interval with an enclosure of every trajectory (from a non-empty set
  of initial states) at every time of that interval; the condition is decided
  from enclosures of each ``g_i`` over it (interval evaluation on the hull, or
  sharper bounds the caller got from Taylor models). Nothing is decided that the
  enclosures do not prove; a flowpipe that stops short of the window is unknown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable, Mapping, Sequence

import numpy as np

from fmireach.errors import DomainError
from fmireach.expr import RIGOROUS, Inequality, Program, compile
from fmireach.expr.printer import format_constant

KINDS: tuple[str, ...] = ("always", "eventually", "never", "at")
HOLDS, VIOLATED, UNKNOWN = "holds", "violated", "unknown"


@dataclass(frozen=True)
class TrajectoryCheck:
    """Result of checking sampled trajectories: arrays of one entry per trajectory (0-d for one).

    ``time`` is the first sample time at which the property failed (always,
    never, at) or was first met (eventually); NaN when there is none.
    """

    satisfied: np.ndarray
    robustness: np.ndarray
    time: np.ndarray


@dataclass(frozen=True)
class SegmentCheck:
    """Three-valued result of a spec on one segment (``None`` status: the segment misses the window)."""

    status: str | None
    t: tuple[float, float]
    bounds: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class SpecResult:
    """Three-valued result of a spec on a whole flowpipe; ``time`` is where it failed or was undecided."""

    status: str
    time: float | None
    reason: str


@dataclass(frozen=True)
class Spec:
    """``kind`` of the conjunction ``conditions`` over the time ``window`` (see the module docstring)."""

    kind: str
    window: tuple[float, float]
    conditions: tuple[Inequality, ...]
    text: str = ""
    #: The problem file's ``name`` of the spec ("" when it has none): how reasons name it.
    name: str = ""
    _program: Program = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"spec kind {self.kind!r}: expected one of {', '.join(KINDS)}")
        t0, t1 = self.window
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 <= t1) or (self.kind == "at" and t0 != t1):
            raise ValueError(f"spec window {self.window!r}: expected finite t0 <= t1 (t0 == t1 for 'at')")
        if not self.conditions:
            raise ValueError("spec without conditions")
        names = sorted(frozenset().union(*(q.expr.variables() for q in self.conditions)))
        object.__setattr__(self, "_program", compile([q.expr for q in self.conditions], names))

    @property
    def program(self) -> Program:
        """Return the conjuncts ``g_i`` as one program over ``variables`` (output i is conjunct i)."""
        return self._program

    @property
    def variables(self) -> tuple[str, ...]:
        """Return the names the conditions depend on, sorted."""
        return self._program.inputs

    def describe(self) -> str:
        """Return a one-line description, e.g. ``always during [0, 5]: x - 1 >= 0``."""
        when = f"t = {self.window[0]:g}" if self.kind == "at" else f"during [{self.window[0]:g}, {self.window[1]:g}]"
        what = self.text or " and ".join(q.to_string() for q in self.conditions)
        return f"{self.kind} {when}: {what}"

    # -- trajectories ------------------------------------------------------
    def check_trajectory(self, times: Sequence[float], values: Mapping[str, np.ndarray]) -> TrajectoryCheck:
        """Return whether sampled trajectories satisfy the spec, with robustness and first time.

        ``values[name]`` has shape ``(len(times),)`` or ``(len(times), m)`` for m
        trajectories. The window's ends are added by linear interpolation
        between samples; ``at`` interpolates at its time. The trajectories must
        cover the window.
        """
        times = np.asarray(times, dtype=np.float64)
        t0, t1 = self.window
        if times.ndim != 1 or times.size == 0 or np.any(np.diff(times) < 0):
            raise ValueError("times: expected a non-empty increasing 1-D array")
        if times[0] > t0 or times[-1] < t1:
            raise ValueError(f"trajectory covers [{times[0]:g}, {times[-1]:g}]; the spec window is [{t0:g}, {t1:g}]")
        keep = np.concatenate(([t0], times[(times > t0) & (times < t1)], [t1] if t1 > t0 else []))
        samples = [_interpolate(times, np.asarray(values[n], dtype=np.float64), keep) for n in self.variables]
        ok, rho = self.evaluate_samples(samples, keep.shape)
        if self.kind in ("always", "at"):
            return TrajectoryCheck(np.all(ok, axis=0), np.min(rho, axis=0), _first(keep, ~ok))
        if self.kind == "never":
            return TrajectoryCheck(~np.any(ok, axis=0), -np.max(rho, axis=0), _first(keep, ok))
        return TrajectoryCheck(np.any(ok, axis=0), np.max(rho, axis=0), _first(keep, ok))

    def evaluate_samples(self, samples: Sequence[np.ndarray], shape: tuple[int, ...] = ()) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(ok, rho)`` per sample: whether the conjunction holds (NaN fails) and its least conjunct.

        ``samples`` are arrays of one shape, one per name of ``variables``, in
        that order; ``shape`` is the result's shape when there are none.
        """
        shape = np.broadcast_shapes(*(v.shape for v in samples)) if samples else shape
        g = np.stack([np.broadcast_to(v, shape) for v in self._program.evaluate(samples)])
        strict = np.array([q.strict for q in self.conditions]).reshape((-1,) + (1,) * (g.ndim - 1))
        with np.errstate(invalid="ignore"):
            return np.all(np.where(strict, g > 0, g >= 0), axis=0), np.min(g, axis=0)

    # -- reach segments ------------------------------------------------------
    def condition_bounds(self, hull: Mapping[str, object]) -> tuple[tuple[float, float], ...]:
        """Return ``(lo, hi)`` for each conjunct over ``hull`` (name -> Interval, (lo, hi) or TaylorModel).

        Returns B such that {g_i(x) : x in hull} ⊆ B_i. Taylor models keep the
        dependencies between states (``x - x`` is 0, not the hull's width) and are
        bounded by their ``bound()``; a conjunct leaving its domain on the set
        (log of a range reaching 0, ...) gets (-inf, inf).
        """
        return tuple(value_bounds(r) for r in self.condition_values(hull))

    def condition_values(self, hull: Mapping[str, object]) -> list:
        """Return each conjunct evaluated rigorously over ``hull`` (as ``condition_bounds``), None where it
        leaves its domain: an Interval, a TaylorModel (when ``hull`` holds them) or a float enclosing g_i."""
        from fmireach.arith import Interval

        values = [h if isinstance(h, Interval) or hasattr(h, "bound") else Interval(*h)
                  for h in (hull[n] for n in self.variables)]
        try:
            return list(self._program.evaluate(values, RIGOROUS))
        except (DomainError, ZeroDivisionError):
            results = []
            for i in range(len(self.conditions)):
                single = Program(self._program.inputs, self._program.ops, (self._program.outputs[i],))
                try:
                    results.append(single.evaluate(values, RIGOROUS)[0])
                except (DomainError, ZeroDivisionError):
                    results.append(None)
            return results

    def truth(self, bounds: Sequence[tuple[float, float]]) -> str:
        """Return HOLDS if the conjunction is true everywhere on the set, VIOLATED if false everywhere, else UNKNOWN."""
        false = any(hi <= 0 if q.strict else hi < 0 for q, (lo, hi) in zip(self.conditions, bounds))
        if false:
            return VIOLATED
        true = all(lo > 0 if q.strict else lo >= 0 for q, (lo, hi) in zip(self.conditions, bounds))
        return HOLDS if true else UNKNOWN

    def check_segment(self, t: tuple[float, float], hull: Mapping[str, object] | None = None,
                      bounds: Sequence[tuple[float, float]] | None = None) -> SegmentCheck:
        """Return the spec's three-valued status restricted to the segment over time ``t``.

        ``hull`` (states' enclosure over ``t``) and/or ``bounds`` (an enclosure of
        each conjunct over the segment) must be given; both are intersected.
        """
        s0, s1 = t
        t0, t1 = self.window
        if s1 < t0 or s0 > t1:
            return SegmentCheck(None, (s0, s1), ())
        if hull is None and bounds is None:
            raise ValueError("check_segment needs the hull or the conjunct bounds")
        b = list(self.condition_bounds(hull)) if hull is not None else [(-math.inf, math.inf)] * len(self.conditions)
        if bounds is not None:
            if len(bounds) != len(self.conditions):
                raise ValueError(f"{len(bounds)} bounds for {len(self.conditions)} conditions")
            b = [(max(lo, l2), min(hi, h2)) for (lo, hi), (l2, h2) in zip(b, bounds)]
        truth = self.truth(b)
        status = {"never": {HOLDS: VIOLATED, VIOLATED: HOLDS}.get(truth, UNKNOWN)}.get(self.kind, truth)
        return SegmentCheck(status, (s0, s1), tuple(b))

    def check_flowpipe(self, checks: Iterable[SegmentCheck], index: int | None = None) -> SpecResult:
        """Return the spec's status over a flowpipe from its segments' checks (in any order).

        ``index`` (the spec's place in the problem) names the spec in an undecided reason.

        On a window of one time ``[t, t]`` every kind is decided as ``at`` is:
        each segment covering ``t`` encloses every trajectory there, so one
        segment's proof (or refutation) at ``t`` decides it.
        """
        relevant = sorted((c for c in checks if c.status is not None), key=lambda c: c.t)
        t0, t1 = self.window
        instant = t0 == t1
        if self.kind in ("eventually", "at") or instant:
            hit = next((c for c in relevant if c.status == HOLDS), None)
            if hit is not None:
                return SpecResult(HOLDS, max(hit.t[0], t0), f"condition met on {self.span(hit.t)}")
        if self.kind != "eventually" or instant:
            bad = next((c for c in relevant if c.status == VIOLATED), None)
            if bad is not None:
                return SpecResult(VIOLATED, max(bad.t[0], t0),
                                  f"every reachable state violates it on {self.span(bad.t)}")
        gap = _first_gap(relevant, t0, t1)
        if gap is not None:
            return SpecResult(UNKNOWN, gap, f"the flowpipe does not cover t = {gap:g} of the window")
        open_ = self.undecided(relevant)
        if open_ is not None:
            return SpecResult(UNKNOWN, max(open_.t[0], t0), self.undecided_reason(open_, index))
        if self.kind == "eventually":
            return SpecResult(VIOLATED, t1, "no reachable state meets the condition in the window")
        return SpecResult(HOLDS, None, "proved on every segment of the window")

    def undecided(self, checks: Iterable[SegmentCheck]) -> SegmentCheck | None:
        """Return the undecided check that keeps the spec from a verdict, None when there is none.

        For ``eventually`` the one nearest to meeting the condition (the
        greatest least conjunct bound: where a sharper enclosure would prove it
        first); for the other kinds the first in time (where it stops holding).
        """
        open_ = sorted((c for c in checks if c.status == UNKNOWN), key=lambda c: c.t)
        if not open_:
            return None
        if self.kind == "eventually":
            return max(open_, key=lambda c: min((lo for lo, _ in c.bounds), default=-math.inf))
        return open_[0]

    def undecided_reason(self, c: SegmentCheck, index: int | None = None) -> str:
        """Return the reason text of the undecided check ``c``: its times within the window, the spec (when
        ``index`` is given: its name, else ``spec[index]`` and its text) and its margin."""
        m = self.margin(c, index if index is not None else 0)
        which = "" if index is None else f" for {m['spec']!r}" if self.name else f" for spec[{index}] ({m['text']})"
        lo, hi = m["enclosure"]
        crossing, width = m["crossing"], m["width"]
        across = f" and reaches {crossing:.4g} across it ({crossing / width:.1%} of the width)" \
            if math.isfinite(width) and width > 0 else ""
        return (f"undecided on {self.span(c.t)}{which}: the enclosure of {m['condition']} there is "
                f"[{lo:.4g}, {hi:.4g}] (width {width:.3g}); it must be {m['relation']} 0{across}")

    def worst(self, bounds: Sequence[tuple[float, float]]) -> int:
        """Return the conjunct nearest to deciding the spec the way it must go (for ``never``: to false)."""
        if self.kind == "never":
            return min(range(len(bounds)), key=lambda i: bounds[i][1])
        return min(range(len(bounds)), key=lambda i: bounds[i][0])

    def margin(self, c: SegmentCheck, index: int) -> dict:
        """Return the margin of the undecided check ``c``: spec, times, worst conjunct, its enclosure, the bound
        0 it must respect (``relation``), the enclosure's width and how far it crosses the bound."""
        k = self.worst(c.bounds)
        q = self.conditions[k]
        lo, hi = c.bounds[k]
        never = self.kind == "never"
        relation = ("<=" if q.strict else "<") if never else (">" if q.strict else ">=")
        a, b = max(c.t[0], self.window[0]), min(c.t[1], self.window[1])
        return {"spec": self.name or f"spec[{index}]", "text": self.describe(), "time": [a, b],
                "condition": _difference(q.expr), "relation": relation, "bound": 0.0, "enclosure": [lo, hi],
                "width": hi - lo, "crossing": hi if never else -lo}

    def span(self, t: tuple[float, float]) -> str:
        """Return the part of the time interval ``t`` inside the window, as text: ``[a, b]`` or ``t = a``."""
        a, b = max(t[0], self.window[0]), min(t[1], self.window[1])
        return f"t = {a:g}" if a == b else f"[{a:g}, {b:g}]"


def value_bounds(r) -> tuple[float, float]:
    """Return float bounds ``(lo, hi)`` enclosing an evaluation result (None: nothing known, (-inf, inf))."""
    if r is None:
        return (-math.inf, math.inf)
    if hasattr(r, "bound"):
        r = r.bound()
    if isinstance(r, float):
        return (r, r)
    return (float(r.lo), float(r.hi))


def _difference(g) -> str:
    """Return the text of a conjunct ``g`` (``a - b``), a negative constant subtracted written as added."""
    if g.kind == "sub" and g.args[1].kind == "const" and g.args[1].value < 0:
        return f"{g.args[0].to_string()} + {format_constant(-g.args[1].value)}"
    return g.to_string()


def _interpolate(times: np.ndarray, v: np.ndarray, at: np.ndarray) -> np.ndarray:
    if v.shape[0] != times.size:
        raise ValueError(f"{v.shape[0]} samples for {times.size} times")
    if v.ndim == 1:
        return np.interp(at, times, v)
    flat = v.reshape(times.size, -1)
    return np.stack([np.interp(at, times, flat[:, j]) for j in range(flat.shape[1])], axis=1).reshape(
        (at.size,) + v.shape[1:])


def _first(times: np.ndarray, mask: np.ndarray) -> np.ndarray:
    idx = np.argmax(mask, axis=0)
    return np.where(np.any(mask, axis=0), times[idx], np.nan)


def _first_gap(checks: list[SegmentCheck], t0: float, t1: float) -> float | None:
    """Return the first time of [t0, t1] that no segment covers, or None when all is covered."""
    reach = t0
    for c in checks:
        if c.t[0] > reach:
            return reach
        reach = max(reach, c.t[1])
        if reach >= t1:
            return None
    return reach
