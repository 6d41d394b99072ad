"""The whole analysis of a problem (``fmireach.reach``): falsification, cells, refinement, verdict.

Order of work: closed-loop simulations of the corners of X0 and a few random
points first (cheap; a replayed violation settles the verdict), then Algorithm 1
on every cell, then, only if some cell stays unknown or is refuted by its
flowpipe, all ``[analysis].samples`` random points and the falsifier's
optimisation for a witness. "holds" needs every cell
proved; "violated" needs a witness replayed on the FMU binary with onnxruntime;
anything else is "unknown" with the first time and reason a cell gave.

Last, every falsification simulation is checked against the tube
(``fmireach.reach.containment``): a sample outside it is a soundness bug of the
analysis, never a verdict, and raises ``SoundnessAlarm`` (the CLI's exit 4), so
a Python caller gets the same guarantee as the command line.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from fmireach.reach import executor as ex
from fmireach.reach.cells import Cell, grid, refine
from fmireach.reach.engine import CellResult
from fmireach.reach.problem import KEYS, Problem, load_problem  # noqa: F401 (the loader, beside reach)
from fmireach.reach.spec import HOLDS, UNKNOWN, VIOLATED
from fmireach.sets.tube import Tube


#: Random points simulated (after the corners) before the proof; the rest only if the proof fails.
QUICK_SAMPLES = 16


@dataclass(frozen=True)
class ReachOptions:
    """Settings of ``reach`` beyond the problem file's ``[analysis]``.

    - ``jobs`` (None: the number of cores, and a batch of one cell in this process; 1: in this process):
      local worker processes;
    - ``scheduler`` (None): address ``tcp://HOST:PORT`` of a Dask scheduler, instead of local processes;
    - ``max_cells`` (None: the problem's ``max_cells``, at least its manual grid): refinement budget;
    - ``falsify`` (True): simulate before and after the proof; False proves only (never "violated");
    - ``budget`` (400): simulations the falsifier's optimisation may spend when the proof fails;
    - ``cell_timeout`` (None: no limit): seconds of wall time a cell may run before it is stopped, unknown;
    - ``timeout`` (None: no limit): seconds of wall time for the whole run; the cells not finished
      then are unknown, and the falsification after the proof is skipped (its optimisation stops
      at the limit when it started before).
    """

    jobs: int | None = None
    scheduler: str | None = None
    max_cells: int | None = None
    falsify: bool = True
    budget: int = 400
    cell_timeout: float | None = None
    timeout: float | None = None


@dataclass
class Solution:
    """Result of ``reach``: verdict, reason and time, the cells with their flowpipes, the witness, timings."""

    problem: Problem
    verdict: str
    reason: str
    time: float | None
    states: tuple[str, ...]
    controls: tuple[str, ...]
    cells: list[tuple[Cell, CellResult]] = field(default_factory=list)
    witness: object | None = None
    #: The falsifier's closed-loop FMU simulations (``fmireach.fmu.simulate.Trajectories``), None without falsification.
    simulations: object | None = None
    elapsed_s: float = 0.0
    falsification_s: float = 0.0
    settings: dict = field(default_factory=dict)
    #: Why the analysis stopped before its end: "interrupted" (Ctrl-C) or the run timeout's reason; None if it did not.
    halted: str | None = None
    #: Simulated samples found inside the tube by the containment check (0 when nothing was simulated or analysed).
    contained_samples: int = 0
    #: Why an unknown verdict is undecided and what to try (``fmireach.reach.reasons.for_run``), else None.
    explanation: dict | None = None
    _tube: tuple | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def interrupted(self) -> bool:
        """Return True when Ctrl-C stopped the analysis."""
        return self.halted == ex.INTERRUPTED

    @property
    def tube(self) -> Tube:
        """Return every segment of every cell as arrays (``fmireach.sets.Tube``), made once for the cells."""
        made = self._tube
        if made is None or made[0] is not self.cells or made[1] != len(self.cells):
            made = self._tube = (self.cells, len(self.cells),
                                 Tube.from_cells((r.segments for _, r in self.cells), len(self.states)))
        return made[2]

    @property
    def segments(self) -> list[dict]:
        """Return every segment of every cell: ``{"cell", "t", "lo", "hi"}`` (interval hulls, order ``states``)."""
        return self.tube.to_json()

    @property
    def cell_boxes(self) -> list[dict]:
        """Return every cell's box with its outcome: ``{"cell", "lo", "hi", "status", "reason", "elapsed_s"}``."""
        return [{"cell": i, "lo": list(c.lo), "hi": list(c.hi), "status": r.status, "reason": r.reason,
                 "elapsed_s": r.elapsed_s} for i, (c, r) in enumerate(self.cells)]

    @property
    def mode_sequences(self) -> list[dict]:
        """Return, with a mode controller, every cell's allowed mode sequences: ``{"cell", "branches", "modes"}``
        (the branches followed in all periods, and the sequences of mode names, one per period run)."""
        return [{"cell": i, "branches": r.branches, "modes": r.modes} for i, (_, r) in enumerate(self.cells)]

    @property
    def control_sets(self) -> list[dict]:
        """Return the interval hulls of the controls of every period of every cell: ``{"cell", "k", "lo", "hi"}``."""
        return [{"cell": i, "k": k, "lo": lo, "hi": hi}
                for i, (_, r) in enumerate(self.cells) for k, lo, hi in r.controls]


def reach(problem: Problem, options: ReachOptions = ReachOptions(),
          progress: Callable[[int, int, int], None] | None = None) -> Solution:
    """Return the Solution of ``problem``: three-valued verdict, every cell's flowpipe, a witness when violated.

    Ctrl-C or the run timeout stops the analysis without losing what is done:
    the solution then holds the finished cells, the others unknown with the
    reason, and ``halted`` says why. A falsification simulation outside the
    tube raises ``SoundnessAlarm`` (module docstring).
    """
    start = time.perf_counter()
    limits = ex.Limits(options.cell_timeout, options.timeout)
    plant = ex.plant(problem)  # loads and cross-checks here, so bad input fails before any work
    a = problem.analysis
    max_cells = options.max_cells if options.max_cells is not None else a.max_cells
    grid_cells = int(np.prod([a.split.get(s, 1) for s in problem.states]))
    settings = {"taylor_order": a.taylor_order, "space_order": a.space_order, "abs_tol": a.abs_tol,
                "max_step": plant.options.max_step, "min_step": plant.options.min_step,
                "split": dict(a.split), "max_cells": max(max_cells, grid_cells),
                "network_pieces": a.network_pieces, "network_tighten": a.network_tighten,
                "network_max_generators": a.network_max_generators, "samples": a.samples,
                "seed": a.seed, "jobs": options.jobs, "scheduler": options.scheduler,
                "falsify": options.falsify, "cell_timeout": options.cell_timeout, "timeout": options.timeout}
    # keys that reports show only where a problem sets them, so that the others' settings stay as they were
    extra = [(k, getattr(a, k)) for k in ("max_steps", "network_monomials") if getattr(a, k) != KEYS[k].default]
    if extra:
        items = list(settings.items())
        at = list(settings).index("samples")
        settings = dict(items[:at] + extra + items[at:])
    if problem.controller is not None and problem.controller.modes is not None:
        items = list(settings.items())
        at = list(settings).index("jobs")  # after the file's settings, before the command line's
        settings = dict(items[:at] + [("max_branches", a.max_branches), ("join_branches", a.join_branches)]
                        + items[at:])
    solution = Solution(problem, UNKNOWN, "", None, problem.states, plant.controls, settings=settings)
    try:
        _analyse(solution, options, limits, max(max_cells, grid_cells), progress)
    except KeyboardInterrupt:
        solution.halted = ex.INTERRUPTED
    if solution.halted and not solution.cells and solution.witness is None:  # stopped before any cell ran
        solution.cells = [(c, ex.stopped((problem, c.lo, c.hi), solution.halted)) for c in grid(problem)]
    _conclude(solution)
    solution.elapsed_s = time.perf_counter() - start
    if solution.simulations is not None and solution.cells:
        from fmireach.reach.containment import check_containment

        solution.contained_samples = check_containment({"segments": solution.tube,
                                                        "cell_boxes": solution.cell_boxes},
                                                       solution.simulations, solution.states)
        if problem.controller is not None and problem.controller.modes is not None:
            from fmireach.reach.containment import check_modes

            check_modes(solution.cell_boxes, solution.mode_sequences, solution.simulations, solution.states,
                        problem.controller.modes.values)
    return solution


def _analyse(solution: Solution, options: ReachOptions, limits: ex.Limits, budget: int,
             progress: Callable[[int, int, int], None] | None) -> None:
    """Return nothing; falsify, run the cells, falsify again when needed, filling in ``solution``."""
    problem, a = solution.problem, solution.problem.analysis
    falsifiable = options.falsify and bool(problem.specs)
    search = _Search(solution)
    try:
        if falsifiable and a.samples > 0:
            search(min(a.samples, QUICK_SAMPLES), a.seed, 0)
            if solution.witness is not None:
                return
        jobs = options.jobs if options.jobs is not None else (os.cpu_count() or 1)
        # no worker processes when there can only be one cell, nor, unless asked, for a batch of one
        # (the plant is already loaded here)
        runner = ex.executor(min(jobs, budget) if jobs >= 1 else jobs, options.scheduler, limits,
                             asked=options.jobs is not None)
        try:
            solution.cells = refine(problem, lambda cells: runner.map([(problem, c.lo, c.hi) for c in cells]),
                                    budget, progress, halted=lambda: runner.halted is not None)
        finally:
            runner.close()
        solution.halted = runner.halted
        if solution.halted is None and falsifiable and not all(r.status == HOLDS for _, r in solution.cells):
            search(a.samples, a.seed, options.budget, limits.deadline)
    finally:
        search.close()


def _conclude(solution: Solution) -> None:
    """Return nothing; set the verdict, its time and reason from the witness and the cells."""
    w = solution.witness
    if w is not None:
        solution.verdict, solution.time = VIOLATED, w.time
        solution.reason = f"a simulation replayed on the FMU violates {w.spec} at t = {w.time:g}"
        return
    results = [r for _, r in solution.cells]
    if all(r.status == HOLDS for r in results):
        solution.verdict, solution.reason = HOLDS, _holds_reason(solution.problem, len(results))
        return
    open_ = [(i, r) for i, r in enumerate(results) if r.status != HOLDS]
    i, first = min(open_, key=lambda ir: (np.inf if ir[1].time is None else ir[1].time, ir[0]))
    refuted = " (its flowpipe shows a violation that no simulation replayed)" if first.status == VIOLATED else ""
    when = "" if first.time is None else f" at t = {first.time:g}"
    halted = f"{solution.halted}; " if solution.halted else ""
    solution.verdict, solution.time = UNKNOWN, first.time
    cells = f"{len(results)} cell{'s' if len(results) != 1 else ''}"
    solution.reason = (f"{halted}{len(open_)} of {cells} not proved; cell {i}{refuted}{when}: "
                       f"{first.reason}")
    if first.status == UNKNOWN and not solution.halted:
        from fmireach.reach.reasons import for_run

        split = solution.problem.analysis.split
        solution.explanation = for_run(solution.cells, i, int(np.prod(list(split.values()) or [1])), solution.states)


class _Search:
    """The falsification searches of one run, sharing one ``Simulator`` (FMU instance, network evaluator).

    The simulator is opened by the first search and closed by ``close``; each
    witness is still replayed from scratch (``fmireach.reach.falsify.replay``).
    """

    def __init__(self, solution: Solution):
        self.solution = solution
        self.simulator = None

    def __call__(self, samples: int, seed: int, budget: int, deadline: float | None = None) -> None:
        """Return nothing; set the solution's witness (a replayed violation, or None) and keep the simulations."""
        from fmireach.reach.falsify import FalsificationOptions, falsify, open_simulator

        s, t = self.solution, time.perf_counter()
        options = FalsificationOptions(samples=samples, seed=seed, budget=budget, deadline=deadline)
        try:
            if self.simulator is None:
                self.simulator = open_simulator(s.problem, options.points_per_period, search=True)
            found = falsify(s.problem, options, self.simulator)
        finally:
            s.falsification_s += time.perf_counter() - t
        s.witness = found.witness
        # the later, larger run repeats the corners and the quick samples: it replaces the first
        s.simulations = found.trajectories

    def close(self) -> None:
        """Return nothing; free the simulator, if one was opened."""
        if self.simulator is not None:
            self.simulator.close()
            self.simulator = None


def _holds_reason(problem: Problem, cells: int) -> str:
    what = "; ".join(s.describe() for s in problem.specs) or "the flowpipe covers the horizon"
    return f"proved on every segment of {cells} cell{'s' if cells != 1 else ''}: {what}"
