"""The validated Taylor-model integrator: proved steps, adaptive step size, landing on time points.

One step from Taylor models ``X0`` (domain variables ``xi``), of length ``h``:

1. Jet transport: the Taylor coefficients ``x_k(xi)``, ``k <= K = order_t``,
   of the solution through ``X0``, as Taylor models truncated at ``order_q``
   (``fmireach.ode.jet``).
2. Proof (Picard-operator inclusion, Corliss & Rihm 1996; Nedialkov, Jackson &
   Corliss 1999, Theorem 3.1): find a box ``B`` with
   ``sum_{k<=K} range(x_k) [0, h]^k + [0, h]^(K+1) F_{K+1}(B) ⊆ B``, where
   ``F_{K+1}(B)`` is the interval Taylor coefficient of order ``K + 1`` over
   ``B``. Then every solution from ``X0`` exists on ``[0, h]`` and stays in
   ``B``; by Taylor's theorem with Lagrange remainder,
   ``x(s) = sum_{k<=K} x_k(xi) s^k + s^(K+1) e`` with ``e`` in ``F_{K+1}(B)``.
   ``B`` starts as the range of the polynomial part and is inflated at most
   ``picard_tries`` times; then the step is halved; below ``min_step`` the
   flowpipe ends with status "unknown" and the reason.
3. The Taylor models at ``s = h`` start the next step. Their remainder is
   not boxed: it lives in extra, linear-only domain variables ("remainder
   coordinates", one per component) whose coefficient matrix is re-framed
   every step (``_frame``, Lohner's method), so the wrapping effect does not
   compound over long horizons. The Taylor models returned at the end bound
   those coordinates into the remainder and are then shrink wrapped
   (``fmireach.ode.shrink_wrap``) when that is proved; with
   ``keep_coordinates`` they keep them instead (two per component), for a
   closed loop's next period to continue.

Times are float64; a step ends exactly on the next requested time point. A
step whose length ``t1 - t0`` is not a float is handled as the enclosing
interval of lengths, so segment times are exact.

A field with piecewise nodes (``fmireach.ode.switching``: ite, min, max, abs,
tables) has a Taylor series in time only where its branches stay. Each step
decides the nodes over the range of its starting Taylor models; where that
resolves the field to a smooth one, steps 1-3 run on it, and the step is kept
only if the proved enclosure ``N`` decides the nodes alike (an ite strictly:
the field is then that smooth one on a neighbourhood of ``N``, and the
solutions are unique), else halved up to ``DECISION_HALVINGS`` times. Where
the start or those halvings leave a node undecided, a switching step encloses
the differential inclusion at first order (``_Stepper.switching_step``): the
nodes undecided over a set enclose every branch, Filippov's convex hull, so
sliding modes are covered.

A non-autonomous field ``x' = f(x, t)`` is integrated as the autonomous
``(x, t)' = (f(x, t), 1)``, with the time kept exact rather than enclosed: at
each step from ``t0`` its Taylor model is the constant ``t0`` (no remainder,
no remainder coordinate: it is not framed), its jet ``t0 + s``, its a-priori
box ``[t0, t0 + h]`` and its Lagrange factor 0. The proof of step 2 then
covers the states over the step's whole time interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable, Mapping, Sequence

import numpy as np

from fmireach.arith.rounding import (abs_sum_up, add_down, add_up, down, gamma_up, mul_down, mul_up, sub_down, sub_up,
                                     two_sum, up)
from fmireach.errors import DomainError, ExpressionError, InputError, ValidationError
from fmireach.expr import Expr, compile, parse
from fmireach.arith import tmarray as tm
from fmireach.ode.flowpipe import Flowpipe, Segment, TMVector
from fmireach.ode.jet import Plan, run_jet
from fmireach.ode.options import IntegratorOptions
from fmireach.ode.shrink_wrap import shrink_wrap
from fmireach.ode.switching import Switching, has_piecewise


@dataclass(frozen=True)
class VectorField:
    """The right-hand side ``x' = f(x, t)`` over ``names``; variables not ``dynamic`` are constant in time.

    ``clock`` is the index of the time among ``names`` (None when the field
    does not read it): a dynamic variable with derivative 1 whose Taylor model
    the integrator keeps exact, ``t0 + s`` within the step from ``t0``.
    """

    plan: Plan
    names: tuple[str, ...]
    dynamic: tuple[bool, ...]
    outputs: tuple[int, ...]
    clock: int | None = None
    #: the piecewise structure (``fmireach.ode.switching``) when the equations hold piecewise nodes: ``plan``
    #: is then the set-valued one (order 0 only), and each step integrates the smooth field its set resolves to
    switching: Switching | None = None

    def resolved(self, plan: Plan) -> "VectorField":
        """Return this field with the smooth ``plan`` (one output per equation) in place of the piecewise one."""
        return replace(self, plan=plan, outputs=_outputs(plan, self), switching=None)

    @classmethod
    def from_equations(cls, equations: Mapping[str, object], constants: Sequence[str] = (),
                       parameters: Mapping[str, float] | None = None, clock: str | None = None) -> "VectorField":
        """Return the field of ``equations`` (name -> expression text or Expr) with held ``constants``.

        Variables are ordered as ``equations``, then ``clock`` when given (the
        name of the time, which the equations may read: a non-autonomous
        field), then ``constants``; ``parameters`` (name -> number) are
        substituted exactly.
        """
        names = tuple(equations) + ((clock,) if clock is not None else ()) + tuple(constants)
        if len(set(names)) != len(names):
            if clock is not None and names.count(clock) > 1:
                raise InputError(f"{clock!r} is the time; it cannot also be a state or a constant")
            raise InputError(f"variables {list(names)}: a name is both a state and a constant")
        exprs = []
        for name, rhs in equations.items():
            try:
                e = rhs if isinstance(rhs, Expr) else parse(str(rhs))
            except ExpressionError as exc:
                raise ExpressionError(f"equation for {name!r}: {exc}") from None
            if parameters:
                e = e.substitute({k: v for k, v in parameters.items() if k in e.variables()})
            unknown = sorted(e.variables() - set(names))
            if unknown:
                raise ExpressionError(f"equation for {name!r}: unknown name(s) {unknown}; "
                                      f"known are the states and constants {list(names)}")
            exprs.append(e)
        n = len(equations) + (clock is not None)
        dynamic = tuple(i < n for i in range(len(names)))
        tick = len(equations) if clock is not None else None
        if has_piecewise(exprs):
            switching = Switching(dict(zip(equations, exprs)), names)
            field = cls(switching.plan, names, dynamic, (), tick, switching)
            return replace(field, outputs=_outputs(switching.plan, field))
        program = compile(exprs, names)
        plan = Plan(program, where="right-hand side")
        outputs = tuple(plan.outputs) + ((-1,) if clock is not None else ()) + tuple(-1 for _ in constants)
        return cls(plan, names, dynamic, outputs, tick)


def _outputs(plan: Plan, field: VectorField) -> tuple[int, ...]:
    """Return the derivative slot of every variable: the plan's outputs for the equations, -1 for the others."""
    return tuple(plan.outputs) + (-1,) * (len(field.names) - len(plan.outputs))


def _inflate(bl, bh, nl, nh, inflation: float):
    """Return the a-priori box ``[bl, bh]`` grown to hold ``[nl, nh]``, padded by ``inflation`` times its width
    (plus ``1e-12`` relative, so that a point can grow)."""
    w = np.maximum(sub_down(nh, nl), 0.0)
    pad = up(inflation * w + 1e-12 * (1.0 + np.maximum(np.abs(nl), np.abs(nh))))
    return sub_down(np.minimum(bl, nl), pad), add_up(np.maximum(bh, nh), pad)


def _enclose_length(t0: float, t1: float) -> tuple[float, float]:
    d = t1 - t0
    s, e = two_sum(t0, d)
    if s == t1 and e == 0:
        return d, d
    return max(float(down(d)), 0.0), float(up(d))


def _powers_up(h: float, n: int) -> np.ndarray:
    p = np.empty(n + 1)
    p[0] = 1.0
    for k in range(1, n + 1):
        p[k] = mul_up(p[k - 1], h)
    return p


def _frame(b: tm.Basis, c, lo, hi, parallelepiped: bool = False):
    """Return ``(c, lo, hi)``: the remainder re-expressed in new remainder coordinates (enclosure).

    Lohner's method ("Einschliessung der Lösung gewöhnlicher Anfangs- und
    Randwertaufgaben", 1988) applied to the ``k = b.extra`` remainder
    coordinates ``rho`` of ``m`` Taylor models ``p(xi) + C rho + D (rho x xi) + [w]``
    (the cross terms ``D`` kept during the step are boxed into ``w`` here).
    The ``k - m`` largest columns of ``C`` are kept as they are (exact: they
    never wrap); the other ``m`` and ``w`` are re-expressed in ``m`` new
    coordinates: for a regular frame ``B``, ``C' rho + w = B diag(s) rho'`` for
    some ``rho'`` in ``[-1, 1]^m`` when ``s >= |B^-1 C'| 1 + |B^-1| |w|``. The
    remainder's shape is thus carried through the flow by the polynomial
    instead of being boxed at every step (the wrapping effect).

    The frames tried come from the column-pivoted QR decomposition of
    ``[C', diag(|w|)]`` (largest columns first; where ``C'`` is rank deficient,
    as with a closed loop's new control and disturbance rows, the axes of the
    largest new remainders, so that a new interval gets a coordinate of its
    own): the orthonormal ``Q`` (the QR method) and, with ``parallelepiped``
    (closed loops), the pivot columns themselves (the parallelepiped method,
    exact for the columns it keeps),
    completed by ``Q``'s columns where a pivot is negligible. Of the frames
    whose coordinates are at most ``_WIDTH_SLACK`` wider in total than the
    narrowest, the one whose parallelotope ``B diag(s)`` has the smaller volume
    is kept: the volume keeps the columns' correlations (parallel columns stay
    exact; an orthonormal frame would box them), the width bound guards
    against the parallelepiped's drift into long thin frames over long
    horizons (Lohner's instability). Plain ODEs keep the QR method alone: with
    one coordinate per variable and every column re-framed, the
    parallelepiped drifts (Van der Pol, Lorenz and Roessler over Flow*'s
    horizons blow up). Any regular frame is sound.
    """
    m, k = c.shape[0], b.extra
    plain = b.plain
    mid = 0.5 * lo + 0.5 * hi
    c = c.copy()
    c0 = c[:, 0] + mid
    shift_err = np.abs(c0) * 2.0**-53
    cross = abs_sum_up(c[:, plain + k:], axis=1)  # rho_j x_i terms, |x_i| <= 1: boxed into the remainder
    r = add_up(add_up(np.maximum(sub_up(hi, mid), sub_up(mid, lo)), up(shift_err)), cross)
    c[:, 0] = c0
    c[:, plain + k:] = 0.0
    coords = c[:, plain:plain + k]
    order = np.argsort(-np.abs(coords).sum(axis=0), kind="stable")
    slots = np.sort(order[k - m:])  # the m smallest columns: re-framed together with w
    C = coords[:, slots]
    G = np.hstack([C, np.diag(r)])
    Q, pivots, perm = _pivoted_qr(G)
    kept = pivots > 2.0**-40 * max(float(pivots[0]), 2.0**-1022)
    P = np.where(kept[None, :], G[:, perm], Q)
    found = []
    for B, X in ((P, _inverse(P)), (Q, Q.T)) if parallelepiped else ((Q, Q.T),):
        s = None if X is None else _frame_scales(B, X, C, r)
        if s is not None:
            # (log volume of the parallelotope B diag(s), degenerate sides floored; its total width; its columns)
            newC = B * s[None, :]
            found.append((float(np.linalg.slogdet(B)[1] + np.sum(np.log(np.maximum(s, 2.0**-1074)))),
                          float(np.abs(newC).sum()), newC))
    if not found:
        coords[:, slots] = 0.0
        r = add_up(r, abs_sum_up(C, axis=1))
        return c, -r, r
    narrowest = min(width for _, width, _ in found)
    newC = min((f for f in found if f[1] <= narrowest * (1.0 + _WIDTH_SLACK)), key=lambda f: f[0])[2]
    err = up(np.sum(np.abs(newC), axis=1) * (2.0**-52) + m * 2.0**-1074)
    coords[:, slots] = newC
    return c, -err, err


#: A frame may be this much wider (total width of its coordinates) than the narrowest and still win by its volume.
_WIDTH_SLACK = 0.1

#: Halvings of a Taylor step whose enclosure crosses a switching surface before a switching step is taken instead.
DECISION_HALVINGS = 6
#: A switching step widens each state by at most this fraction of its width (or by ``abs_tol``, when larger).
SWITCH_GROWTH = 0.1
#: Step sizes a switching step tries before the flowpipe ends "unknown".
SWITCH_TRIES = 16


def _pivoted_qr(G):
    """Return ``(Q, pivots, perm)``: Householder QR of ``G`` (m x p, p >= m) with column pivoting (Businger-Golub).

    ``Q`` is orthonormal (up to rounding), ``perm`` the first ``m`` pivot
    columns in order and ``pivots`` the magnitudes of R's diagonal; a pivot of 0
    (nothing left) keeps the corresponding column of ``Q`` from the identity.
    """
    m, p = G.shape
    R = np.array(G, dtype=np.float64)
    Q = np.eye(m)
    perm = np.arange(p)
    pivots = np.zeros(m)
    for i in range(m):
        rest = R[i:, i:]
        j = i + int(np.argmax(np.add.reduce(rest * rest, axis=0)))
        if j != i:
            R[:, [i, j]] = R[:, [j, i]]
            perm[i], perm[j] = perm[j], perm[i]
        x = R[i:, i]
        alpha = math.sqrt(float(x @ x))
        pivots[i] = alpha
        if alpha == 0.0:
            break
        v = x.copy()
        v[0] += math.copysign(alpha, float(x[0]))
        beta = 2.0 / float(v @ v)
        rest -= v[:, None] * (beta * (v @ rest))[None, :]  # rank-one updates, as np.outer forms them
        Q[:, i:] -= (Q[:, i:] @ v)[:, None] * (beta * v)[None, :]
    return Q, pivots, perm[:m]


def _inverse(B):
    """Return a float approximation of ``B^-1``, or None when ``B`` is numerically singular."""
    try:
        X = np.linalg.inv(B)
    except np.linalg.LinAlgError:
        return None
    return X if np.all(np.isfinite(X)) else None


def _frame_scales(B, X, C, r):
    """Return ``s >= |B^-1 C| 1 + |B^-1| r`` (rigorous, with ``X ~ B^-1``), or None when that cannot be proved.

    ``B^-1 = (X B)^-1 X`` and ``|X B - I| <= E`` entrywise with ``e = ||E||_inf < 1/2``
    give ``B^-1 = X + F X`` with ``||F||_inf <= e / (1 - e)``, so every entry of
    ``|B^-1 - X|`` is at most ``delta``.
    """
    m = B.shape[0]
    g = float(gamma_up(m + 2))
    E = np.abs(X @ B - np.eye(m)) + g * (np.abs(X) @ np.abs(B))
    e = float(up(np.max(np.sum(E, axis=1)) * (1.0 + 4 * g)))
    if not e < 0.5:
        return None
    absX = np.abs(X)
    delta = float(up(e / (1.0 - e) * (1.0 + 4 * g)) * max(1.0, float(np.max(np.sum(absX, axis=1)))))
    absC = np.abs(C)
    T = np.abs(X @ C) + g * (absX @ absC) + delta * np.sum(absC, axis=0)[None, :]
    s = T.sum(axis=1) + (absX + delta) @ r
    s = up(s * (1.0 + 4 * g * (m + 2)))
    return s if np.all(np.isfinite(s)) else None


class _Stepper:
    """Integration state: the current Taylor models (with remainder coordinates), the field and the options.

    The time (``field.clock``) is not framed: its Taylor model is set to the
    exact constant ``t`` at every step's start, its jet is ``t + s``, so it
    takes no remainder coordinate and has no remainder.
    """

    def __init__(self, field: VectorField, x: TMVector, options: IntegratorOptions, lagrange=None, t: float = 0.0):
        m = x.coeffs.shape[0]
        if m != len(field.names):
            raise InputError(f"{m} initial Taylor models for the {len(field.names)} "
                             f"variables {list(field.names)}")
        if lagrange is not None and np.shape(lagrange) != (m,):
            raise InputError(f"lagrange: {np.shape(lagrange)} values for the {m} variables {list(field.names)}")
        self.field, self.opt = field, options
        self.nvars, self.order = x.nvars, x.order
        self.framed = np.array([i for i in range(m) if i != field.clock], dtype=np.int64)
        # one coordinate per framed variable; twice that when they persist across integrations (closed loops), so
        # that the largest columns are kept exactly while the others absorb each period's new intervals
        k = 2 * self.framed.size if options.keep_coordinates else self.framed.size
        self.b = tm.basis(x.nvars, x.order, k)
        self.b0 = tm.basis(0, 0)
        self.dyn = np.array(field.dynamic)
        self._fields: dict = {}  # the smooth fields a piecewise one resolved to, by plan
        # a seed that is not finite would keep every a-priori box from passing: no seed there
        seed = np.zeros(m) if lagrange is None else np.abs(np.asarray(lagrange, dtype=np.float64))
        self.last_lagrange = np.where(np.isfinite(seed), seed, 0.0)
        if x.extra not in (0, k):
            raise InputError(f"initial Taylor models with {x.extra} remainder coordinates; expected 0 or {k}")
        if x.extra == k:
            # remainder coordinates handed on by an earlier integration (``keep_coordinates``): continued
            c, lo, hi = x.coeffs.copy(), x.lo, x.hi
        else:
            p = x.project()
            c = np.zeros((m, self.b.ncoef))
            c[:, : self.b.plain] = p.coeffs
            lo, hi = p.lo, p.hi
        self.c, self.lo, self.hi = self._frame(c, lo, hi, t)

    def _frame(self, c, lo, hi, t: float):
        """Return the Taylor models re-framed (``_frame``), the time's set to the exact constant ``t``."""
        self.t = t
        if self.field.clock is None:
            return _frame(self.b, c, lo, hi, self.opt.keep_coordinates)
        rows = self.framed
        fc, fl, fh = _frame(self.b, c[rows], lo[rows], hi[rows], self.opt.keep_coordinates)
        c, lo, hi = np.zeros_like(c), np.zeros(c.shape[0]), np.zeros(c.shape[0])
        c[rows], lo[rows], hi[rows] = fc, fl, fh
        c[self.field.clock, 0] = t
        return c, lo, hi

    def state(self) -> TMVector:
        return TMVector(self.c, self.lo, self.hi, self.nvars, self.order, self.b.extra)

    def jet(self, field: VectorField | None = None):
        f = field or self.field
        return run_jet(f.plan, self.b, self.c, self.lo, self.hi, f.dynamic, f.outputs, self.opt.order_t, f.clock)

    def propose(self, rl, rh) -> float:
        opt = self.opt
        if opt.fixed_step is not None:
            return min(opt.fixed_step, opt.max_step)
        mag = np.maximum(np.abs(rl), np.abs(rh))[self.dyn]
        h = opt.max_step
        K = opt.order_t
        for k in (K - 1, K):
            if k < 1:
                continue
            a = mag[:, k]
            a = a[a > 0]
            if a.size:
                h = min(h, float(np.min((opt.abs_tol / a) ** (1.0 / k))))
        return max(0.9 * h, opt.min_step)

    def validate(self, rl, rh, hh: float, t: float, field: VectorField | None = None):
        """Return ``(B, E)`` proving the step ``[0, hh]`` from time ``t``, or raise ValidationError / DomainError.

        The time's row is exact: its box is the step's time interval ``[t, t + hh]`` (rounded up), its
        Lagrange factor 0 (its series ends at order 1). ``field`` (default: the stepper's) is the smooth field
        the proof is about.
        """
        K = self.opt.order_t
        p = _powers_up(hh, K + 1)
        tl, th = tm.imul(rl, rh, 0.0, p[None, : K + 1])
        tl[:, 0], th[:, 0] = rl[:, 0], rh[:, 0]
        pl, ph = tm.isum(tl, th, axis=1)
        # first guess: the polynomial part plus twice the last step's Lagrange term, so one try usually suffices
        guess = up(2.0 * self.last_lagrange * p[K + 1])
        bl, bh = sub_down(pl, guess), add_up(ph, guess)
        f = field or self.field
        clock = f.clock
        for _ in range(self.opt.picard_tries):
            if clock is not None:
                bl[clock], bh[clock] = t, add_up(t, hh)
            c0, l0, h0 = tm.constant(self.b0, bl, bh)
            jc, jl, jh = run_jet(f.plan, self.b0, c0, l0, h0, f.dynamic, f.outputs, K + 1, clock)
            tm.check_finite(jc, jl, jh, "a-priori enclosure")
            el, eh = tm.bound(self.b0, jc[:, K + 1], jl[:, K + 1], jh[:, K + 1])
            rem_l, rem_h = tm.imul(el, eh, 0.0, p[K + 1])
            nl, nh = add_down(pl, rem_l), add_up(ph, rem_h)
            if clock is not None:
                el[clock] = eh[clock] = 0.0
                nl[clock], nh[clock] = bl[clock], bh[clock]
            if ((bl <= nl) & (nh <= bh)).all():
                self.last_lagrange = np.maximum(np.abs(el), np.abs(eh))
                return (nl, nh), (el, eh)
            bl, bh = _inflate(bl, bh, nl, nh, self.opt.inflation)
        raise ValidationError("the Picard inclusion of the a-priori enclosure failed "
                              f"after {self.opt.picard_tries} inflations")

    def advance(self, jc, jl, jh, hl: float, hh: float, el, eh, t: float):
        """Set the Taylor models to their values at ``s`` in ``[hl, hh]`` (the step's end, time ``t``)."""
        K = jc.shape[1] - 1
        c, lo, hi = jc[:, K], jl[:, K], jh[:, K]
        for k in range(K - 1, -1, -1):
            c, lo, hi = tm.add(*tm.scale(c, lo, hi, hl, hh), jc[:, k], jl[:, k], jh[:, k])
        pl, ph = hl, hh
        for _ in range(K):
            pl, ph = float(mul_down(pl, hl)), float(mul_up(ph, hh))
        rl, rh = tm.imul(el, eh, pl, ph)
        lo, hi = add_down(lo, rl), add_up(hi, rh)
        tm.check_finite(c, lo, hi, "state at the end of a step")
        self.c, self.lo, self.hi = self._frame(c, lo, hi, t)

    def resolved_field(self):
        """Return ``(field, exprs)``: the smooth field the current Taylor models resolve the piecewise one to
        (``fmireach.ode.switching``), None where a node it needs is undecided over their range."""
        sw = self.field.switching
        try:
            resolved = sw.resolve(sw.decisions(self.b, self.c, self.lo, self.hi))
        except (DomainError, ValidationError):
            return None
        if resolved is None:
            return None
        exprs, plan = resolved
        if plan not in self._fields:
            self._fields[plan] = self.field.resolved(plan)
        return self._fields[plan], exprs

    def keeps(self, box, exprs) -> bool:
        """Return whether the box ``(lo, hi)`` resolves the piecewise field to ``exprs`` too (the same nodes)."""
        sw = self.field.switching
        try:
            resolved = sw.resolve(sw.decisions(self.b0, *tm.constant(self.b0, *box)))
        except (DomainError, ValidationError):
            return False
        return resolved is not None and all(a is b for a, b in zip(resolved[0], exprs))

    def first_order_box(self, xl, xh, hh: float, t: float):
        """Return ``(N, F)``: boxes with every Filippov solution from the range ``[xl, xh]`` in
        ``N = [xl, xh] + [0, hh] F`` over the step ``[0, hh]`` from time ``t``, ``F`` enclosing the field on ``N``;
        raise ValidationError / DomainError.

        ``F = F(B)`` is the set-valued interval evaluation over a box ``B`` (the piecewise nodes undecided on
        ``B`` enclose all their branches, so Filippov's convex hull), and ``[xl, xh] + [0, hh] F(B)`` lies in
        ``B``'s interior for every state (the held constants do not move, the time is exact): a solution leaving
        ``B`` would be inside it at its first exit, where ``x(s) - x(0) ∈ s F(B)``.
        """
        f = self.field
        clock = f.clock
        strict = self.dyn.copy()
        if clock is not None:
            strict[clock] = False
        bl, bh = xl.copy(), xh.copy()
        for _ in range(self.opt.picard_tries + 1):
            if clock is not None:
                bl[clock], bh[clock] = t, add_up(t, hh)
            c0, l0, h0 = tm.constant(self.b0, bl, bh)
            jc, jl, jh = run_jet(f.plan, self.b0, c0, l0, h0, f.dynamic, f.outputs, 1, clock)
            tm.check_finite(jc, jl, jh, "a-priori enclosure")
            fl, fh = tm.bound(self.b0, jc[:, 1], jl[:, 1], jh[:, 1])
            ml, mh = tm.imul(fl, fh, 0.0, hh)
            nl, nh = add_down(xl, ml), add_up(xh, mh)
            if clock is not None:
                nl[clock], nh[clock] = bl[clock], bh[clock]
            inside = np.where(strict, (bl < nl) & (nh < bh), (bl <= nl) & (nh <= bh))
            if inside.all():
                return (nl, nh), (fl, fh)
            bl, bh = _inflate(bl, bh, nl, nh, self.opt.inflation)
        raise ValidationError("the first-order enclosure of a switching step failed "
                              f"after {self.opt.picard_tries} inflations")

    def switching_step(self, t: float, stop: float):
        """Return ``_smooth_step``'s result for one first-order step of the differential inclusion (Filippov).

        With ``N``, ``F`` of ``first_order_box``, every solution satisfies ``x(s) ∈ X0(xi) + [0, hh] F`` on the
        step, and ``x'(s)`` lies in ``G(xi)``: the field in Taylor-model arithmetic at order 0 on ``X0`` with its
        remainder widened by ``[0, hh] F``, the nodes undecided there enclosed by their relaxations (convex in
        the value for each ``xi``, and linear in the states: contraction is kept). So
        ``x(s) = X0(xi) + s G(xi)``: the jet ``(X0, G)`` with Lagrange factor 0. The step is the largest (from
        an estimate over ``X0``, shrunk where it does not hold) with ``hh * width(G's remainder)`` within
        ``max(abs_tol, SWITCH_GROWTH * width)`` of every state: the relaxation's own width is not a local error
        that smaller steps reduce, so it is bounded relative to the set, not absolutely.
        """
        f, opt = self.field, self.opt
        clock = f.clock
        rows = self.dyn.copy()
        if clock is not None:
            rows[clock] = False
        xl, xh = tm.bound(self.b, self.c, self.lo, self.hi)
        x_width = sub_down(xh, xl)[rows]
        try:
            jc, jl, jh = run_jet(f.plan, self.b, self.c, self.lo, self.hi, f.dynamic, f.outputs, 1, clock)
            width = sub_up(jh[:, 1], jl[:, 1])[rows]
            gl, gh = tm.bound(self.b, jc[:, 1], jl[:, 1], jh[:, 1])
            spread = sub_down(gh, gl)[rows]
        except (DomainError, ValidationError):
            width = spread = np.zeros(int(rows.sum()))
        h = min(opt.max_step, opt.fixed_step or opt.max_step)
        tol = np.maximum(opt.abs_tol, SWITCH_GROWTH * x_width)
        if np.any(width > 0):
            h = min(h, 0.9 * float(np.min(tol[width > 0] / width[width > 0])))
        h = max(h, opt.min_step)
        cause = f"its relaxation stayed wider than the tolerance over {SWITCH_TRIES} step sizes"
        for _ in range(SWITCH_TRIES):
            t_next = stop if t + h >= stop else float(t + h)
            hl, hh = _enclose_length(t, t_next)
            try:
                (nl, nh), (fl, fh) = self.first_order_box(xl, xh, hh, t)
                wl, wh = tm.imul(fl, fh, 0.0, hh)
                jc, jl, jh = run_jet(f.plan, self.b, self.c, add_down(self.lo, wl), add_up(self.hi, wh),
                                     f.dynamic, f.outputs, 1, clock)
                tm.check_finite(jc, jl, jh, "the field over a switching step")
                grow = mul_up(sub_up(jh[:, 1], jl[:, 1])[rows], hh)
                # relative to the state's width and the spread its field gives it over the step anyway
                tol = np.maximum(opt.abs_tol, SWITCH_GROWTH * (x_width + hh * spread))
                if np.all(grow <= tol) or h <= opt.min_step:  # the width bounds quality, not soundness
                    break
                # towards the estimate, by at most 8 per try: a shorter step may leave the relaxation out entirely
                h = max(min(0.5 * h, max(0.9 * h * float(np.min(tol / grow)), 0.125 * h)), opt.min_step)
                continue
            except (DomainError, ValidationError) as exc:
                cause = str(exc)
                h = 0.5 * min(h, t_next - t)
            if h < opt.min_step:
                break
        else:
            h = 0.0
        if h < opt.min_step:
            raise _Stuck(f"no switching step of at least min_step = {opt.min_step} could be validated ({cause})")
        jc[:, 0], jl[:, 0], jh[:, 0] = self.c, self.lo, self.hi
        # the hull: N, and the jet's range over the step (both enclosures)
        gl, gh = tm.bound(self.b, *tm.add(*tm.scale(jc[:, 1], jl[:, 1], jh[:, 1], 0.0, hh), self.c, self.lo, self.hi))
        box = (np.maximum(nl, gl), np.minimum(nh, gh))
        zero = np.zeros(jc.shape[0])
        try:
            self.advance(jc, jl, jh, hl, hh, zero, zero, t_next)
        except (DomainError, ValidationError) as exc:
            raise _Stuck(str(exc)) from None
        return t_next, box, (zero, zero.copy()), (jc, jl, jh)

    def final(self) -> TMVector:
        """Return the current Taylor models: with their remainder coordinates under ``keep_coordinates``,
        else in the domain variables only (coordinates bounded, then shrink wrapped when enabled)."""
        if self.opt.keep_coordinates:
            return self.state()
        x = self.state().project()
        if self.opt.shrink_wrap:
            wrapped = shrink_wrap(x.basis, x.coeffs, x.lo, x.hi)
            if wrapped is not None:
                c, lo, hi = wrapped
                if self.field.clock is not None:  # the time's row is a constant: its rounding margin is not needed
                    c, lo, hi = c.copy(), lo.copy(), hi.copy()
                    c[self.field.clock], lo[self.field.clock], hi[self.field.clock] = 0.0, 0.0, 0.0
                    c[self.field.clock, 0] = self.t
                x = TMVector(c, lo, hi, x.nvars, x.order)
        return x


def integrate(field: VectorField, x0: TMVector, t_start: float, t_end: float,
              options: IntegratorOptions | None = None, land_at: Sequence[float] = (),
              states: Sequence[str] | None = None, check: Callable[[], None] | None = None,
              lagrange=None) -> Flowpipe:
    """Return the flowpipe of ``field`` from the Taylor models ``x0`` at ``t_start`` to ``t_end``.

    The core entry point: every true solution from the set of ``x0`` lies, at
    each covered time, in the segment whose interval holds it; steps end
    exactly on ``land_at`` and ``t_end``; ``Flowpipe.final`` holds the Taylor
    models at the last time reached, in ``x0``'s domain variables (rescaled by
    shrink wrapping when enabled; with their remainder coordinates under
    ``keep_coordinates``). The hulls cover the variables listed in
    ``states`` (default: all of the field's variables). A non-autonomous
    field's time (``field.clock``) starts at ``t_start`` exactly, whatever
    its row of ``x0`` holds; its hull over a step is the step's time
    interval. ``check``, when given, is called before every step; an
    exception it raises (a deadline passed) ends the integration and
    propagates. ``lagrange``, when given
    (one magnitude per variable of the field, as ``Flowpipe.lagrange()`` of
    an earlier integration returns), seeds the first step's a-priori
    enclosure as each later step is seeded by its predecessor's: a guess,
    which changes the box the Picard test is run on but not what a passed
    test proves.
    """
    opt = options or IntegratorOptions()
    if x0.order != opt.order_q:
        raise InputError(f"initial Taylor models of order {x0.order}; the options ask for order_q = {opt.order_q}")
    if not (np.isfinite(t_start) and np.isfinite(t_end) and t_end >= t_start):
        raise InputError(f"time span [{t_start}, {t_end}]: expected finite t_start <= t_end")
    names = tuple(states) if states is not None else field.names
    keep = np.array([field.names.index(n) for n in names], dtype=np.int64)
    stepper = _Stepper(field, x0, opt, lagrange, float(t_start))
    stops = sorted({float(t) for t in land_at if t_start < t < t_end} | {float(t_end)})
    pipe = Flowpipe(names, [], final=x0)
    t = float(t_start)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        # overflow becomes inf, which check_finite turns into "unknown"
        _run(pipe, stepper, stops, t, keep, check)
    return pipe


class _Stuck(Exception):
    """A step that cannot be taken; the message is the flowpipe's reason (without the time)."""


def _run(pipe: Flowpipe, stepper: _Stepper, stops: list[float], t: float, keep,
         check: Callable[[], None] | None) -> None:
    """Return nothing; append the segments from ``t`` through every stop to ``pipe`` and set its outcome."""
    opt = stepper.opt
    step = _smooth_step if stepper.field.switching is None else _piecewise_step
    for stop in stops:
        while t < stop:
            if check is not None:
                check()
            if len(pipe.segments) >= opt.max_steps:
                _unknown(pipe, t, f"the step limit max_steps = {opt.max_steps} was reached", stepper)
                return
            try:
                t_next, box, (el, eh), (jc, jl, jh) = step(stepper, t, stop)
            except _Stuck as exc:
                _unknown(pipe, t, str(exc), stepper)
                return
            jet = tuple(TMVector(jc[:, k], jl[:, k], jh[:, k], stepper.nvars, stepper.order, stepper.b.extra)
                        for k in range(jc.shape[1]))
            pipe.segments.append(Segment((t, t_next), box[0][keep], box[1][keep], jet, el, eh))
            t = t_next
    pipe.final = stepper.final()


def _smooth_step(stepper: _Stepper, t: float, stop: float, field: VectorField | None = None, keeps=None):
    """Return ``(t_next, hull, lagrange, jet)`` of one proved Taylor step from ``t`` (towards ``stop``), the
    Taylor models advanced to ``t_next``; raise _Stuck where no step can be proved.

    ``field`` is the smooth field to integrate (default: the stepper's); ``keeps(hull)``, when given, tells
    whether the step's proved enclosure keeps the branches that field was resolved with: the step is halved
    while it does not, at most ``DECISION_HALVINGS`` times, after which None is returned.
    """
    opt = stepper.opt
    try:
        jc, jl, jh = stepper.jet(field)
        tm.check_finite(jc, jl, jh, "Taylor coefficients")
    except (DomainError, ValidationError) as exc:
        raise _Stuck(f"the Taylor coefficients cannot be enclosed: {exc}") from None
    rl, rh = tm.bound(stepper.b, jc, jl, jh)
    h = stepper.propose(rl, rh)
    broken = 0
    while True:
        t_next = stop if t + h >= stop else float(t + h)
        hl, hh = _enclose_length(t, t_next)
        try:
            box, lagrange = stepper.validate(rl, rh, hh, t, field)
            if keeps is None or keeps(box):
                break
            broken += 1
            if broken > DECISION_HALVINGS:
                return None
            cause = "the enclosure crosses a switching surface"
        except (DomainError, ValidationError) as exc:
            cause = str(exc)
        h = 0.5 * min(h, t_next - t)
        if h < opt.min_step:
            if broken:
                return None
            raise _Stuck(f"no step of at least min_step = {opt.min_step} could be validated ({cause}); the "
                         "solution may blow up or leave the domain of the right-hand side")
    try:
        stepper.advance(jc, jl, jh, hl, hh, *lagrange, t_next)
    except (DomainError, ValidationError) as exc:
        raise _Stuck(str(exc)) from None
    return t_next, box, lagrange, (jc, jl, jh)


def _piecewise_step(stepper: _Stepper, t: float, stop: float):
    """Return ``_smooth_step``'s result for a field with piecewise nodes: a Taylor step of the smooth field the
    starting set resolves to, when its proved enclosure keeps the branches; else a switching step."""
    resolved = stepper.resolved_field()
    if resolved is not None:
        field, exprs = resolved
        done = _smooth_step(stepper, t, stop, field, lambda box: stepper.keeps(box, exprs))
        if done is not None:
            return done
    return stepper.switching_step(t, stop)


def _unknown(pipe: Flowpipe, t: float, cause: str, stepper: _Stepper) -> None:
    """Return nothing; end ``pipe`` with status "unknown" and a reason naming the time and cause."""
    pipe.final = stepper.final()
    pipe.status = "unknown"
    pipe.reason = f"at t = {t!r}: {cause}"
