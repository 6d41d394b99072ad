"""Algorithm 1 of Schilling, Forets and Guadalupe (AAAI 2022) on one cell of the initial set.

Per control period k, from the Taylor models ``TM_x`` of the states at
``t = k tau`` over the cell's domain variables ``xi`` in ``[-1, 1]^q``:

1. pre-processing: the controller's input expressions evaluated on ``TM_x``
   (Taylor-model arithmetic, so affine ones are exact and non-affine ones keep
   their dependencies);
2. ``to_zonotope`` (linear part exact, the rest boxed; or, with
   ``[analysis].network_monomials``, ``to_monomial_zonotope``: a generator per
   monomial), the network's zonotope propagation, ``structured(q)`` keeping the
   q tracked columns;
3. back to Taylor models in the *same* domain variables, then post-processing
   (the output expressions of ``y[j]``) on those Taylor models: the controls
   keep their dependency on the states (the paper's point: the control set is
   never boxed);
4. merge states, controls (held: zero dynamics) and free inputs, integrate one
   period with the validated integrator, and take the Taylor models at its end.

The Taylor models handed from one period to the next keep the integrator's
remainder coordinates (``IntegratorOptions.keep_coordinates``): linear extra
variables carrying the remainders of earlier periods (the network's relaxation
errors, disturbances, truncation) with their signs. Steps 1-3 treat them as
domain variables, so the network sees them as exact generators and the controls
keep their columns; the integrator re-frames them with each period's new
intervals. Boxing them instead (or absorbing them by shrink wrapping) loses the
feedback the controller exerts on its own past errors, and the control sets
widen period after period.

A right-hand side that reads ``time`` (a source, a ramp, a forcing term) is
integrated with the time as one more state after the plant's own, with
derivative 1, starting at 0 exactly: the integrator keeps its Taylor model
exact (``t0 + s`` within a step from ``t0``, no remainder, no remainder
coordinate), so the Taylor models of the states depend on it as on any other
state and the step's proof covers its time interval. It is an internal
coordinate: segments, cells and sensitivities are over the plant's states only.

Free inputs with an interval (disturbances) are held within a period but free
between periods: each period enters them as a Taylor model with a zero
polynomial and the interval as remainder, so no period claims the value of
another. Fixed inputs are substituted exactly.

Side conditions of the extracted right-hand side (divisors non-zero, domains of
sqrt and log) are guarded by the rigorous evaluation itself: an enclosure that
reaches a pole or leaves a domain raises ``DomainError`` in the integrator,
which ends the cell as unknown. Conditions on parameters alone are checked once
when the plant is loaded.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from fmireach.arith import Interval, TaylorModel
from fmireach.errors import DomainError, FmireachError, FMUError, ValidationError
from fmireach.expr import RIGOROUS, compile
from fmireach.ode import IntegratorOptions, TMVector, VectorField, integrate
from fmireach.nn import PropagationOptions, propagate_pieces
from fmireach.arith import tmarray as tm
from fmireach.reach import reasons
from fmireach.reach.problem import WINDOW_ROUNDING, Problem
from fmireach.reach.segments import REFINE_BUDGET, check as check_segment
from fmireach.reach.spec import HOLDS, UNKNOWN, VIOLATED, SegmentCheck, Spec, SpecResult
from fmireach.sets import to_zonotope
from fmireach.sets.conversions import LinearLift, to_monomial_zonotope


#: Integration steps allowed per control period: a flowpipe that needs more is blowing up, so it ends unknown.
#: The independent variable, as the extracted equations name it.
TIME = "time"
#: Mode sequences a cell under a mode controller may carry into a period (each is kept for the report and the
#: simulations' check); more stop its flowpipe there (unknown), and smaller cells (refinement) have fewer.
MAX_MODE_SEQUENCES = 10_000


@dataclass(frozen=True)
class CellResult:
    """What one cell produced, as plain picklable data.

    ``segments`` are ``(t0, t1, lo, hi)`` (interval hulls of the states over
    ``[t0, t1]``, order ``states``); ``controls`` are ``(k, lo, hi)`` (interval
    hulls of the controls held over period k); ``specs`` one
    ``(status, time, reason)`` per spec; ``status`` the cell's verdict, with the
    first time it failed or could not be decided and why; ``sensitivity`` a
    score per state of the gain from splitting the cell along it (which side
    to split first; for a cell that holds only the Taylor models' weights);
    ``elapsed_s`` the cell's analysis time; ``stopped`` True when the executor
    ended the cell before its analysis did (a timeout, Ctrl-C, a dead worker):
    such a cell is never bisected.
    """

    lo: tuple[float, ...]
    hi: tuple[float, ...]
    status: str
    time: float | None
    reason: str
    segments: list[tuple[float, float, list[float], list[float]]] = field(default_factory=list)
    controls: list[tuple[int, list[float], list[float]]] = field(default_factory=list)
    specs: list[tuple[str, float | None, str]] = field(default_factory=list)
    sensitivity: tuple[float, ...] = ()
    elapsed_s: float = 0.0
    stopped: bool = False
    #: Why an unknown cell is undecided and what to try (``fmireach.reach.reasons.explain``), None otherwise.
    explanation: dict | None = None
    #: With a mode controller: the mode sequences the cell's branches followed (mode names, one per period run);
    #: every trajectory from the cell takes one of them (the first periods of one, where the cell stopped early).
    modes: list[list[str]] = field(default_factory=list)
    #: With a mode controller: the most branches the cell followed in one period.
    branches: int = 0


class Plant:
    """The loaded closed loop of a problem: vector field, network, pre- and post-processing programs.

    Built once per process and problem (it extracts and cross-checks the FMU's
    equations and loads the network); ``reach_cell`` then runs any cell.
    ``equations`` is the right-hand side the engine encloses: state -> expression
    over the states, ``time``, the controls and the free inputs (``self.free``), the
    parameters and fixed inputs substituted. ``integrated`` names the
    variables the integrator carries from period to period: ``states``, then
    ``time`` when the right-hand side reads it.
    """

    def __init__(self, problem: Problem):
        from fmireach.fmu.cache import extract_cached
        from fmireach.nn import load as load_network

        self.problem = problem
        self.states = problem.states
        # extraction and its cross-check, skipped when this FMU's bytes were already checked (the cache)
        ode, _ = extract_cached(problem.fmu, problem.parameters or None, region=_region(problem))
        _check_parameter_conditions(problem, ode)
        c = problem.controller
        self.controls = tuple(c.outputs) if c is not None else ()
        fixed = {u: lo for u, (lo, hi) in problem.inputs.items() if lo == hi}
        self.free = tuple(u for u, (lo, hi) in problem.inputs.items() if lo < hi)
        self.free_lo = np.array([problem.inputs[u][0] for u in self.free], dtype=np.float64)
        self.free_hi = np.array([problem.inputs[u][1] for u in self.free], dtype=np.float64)
        held = self.controls + self.free
        unused = [u for u in ode.inputs if u not in held and u not in fixed]
        if unused:
            raise FMUError(f"{problem.fmu}: input(s) {unused} neither driven by the controller nor given in [inputs]")
        constants = {**ode.parameters, **fixed}
        self.equations = {s: ode.derivatives[s].substitute(constants) for s in self.states}
        clock = TIME if any(TIME in e.variables() for e in self.equations.values()) else None
        if clock is not None and TIME in self.states + held:
            raise FMUError(f"{problem.fmu}: a state or input is named {TIME!r}, the independent variable its "
                           "right-hand side reads; the equations cannot tell them apart")
        self.integrated = self.states + ((TIME,) if clock is not None else ())
        self.field = VectorField.from_equations(self.equations, constants=held, clock=clock)
        a = problem.analysis
        self.period = c.period if c is not None else problem.horizon
        self.steps = problem.steps if c is not None else 1
        self.options = IntegratorOptions(order_t=a.taylor_order, order_q=a.space_order, abs_tol=a.abs_tol,
                                         max_step=a.max_step or self.period,
                                         min_step=min(a.min_step, a.max_step or self.period),
                                         max_steps=a.max_steps, keep_coordinates=True)
        self.propagation = PropagationOptions(tighten=a.network_tighten, max_generators=a.network_max_generators)
        self.modes = c.modes if c is not None else None
        if self.modes is not None:
            self._load_modes(c)
        elif c is not None:
            # the network the loader read and checked, else (a worker process) read here
            self.network = problem.network if problem.network is not None else load_network(c.onnx, cached=True)
            self.network.check_inputs(len(c.inputs))
            self.pre = compile(list(c.inputs), self.states)
            self.post = compile(list(c.outputs.values()), [f"y[{j}]" for j in range(self.network.n_outputs)])

    def _load_modes(self, c) -> None:
        """Return nothing; load a mode controller's networks (one per mode) and compile its input and rule programs."""
        from fmireach.nn import load as load_network
        from fmireach.nn.modes import CompiledRule

        self.networks = [load_network(path, cached=True) for path in self.modes.networks]
        for net in self.networks:
            net.check_inputs(len(c.inputs))
        self.network = self.networks[self.modes.initial]
        self.pre = compile(list(c.inputs), self.states)
        self.rule = CompiledRule(self.modes, self.integrated)

    # -- one period of the controller ------------------------------------
    def control(self, x: TMVector) -> TMVector:
        """Return the controls' Taylor models over ``x``'s variables, remainder coordinates included (enclosure).

        The remainder coordinates are domain variables like the others here:
        the network sees them as exact generators and the controls keep their
        columns, so the part of the states' uncertainty they carry (earlier
        periods' remainders, disturbances) feeds back with its sign instead of
        being boxed.
        """
        z, lift = self._network_input(x)
        # bounded piecewise over the cell (analysis.network_pieces), joined into one enclosure over all tracked columns
        out = propagate_pieces(self.network, z, lift.q, self.problem.analysis.network_pieces, self.propagation)
        y = lift.taylor_models(out)
        q, order = lift.basis.nvars, lift.basis.order
        u = [_as_tm(v, q, order) for v in self.post.evaluate(y, RIGOROUS)]
        return TMVector.from_taylor_models(u).fold(x.extra)

    def _network_input(self, x: TMVector):
        """Return ``(Z, lift)``: the network's input zonotope over ``x``'s variables (remainder coordinates
        included), with pre(X) ⊆ Z, and the way from a zonotope over Z's tracked columns back to Taylor models
        in those variables (``lift.taylor_models``; ``lift.basis`` their basis).

        By default Z tracks the variables and boxes the non-linear part (``to_zonotope``); with
        ``[analysis].network_monomials`` it tracks every monomial (``to_monomial_zonotope``), so the controls
        keep the states' non-linear dependence on the cell with its sign.
        """
        w = x.unfold()
        q, order = w.nvars, w.order
        n = len(self.states)
        tms = TaylorModel.rows(w.basis, w.coeffs[:n], w.lo[:n], w.hi[:n])
        pre = [_as_tm(v, q, order) for v in self.pre.evaluate(tms, RIGOROUS)]
        if self.problem.analysis.network_monomials:
            return to_monomial_zonotope(pre)
        return to_zonotope(pre), LinearLift(w.basis)

    def reach_cell(self, lo: Sequence[float], hi: Sequence[float],
                   check: Callable[[], None] | None = None) -> CellResult:
        """Return the flowpipe and verdict of the cell ``[lo, hi]`` (states in ``self.states`` order).

        Every true closed-loop trajectory from the cell lies, at each covered
        time, in a segment covering it; a step that cannot be proved ends the
        cell as unknown with its reason. ``check`` is called every period and
        every integration step; what it raises (a deadline) propagates.
        """
        if self.modes is not None:
            return self._reach_branches(lo, hi, check)
        start = time.perf_counter()
        lo = tuple(float(v) for v in lo)
        hi = tuple(float(v) for v in hi)
        n, shown = len(self.integrated), len(self.states)
        # the time, when integrated, starts at 0 exactly: a point, so no domain variable
        x = TMVector.from_box(lo + (0.0,) * (n - shown), hi + (0.0,) * (n - shown), self.options.order_q)
        checks: list[list[SegmentCheck]] = [[] for _ in self.problem.specs]
        held: list = [None] * len(self.problem.specs)  # per spec: (check, segment, period's states) to explain
        segments, controls = [], []
        status, when, reason = None, None, ""
        width = np.array(hi) - np.array(lo)
        lagrange = None  # the last period's Lagrange factors: the next period's first a-priori guess
        for k in range(self.steps):
            last = x  # the states that started the last period run, for the choice of a split
            t0, t1 = self._period(k)
            if check is not None:
                check()
            try:
                merged = self._merge(x, k, controls)
                pipe = integrate(self.field, merged, t0, t1, self.options,
                                 land_at=_landings(self.problem.specs, t0, t1), states=self.integrated,
                                 check=check, lagrange=lagrange)
            except (DomainError, ValidationError, ZeroDivisionError) as exc:
                status, when, reason = UNKNOWN, t0, f"period {k} at t = {t0:g}: {exc}"
                reason = reasons.with_divergence(reason, self.states, segments)
                break
            for s in pipe.segments:
                segments.append((s.t[0], s.t[1], s.lo[:shown].tolist(), s.hi[:shown].tolist()))
                for i, (spec, found) in enumerate(zip(self.problem.specs, checks)):
                    # once a spec cannot hold on the cell, its later segments are recorded without bisection
                    lost = spec.kind != "eventually" and any(c.status in (UNKNOWN, VIOLATED) for c in found)
                    c = check_segment(spec, s, self.integrated, budget=0 if lost else REFINE_BUDGET)
                    if c is not None:
                        found.append(c)
                        if c.status == UNKNOWN and (held[i] is None or spec.undecided([held[i][0], c]) is c):
                            held[i] = (c, s, x)
            if pipe.status != "ok":
                status, when, reason = UNKNOWN, pipe.segments[-1].t[1] if pipe.segments else t0, \
                    f"period {k}: {pipe.reason}"
                reason = reasons.with_divergence(reason, self.states, segments)  # what blew up, not only the limit
                break
            lagrange = pipe.lagrange()
            f = pipe.final
            x = TMVector(f.coeffs[:n].copy(), f.lo[:n].copy(), f.hi[:n].copy(), f.nvars, f.order, f.extra)
            if _decided(self.problem.specs, checks, t1):
                break
        results = [_result(i, spec, found) for i, (spec, found) in enumerate(zip(self.problem.specs, checks))]
        explained = None  # the spec whose undecided segment the explanation is about
        if self.problem.specs:
            verdict, vtime, vreason, which = _combine(results)
            if verdict == UNKNOWN and status is not None:
                vtime, vreason = when, reason
            elif verdict == UNKNOWN and held[which] is not None and \
                    held[which][0] is self.problem.specs[which].undecided(checks[which]):
                explained = which
        elif status is None:
            verdict, vtime, vreason = HOLDS, None, "no specification: the flowpipe covers the horizon"
        else:
            verdict, vtime, vreason = status, when, reason
        sens = self._split_scores(last, width) if verdict != HOLDS else _sensitivity(x, width)
        wide = [self.states[j] for j in np.flatnonzero(width > 0)]
        scores = {s: float(v) for s, v in zip(self.states, sens) if s in wide}
        if explained is not None:
            explanation = self._explain(explained, *held[explained], wide, scores)
        elif verdict == UNKNOWN and status is not None:
            # the flowpipe stopped: smaller cells are what keeps an enclosure from blowing up
            explanation = reasons.stopped_flowpipe(reason, when, scores, self.problem.analysis,
                                                   _grid_cells(self.problem))
        else:
            explanation = None
        return CellResult(lo, hi, verdict, vtime, vreason, segments, controls,
                          [(r.status, r.time, r.reason) for r in results], sens, time.perf_counter() - start,
                          explanation=explanation)

    def _period(self, k: int) -> tuple[float, float]:
        """Return the start and end times of period ``k``."""
        t0 = k * self.period
        # the last period reaches the windows' ends too where steps * period rounds just below one (the
        # loader keeps windows within WINDOW_ROUNDING of the horizon); never further: the control is held
        t1 = (k + 1) * self.period if k + 1 < self.steps else max(
            [self.problem.horizon] + [s.window[1] for s in self.problem.specs
                                      if s.window[1] <= self.problem.horizon * (1 + WINDOW_ROUNDING)])
        return t0, t1

    def _reach_branches(self, lo: Sequence[float], hi: Sequence[float],
                        check: Callable[[], None] | None = None) -> CellResult:
        """Return the flowpipe and verdict of the cell ``[lo, hi]`` under a mode controller (``reach_cell``).

        Each period every branch (Taylor models of the states, the mode, the
        mode sequences that led to it) runs its mode's network on its set; each
        mode the argmax may take (``possible_modes``) and, where the kept mode's
        condition is undecided on the set, each outcome of it is a branch of
        the next period, its control the rule's Taylor models over the set.
        Every trajectory from the cell follows one branch, so the union of the
        branches' segments encloses it. A segment that violates a spec refutes
        the cell only on a branch every trajectory follows (no sibling so far);
        elsewhere it is undecided, as the branch may hold no trajectory. More
        than ``max_branches`` (or any, with ``join_branches``) branches of
        one mode are joined into the box hull of their states.
        """
        start = time.perf_counter()
        lo = tuple(float(v) for v in lo)
        hi = tuple(float(v) for v in hi)
        n, shown = len(self.integrated), len(self.states)
        x = TMVector.from_box(lo + (0.0,) * (n - shown), hi + (0.0,) * (n - shown), self.options.order_q)
        specs = self.problem.specs
        checks: list[list[SegmentCheck]] = [[] for _ in specs]
        segments, controls = [], []
        status, when, reason = None, None, ""
        width = np.array(hi) - np.array(lo)
        branches = [_Branch(x, self.modes.initial, ((),), True, None)]
        followed = 0
        for k in range(self.steps):
            t0, t1 = self._period(k)
            if check is not None:
                check()
            count = sum(len(b.histories) for b in branches)
            if count > MAX_MODE_SEQUENCES:
                status, when = UNKNOWN, t0
                reason = (f"period {k} at t = {t0:g}: {count} mode sequences, more than {MAX_MODE_SEQUENCES}; "
                          "smaller cells have fewer (split, max_cells)")
                break
            children = []
            try:
                for b in branches:
                    decisions = self._decisions(b.x, b.mode)
                    for mode, u in decisions:
                        sure = b.sure and len(decisions) == 1
                        merged = self._stack(b.x, u, k, controls)
                        pipe = integrate(self.field, merged, t0, t1, self.options,
                                         land_at=_landings(specs, t0, t1), states=self.integrated,
                                         check=check, lagrange=b.lagrange)
                        for sg in pipe.segments:
                            segments.append((sg.t[0], sg.t[1], sg.lo[:shown].tolist(), sg.hi[:shown].tolist()))
                            for spec, found in zip(specs, checks):
                                lost = spec.kind != "eventually" and any(c.status in (UNKNOWN, VIOLATED)
                                                                         for c in found)
                                c = check_segment(spec, sg, self.integrated, budget=0 if lost else REFINE_BUDGET)
                                if c is not None:
                                    found.append(c if sure or c.status != VIOLATED else
                                                 SegmentCheck(UNKNOWN, c.t, c.bounds))
                        if pipe.status != "ok":
                            status, when = UNKNOWN, pipe.segments[-1].t[1] if pipe.segments else t0
                            reason = f"period {k} (mode {self.modes.values[mode]}): {pipe.reason}"
                            break
                        f = pipe.final
                        children.append(_Branch(
                            TMVector(f.coeffs[:n].copy(), f.lo[:n].copy(), f.hi[:n].copy(), f.nvars, f.order,
                                     f.extra),
                            mode, tuple(h + (mode,) for h in b.histories), sure, pipe.lagrange()))
                    if status is not None:
                        break
            except (DomainError, ValidationError, ZeroDivisionError) as exc:
                status, when, reason = UNKNOWN, t0, f"period {k} at t = {t0:g}: {exc}"
            if status is not None:
                break
            followed = max(followed, len(children))
            branches = self._join(children)
            if _decided(specs, checks, t1):
                break
        results = [_result(i, spec, found) for i, (spec, found) in enumerate(zip(specs, checks))]
        if specs:
            verdict, vtime, vreason, _ = _combine(results)
            if verdict == UNKNOWN and status is not None:
                vtime, vreason = when, reason
        elif status is None:
            verdict, vtime, vreason = HOLDS, None, "no specification: the flowpipe covers the horizon"
        else:
            verdict, vtime, vreason = status, when, reason
        sequences = sorted({h for b in branches for h in b.histories})
        return CellResult(lo, hi, verdict, vtime, vreason, segments, controls,
                          [(r.status, r.time, r.reason) for r in results], _sensitivity(branches[0].x, width),
                          time.perf_counter() - start,
                          modes=[[self.modes.values[i] for i in h] for h in sequences], branches=followed)

    def _decisions(self, x: TMVector, mode: int) -> list[tuple[int, TMVector]]:
        """Return the (new mode, controls' Taylor models) the controller may give over the states ``x`` in ``mode``.

        One per mode no other score is proved larger than on the network's
        output zonotope; for a mode kept whose ``unchanged`` condition the
        Taylor models neither prove nor refute, both controls (enclosures).
        """
        from fmireach.nn.modes import possible_modes

        z, lift = self._network_input(x)
        out = propagate_pieces(self.networks[mode], z, lift.q, self.problem.analysis.network_pieces,
                               self.propagation)
        q, order = lift.basis.nvars, lift.basis.order
        w = x.unfold()
        tms = TaylorModel.rows(w.basis, w.coeffs, w.lo, w.hi)

        def controls(program) -> TMVector:
            u = [_as_tm(v, q, order) for v in program.evaluate(tms, RIGOROUS)]
            return TMVector.from_taylor_models(u).fold(x.extra)

        out_modes = []
        for new in possible_modes(out.center, out.generators):
            truth = self.rule.kept_truth(new, tms) if new == mode else False
            if truth is not True:
                out_modes.append((new, controls(self.rule.outputs[new])))
            if truth is not False:
                out_modes.append((new, controls(self.rule.kept[new])))
        return out_modes

    def _join(self, branches: list["_Branch"]) -> list["_Branch"]:
        """Return the branches, those of one mode joined into the box hull of their states when there are more than
        ``max_branches`` of them (or always, with ``join_branches``): returns B such that every branch's states
        lie in a branch of B of its mode."""
        a = self.problem.analysis
        if not a.join_branches and len(branches) <= a.max_branches:
            return branches
        out = []
        for mode in sorted({b.mode for b in branches}):
            group = [b for b in branches if b.mode == mode]
            if len(group) == 1:
                out.append(group[0])
                continue
            bounds = [b.x.bounds() for b in group]
            lo = np.min([b[0] for b in bounds], axis=0)
            hi = np.max([b[1] for b in bounds], axis=0)
            x = TMVector.from_box(lo, hi, self.options.order_q)
            out.append(_Branch(x, mode, tuple(sorted({h for b in group for h in b.histories})),
                               any(b.sure for b in group), None))
        return out

    def _explain(self, index: int, c: SegmentCheck, seg, x: TMVector, wide: Sequence[str], scores: dict) -> dict:
        """Return the explanation of spec ``index`` undecided on ``c`` (segment ``seg`` of the period from ``x``;
        ``wide`` the states the cell does not fix, ``scores`` their split scores)."""
        spec = self.problem.specs[index]
        # what cannot be measured is left out of the explanation: it never changes the cell's result
        try:
            shares = reasons.breakdown(spec, c, seg, self.integrated, wide)
        except (FmireachError, ArithmeticError, ValueError):
            shares = None
        try:
            relaxation = reasons.relaxation_share(self.network, self._network_input(x)[0]) if self.controls else None
        except (FmireachError, ArithmeticError, ValueError):
            relaxation = None
        return reasons.explain(spec, index, c, shares, relaxation, self.problem.analysis, _grid_cells(self.problem),
                               scores)

    def _split_scores(self, x: TMVector, width: np.ndarray) -> tuple[float, ...]:
        """Return, per state of the cell, how much bisecting the cell along it would narrow the controls.

        The score of a side is the mean relative narrowing of the control
        hulls computed from ``x`` (the states that started the cell's last
        period) restricted to the two halves of its domain variable: a
        look-ahead at the network, whose input scaling the states' own Taylor
        models do not show (a position in metres outweighs a speed in m/s
        there). Without a controller, or when no half narrows the controls,
        the Taylor models' sensitivity (``_sensitivity``).
        """
        fallback = _sensitivity(x, width)
        wide = np.flatnonzero(width > 0)
        x = x.project()
        if not self.controls or x.nvars != len(wide) or x.order < 1:
            return fallback
        try:
            full = self._control_widths(x)
            out = np.zeros(width.size)
            for v, i in enumerate(wide):
                narrowed = []
                for half in ((-1.0, 0.0), (0.0, 1.0)):
                    lo, hi = -np.ones(x.nvars), np.ones(x.nvars)
                    lo[v], hi[v] = half
                    c, rl, rh = tm.restrict(x.basis, x.coeffs, x.lo, x.hi, lo, hi)
                    narrowed.append(self._control_widths(TMVector(c, rl, rh, x.nvars, x.order)))
                with np.errstate(divide="ignore", invalid="ignore"):
                    gain = np.where(full > 0, 1.0 - 0.5 * (narrowed[0] + narrowed[1]) / full, 0.0)
                out[i] = float(np.mean(gain))
        except (DomainError, ValidationError, ZeroDivisionError):
            return fallback
        if not (np.all(np.isfinite(out)) and np.max(out) > 0):
            return fallback
        return tuple(float(v) for v in out)

    def _control_widths(self, x: TMVector) -> np.ndarray:
        """Return the widths of the controls' hulls over the states ``x`` (as ``_merge`` records them)."""
        hulls: list = []
        self._merge(x, 0, hulls)
        _, lo, hi = hulls[-1]
        return np.subtract(hi, lo)

    def _merge(self, x: TMVector, k: int, controls: list) -> TMVector:
        """Return the Taylor models of states, controls and free inputs for period ``k`` (enclosure)."""
        return self._stack(x, self.control(x) if self.controls else None, k, controls)

    def _stack(self, x: TMVector, u: TMVector | None, k: int, controls: list) -> TMVector:
        """Return the Taylor models of the states ``x``, the controls ``u`` (recorded in ``controls`` as period
        ``k``'s hull) and the free inputs, one vector (exact)."""
        rows_c, rows_lo, rows_hi = [x.coeffs], [x.lo], [x.hi]
        if u is not None:
            tm.check_finite(u.coeffs, u.lo, u.hi, "controls")
            rows_c.append(u.coeffs)
            rows_lo.append(u.lo)
            rows_hi.append(u.hi)
            clo, chi = u.bounds()
            controls.append((k, clo.tolist(), chi.tolist()))
        if self.free:
            rows_c.append(np.zeros((len(self.free), x.coeffs.shape[1])))
            rows_lo.append(self.free_lo)
            rows_hi.append(self.free_hi)
        return TMVector(np.vstack(rows_c), np.concatenate(rows_lo), np.concatenate(rows_hi), x.nvars, x.order,
                        x.extra)


@dataclass(frozen=True)
class _Branch:
    """One branch of a cell under a mode controller: the states' Taylor models at a period's start, the mode the
    controller is in, the mode sequences that lead there, whether every trajectory of the cell follows it
    (``sure``: no sibling so far) and the last period's Lagrange factors."""

    x: TMVector
    mode: int
    histories: tuple[tuple[int, ...], ...]
    sure: bool
    lagrange: object


def _as_tm(v, q: int, order: int) -> TaylorModel:
    """Return ``v`` (TaylorModel, Interval or float) as a Taylor model in q variables: exact."""
    if isinstance(v, TaylorModel):
        return v
    if isinstance(v, Interval):
        return TaylorModel(np.zeros(_ncoef(q, order)), (float(v.lo), float(v.hi)), q, order)
    return TaylorModel.constant(float(v), q, order)


def _ncoef(q: int, order: int) -> int:
    return math.comb(q + order, order)


def _region(problem: Problem) -> dict[str, tuple[float, float]]:
    """Return the cross-check region: the initial box, the free inputs' intervals and the horizon's times."""
    region = {s: problem.initial[s] for s in problem.states}
    region.update({u: v for u, v in problem.inputs.items()})
    region["time"] = (0.0, problem.horizon)
    return region


def _check_parameter_conditions(problem: Problem, ode) -> None:
    """Raise FMUError when a side condition over parameters (and time) fails on the analysis.

    A condition over parameters alone is checked for their values; one that
    reads time too (a branch decided at the start, ``time < tstep``) must hold
    over the whole horizon [0, T], evaluated over that interval with outward
    rounding: else the model leaves that branch at a time event inside the
    analysis. Conditions over states are guarded where they arise (the
    integrator's enclosures of divisions, roots and logarithms).
    """
    horizon = Interval(0.0, problem.horizon)
    for (op, g), text, origin in zip(ode.constraints, ode.side_conditions,
                                     ode.origins or [""] * len(ode.side_conditions)):
        names = g.variables()
        if names - set(ode.parameters) - {"time"}:
            continue
        v = g.substitute({k: ode.parameters[k] for k in names if k != "time"})
        timed = "time" in names
        value = compile([v], ["time"]).evaluate([horizon if timed else 0.0], RIGOROUS)[0]
        lo, hi = (value, value) if isinstance(value, float) else (float(value.lo), float(value.hi))
        ok = {"!=": lo > 0 or hi < 0, ">=": lo >= 0, ">": lo > 0, "==": lo == hi == 0}[op]
        if ok:
            continue
        if timed:
            raise FMUError(f"{problem.fmu}: the model's equations hold while {text} ({origin}), not over the "
                           f"whole horizon [0, {problem.horizon:g}] s: the model switches at a time event there "
                           "(a hybrid model); analyse up to that time")
        raise FMUError(f"{problem.fmu}: side condition {text} ({origin}) fails for the parameters; "
                       "the equations are not valid for them")


def _grid_cells(problem: Problem) -> int:
    """Return the number of cells of the problem's manual split (``[analysis].split``)."""
    return math.prod(problem.analysis.split.values()) if problem.analysis.split else 1


def _landings(specs: Sequence[Spec], t0: float, t1: float) -> list[float]:
    """Return the spec window ends inside the period, so that segments start and stop on them."""
    return sorted({t for s in specs for t in s.window if t0 < t < t1})


def _decided(specs: Sequence[Spec], checks: list[list[SegmentCheck]], t: float) -> bool:
    """Return True when later periods cannot make the cell hold, or change its verdict.

    That is when every window is over at ``t``, or when an ``always``,
    ``never`` or ``at`` spec already has a segment that is undecided or
    violated: no later segment can prove it, so the cell will not hold (and
    refinement does better with the time).
    """
    if not specs:
        return False
    if all(spec.window[1] <= t for spec in specs):
        return True
    return any(spec.kind != "eventually" and any(c.status in (UNKNOWN, VIOLATED) for c in found)
               for spec, found in zip(specs, checks))


def _result(index: int, spec: Spec, found: list[SegmentCheck]) -> SpecResult:
    """Return the result of spec ``index`` on the cell; a cell stopped early names its first undecided segment,
    not the gap."""
    r = spec.check_flowpipe(found, index)
    if r.status == UNKNOWN and spec.kind != "eventually":
        first = spec.undecided(found)
        if first is not None:
            return SpecResult(UNKNOWN, max(first.t[0], spec.window[0]), spec.undecided_reason(first, index))
    return r


def _combine(results: Sequence[SpecResult]) -> tuple[str, float | None, str, int | None]:
    """Return the conjunction of spec results: violated if any is, holds if all do, else unknown; with the
    time, the reason and the index of the spec that decided it (the earliest; None when all hold)."""
    for status in (VIOLATED, UNKNOWN):
        hit = [i for i, r in enumerate(results) if r.status == status]
        if hit:
            first = min(hit, key=lambda i: (math.inf if results[i].time is None else results[i].time, i))
            return status, results[first].time, results[first].reason, first
    return HOLDS, None, "every specification proved", None


def _sensitivity(x: TMVector, width: np.ndarray) -> tuple[float, ...]:
    """Return, per state of the cell, the summed magnitude of its domain variable's linear coefficients."""
    wide = np.flatnonzero(width > 0)
    out = np.zeros(width.size)
    if x.nvars == len(wide) and x.order >= 1 and np.all(np.isfinite(x.coeffs)):
        out[wide] = np.sum(np.abs(x.coeffs[:, 1:1 + x.nvars]), axis=0)
    return tuple(float(v) for v in out)

