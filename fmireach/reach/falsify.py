"""Falsification: closed-loop simulations of the FMU binary searching for a violation of the specs.

Corners of the initial set (with the free inputs at corners of their
intervals, held for the run), then, if no corner violates, seeded random
points (free inputs drawn per period) are simulated; every trajectory gets
the robustness of the specs (``Spec.check_trajectory``, minimum over specs). If none violates, scipy's
differential evolution minimises that robustness over the initial box (free
inputs as constants of the run), seeded with the best samples, within an
evaluation budget; the search stops at the first violation. Corners and
random points stop as soon as a sample violates an "always", "never" or "at"
spec inside its window (no later period can undo that), so a run that finds a
violation covers only the periods up to it. A violation counts
only once it has been replayed from scratch, a fresh FMU instance and a fresh
onnxruntime session, with the same initial state and inputs: the replayed
trajectory is the witness. The search itself evaluates the network with the
loader's ``Network`` where it has one (onnxruntime's values up to rounding),
so a run that finds nothing never starts onnxruntime.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import itertools
import time
from dataclasses import dataclass

import numpy as np

from fmireach.fmu.simulate import ClosedLoop, Simulator, Trajectories
from fmireach.reach.problem import Problem

#: Objective value of trajectories that could not be integrated to the end.
_PENALTY = 1e300


@dataclass(frozen=True)
class FalsificationOptions:
    """Settings of ``falsify``.

    - ``samples`` (100): random initial points after the corners;
    - ``seed`` (0): seed of every random choice;
    - ``budget`` (400): simulations the optimisation may spend after sampling (0: none);
    - ``points_per_period`` (20): sample times per control period (period ends included);
    - ``max_corners`` (256): above this many corners a seeded random subset of them is used;
    - ``deadline`` (None): a ``time.monotonic()`` at which the optimisation stops (a run's ``--timeout``).
    """

    samples: int = 100
    seed: int = 0
    budget: int = 400
    points_per_period: int = 20
    max_corners: int = 256
    deadline: float | None = None


@dataclass(frozen=True)
class Witness:
    """A replayed violation: initial state, sample times and states; controls and free inputs per period; robustness."""

    initial: dict[str, float]
    times: list[float]
    states: dict[str, list[float]]
    controls: dict[str, list[float]]
    inputs: dict[str, list[float]]
    robustness: float
    time: float
    spec: str
    #: The mode chosen per period by a mode controller (its names), None without one.
    modes: list[str] | None = None

    def to_json(self) -> dict:
        """Return the witness as the report's ``witness`` object (docs/reference.md#json-report)."""
        out = {"initial": self.initial, "times": self.times, "states": self.states,
               "controls": self.controls, "inputs": self.inputs, "robustness": self.robustness, "time": self.time, "spec": self.spec}
        if self.modes is not None:
            out["modes"] = self.modes
        return out


@dataclass(frozen=True)
class Falsification:
    """Return value of ``falsify``: the sampled trajectories, their checks, the witness (None if none found)."""

    trajectories: Trajectories
    satisfied: np.ndarray
    robustness: np.ndarray
    evaluations: int
    witness: Witness | None


def closed_loop(problem: Problem) -> ClosedLoop:
    """Return the closed loop a problem describes (an open loop over its horizon without controller)."""
    c = problem.controller
    if c is None:
        return ClosedLoop(problem.fmu, problem.horizon, 1, parameters=problem.parameters)
    if c.modes is not None:
        return ClosedLoop(problem.fmu, c.period, problem.steps, c.onnx, c.inputs, dict(c.outputs),
                          problem.parameters, c.modes)
    return ClosedLoop(problem.fmu, c.period, problem.steps, c.onnx, c.inputs, dict(c.outputs), problem.parameters)


def open_simulator(problem: Problem, points_per_period: int = 20, search: bool = False) -> Simulator:
    """Return a new ``Simulator`` of the problem's closed loop (with the model description the loader kept).

    With ``search`` the network the loader read evaluates the controller (``Network.evaluate``, in the
    network's own precision: onnxruntime's values up to its rounding) instead of an onnxruntime session, which
    a search does not need: every violation it finds is replayed in onnxruntime (``replay``) before it counts.
    """
    loop = closed_loop(problem)
    if search and problem.network is not None and loop.onnx is not None and loop.modes is None:
        loop = dataclasses.replace(loop, network=problem.network)
    return Simulator(loop, points_per_period, problem.model_info)


def initial_points(problem: Problem, samples: int, seed: int, steps: int,
                   max_corners: int = 256) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Return initial states (m, n) and free inputs {name: (m, steps)}: corners first, then random points.

    Corners range over the initial box and the free inputs' intervals together
    (inputs held at their corner for the run); random points draw the free
    inputs anew for every period.
    """
    rng = np.random.default_rng(seed)
    names = list(problem.initial)
    lo = np.array([problem.initial[n][0] for n in names] + [problem.inputs[u][0] for u in problem.inputs])
    hi = np.array([problem.initial[n][1] for n in names] + [problem.inputs[u][1] for u in problem.inputs])
    free = np.flatnonzero(hi > lo)
    count = 2 ** len(free)
    if count <= max_corners:
        bits = np.array(list(itertools.product((0, 1), repeat=len(free))), dtype=bool).reshape(count, len(free))
    else:
        bits = rng.integers(0, 2, size=(max_corners, len(free))).astype(bool)
    corners = np.tile(lo, (len(bits), 1))
    corners[:, free] = np.where(bits, hi[free], lo[free])
    n = len(names)
    x0 = np.vstack([corners[:, :n], lo[:n] + (hi[:n] - lo[:n]) * rng.random((samples, n))])
    inputs = {}
    for i, u in enumerate(problem.inputs):
        a, b = problem.inputs[u]
        held = np.repeat(corners[:, n + i:n + i + 1], steps, axis=1)
        inputs[u] = np.vstack([held, a + (b - a) * rng.random((samples, steps))])
    return x0, inputs


def check(problem: Problem, trajectories: Trajectories) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Return per trajectory: satisfied (all specs), robustness (min over specs), first failure time, failing spec.

    A trajectory that stopped early (integration failed) is neither satisfied
    nor violated: satisfied True, robustness NaN, and it never becomes a witness.
    Trajectories that end before the horizon (a run stopped at a violation) are
    checked on what they cover: "always" and "never" windows up to their end,
    windows they do not reach and uncovered "eventually"/"at" windows not at all.
    """
    m = trajectories.count
    ok = np.ones(m, dtype=bool)
    rho = np.full(m, np.inf)
    when = np.full(m, np.nan)
    which = [""] * m
    if not problem.specs or m == 0:
        return ok, rho, when, which
    times, values = trajectories.times(), trajectories.values()
    end = times[-1]
    for spec in problem.specs:
        if spec.window[1] > end:
            if spec.kind not in ("always", "never") or spec.window[0] > end:
                continue
            spec = dataclasses.replace(spec, window=(spec.window[0], end))
        r = spec.check_trajectory(times, values)
        for j in np.flatnonzero(~r.satisfied & ok):
            # an 'eventually' never met is refuted at the window's end
            when[j] = r.time[j] if np.isfinite(r.time[j]) else spec.window[1]
            which[j] = spec.describe()
        ok &= r.satisfied
        rho = np.minimum(rho, r.robustness)
    failed = np.array([e is not None for e in trajectories.errors], dtype=bool)
    ok[failed], rho[failed] = True, np.nan
    return ok, rho, when, which


def _violated_in_last_period(problem: Problem, trajectories: Trajectories) -> bool:
    """Return whether a sample of the last period inside an "always", "never" or "at" spec's window violates it.

    ``check`` sees that sample too (an "at" time only if a sample falls on it
    exactly), so the violation stands whatever later periods do.
    """
    t, x = trajectories.t[-1], trajectories.x[:, -1]
    live = np.array([e is None for e in trajectories.errors], dtype=bool)
    for spec in problem.specs:
        inside = (t >= spec.window[0]) & (t <= spec.window[1])
        if spec.kind == "eventually" or not inside.any():
            continue
        ok, _ = spec.evaluate_samples([x[live][:, inside, trajectories.states.index(v)] for v in spec.variables],
                                      (int(live.sum()), int(inside.sum())))
        if np.any(ok if spec.kind == "never" else ~ok):
            return True
    return False


def falsify(problem: Problem, options: FalsificationOptions = FalsificationOptions(),
            simulator: Simulator | None = None) -> Falsification:
    """Return the trajectories simulated and, if a violation was found and replayed, its witness.

    Corners run first and the random points only when no corner violates, so
    a violation at a corner (the usual case) costs the corners alone.
    ``simulator`` (a ``Simulator`` of ``closed_loop(problem)`` at
    ``options.points_per_period``, left open) runs the search, so that several
    searches of one run share one FMU instance and one network evaluator; by
    default one is opened and closed here (``open_simulator(..., search=True)``).
    The replay is always a fresh one, in onnxruntime.
    """
    loop = closed_loop(problem)
    if simulator is not None and (simulator.loop != loop or simulator.points != options.points_per_period):
        raise ValueError("falsify: the simulator given runs another loop or sample grid")
    with (open_simulator(problem, options.points_per_period, search=True) if simulator is None
          else contextlib.nullcontext(simulator)) as simulator:
        x0, inputs = initial_points(problem, options.samples, options.seed, loop.steps, options.max_corners)
        corners = len(x0) - options.samples
        stop = functools.partial(_violated_in_last_period, problem)
        trajectories = simulator.run(x0[:corners], {u: v[:corners] for u, v in inputs.items()}, stop)
        ok, rho, _, _ = check(problem, trajectories)
        if ok.all() and options.samples:
            samples = simulator.run(x0[corners:], {u: v[corners:] for u, v in inputs.items()}, stop)
            trajectories = trajectories.first(samples.t.shape[0]).join(samples)
            ok, rho, _, _ = check(problem, trajectories)
        evaluations = trajectories.count
        x0, inputs = x0[:evaluations], {u: v[:evaluations] for u, v in inputs.items()}
        candidate = _first_violation(ok, rho)
        start = held = None
        if candidate is not None:
            start, held = x0[candidate], {u: v[candidate] for u, v in inputs.items()}
        elif options.budget > 0 and problem.specs:
            found, spent = _optimise(problem, simulator, x0, inputs, rho, options)
            evaluations += spent
            if found is not None:
                start, held = found
    witness = None if start is None else replay(problem, start, held, options.points_per_period)
    return Falsification(trajectories, ok, rho, evaluations, witness)


def _first_violation(ok: np.ndarray, rho: np.ndarray) -> int | None:
    bad = np.flatnonzero(~ok)
    return None if bad.size == 0 else int(bad[np.argmin(rho[bad])])


def _optimise(problem: Problem, simulator: Simulator, x0: np.ndarray, inputs: dict, rho: np.ndarray,
              options: FalsificationOptions):
    """Return ((x0 row, inputs), simulations spent) for a violating point found by differential evolution, else (None, spent)."""
    from scipy.optimize import differential_evolution

    lo = np.array([problem.initial[n][0] for n in problem.initial] + [problem.inputs[u][0] for u in problem.inputs])
    hi = np.array([problem.initial[n][1] for n in problem.initial] + [problem.inputs[u][1] for u in problem.inputs])
    free = np.flatnonzero(hi > lo)
    if free.size == 0:
        return None, 0
    n, steps = len(problem.initial), simulator.loop.steps
    population = max(5, min(4 * free.size, 40))
    generations = max(1, options.budget // population - 1)
    finite = np.where(np.isfinite(rho), rho, np.inf)
    best = np.argsort(finite)[:population // 2]
    points = np.column_stack([x0] + [inputs[u][:, 0] for u in problem.inputs])
    rng = np.random.default_rng(options.seed + 1)
    init = np.vstack([points[best][:, free], lo[free] + (hi[free] - lo[free]) * rng.random((population - len(best), free.size))])
    state = {"spent": 0, "found": None}

    def full(z: np.ndarray) -> np.ndarray:
        p = np.tile(lo, (z.shape[1], 1))
        p[:, free] = z.T
        return p

    def objective(z: np.ndarray) -> np.ndarray:
        p = full(z)
        held = {u: np.repeat(p[:, n + i:n + i + 1], steps, axis=1) for i, u in enumerate(problem.inputs)}
        traj = simulator.run(p[:, :n], held)
        state["spent"] += traj.count
        ok, r, _, _ = check(problem, traj)
        bad = _first_violation(ok, r)
        if bad is not None and state["found"] is None:
            state["found"] = (p[bad, :n], {u: v[bad] for u, v in held.items()})
        # stopped trajectories are not searched further
        return np.nan_to_num(r, nan=_PENALTY, posinf=_PENALTY, neginf=-_PENALTY)

    def stop(intermediate_result) -> bool:
        return state["found"] is not None or (options.deadline is not None and time.monotonic() >= options.deadline)

    differential_evolution(objective, list(zip(lo[free], hi[free])), init=init, maxiter=generations,
                           popsize=population, vectorized=True, updating="deferred", polish=False,
                           seed=options.seed, callback=stop, tol=0.0)
    return state["found"], state["spent"]


def replay(problem: Problem, x0: np.ndarray, inputs: dict[str, np.ndarray],
           points_per_period: int = 20) -> Witness | None:
    """Return the witness of re-running one trajectory from scratch, or None if the replay does not violate."""
    with open_simulator(problem, points_per_period) as fresh:
        trajectories = fresh.run(np.asarray(x0)[None, :], {u: np.asarray(v)[None] for u, v in inputs.items()})
    ok, rho, when, which = check(problem, trajectories)
    if ok[0]:
        return None
    times = trajectories.times()
    samples = trajectories.samples()[0]
    nd = len(problem.controller.outputs) if problem.controller is not None else 0
    return Witness(
        initial={s: float(v) for s, v in zip(trajectories.states, x0)},
        times=times.tolist(),
        states={s: samples[:, i].tolist() for i, s in enumerate(trajectories.states)},
        controls={u: trajectories.u[0, :, i].tolist() for i, u in enumerate(trajectories.inputs[:nd])},
        inputs={u: trajectories.u[0, :, nd + i].tolist() for i, u in enumerate(trajectories.inputs[nd:])},
        robustness=float(rho[0]), time=float(when[0]), spec=which[0],
        modes=None if trajectories.modes is None else [problem.controller.modes.values[i]
                                                       for i in trajectories.modes[0] if i >= 0])

