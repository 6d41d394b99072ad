"""Cells of the initial set: the manual grid of ``[analysis].split`` and automatic refinement of unknown cells.

A cell is a box over the problem's states (``lo``, ``hi`` in ``Problem.states``
order) with an id: the path of choices that made it (grid index, then one bit
per bisection), so cells sort the same way whichever executor ran them.
Refinement follows the paper's practice of splitting the initial set (the
unicycle's X0 into 24 boxes): an unknown cell is bisected along the state with
the best score the cell's analysis gave (``CellResult.sensitivity``: how much
halving that side narrows the controls of the cell's last period, else the
weight of its domain variable in the last Taylor models), falling back to the
widest side relative to the initial box.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from fmireach.reach.engine import CellResult
from fmireach.reach.problem import Problem
from fmireach.reach.spec import HOLDS, UNKNOWN


@dataclass(frozen=True)
class Cell:
    """A box of the initial set: ``lo``, ``hi`` over ``Problem.states``; ``id`` orders cells deterministically."""

    id: tuple[int, ...]
    lo: tuple[float, ...]
    hi: tuple[float, ...]


def grid(problem: Problem) -> list[Cell]:
    """Return the cells of the manual split (``[analysis].split``, pieces per state): their union is the initial box."""
    states = problem.states
    pieces = [problem.analysis.split.get(s, 1) for s in states]
    edges = []
    for s, n in zip(states, pieces):
        a, b = problem.initial[s]
        e = [a + (b - a) * i / n for i in range(n + 1)]
        e[0], e[-1] = a, b
        edges.append(e)
    cells = []
    for index in itertools.product(*(range(n) for n in pieces)):
        lo = tuple(float(edges[d][i]) for d, i in enumerate(index))
        hi = tuple(float(edges[d][i + 1]) for d, i in enumerate(index))
        cells.append(Cell((len(cells),), lo, hi))
    return cells


def bisect(cell: Cell, dim: int) -> tuple[Cell, Cell]:
    """Return the two halves of ``cell`` along ``dim``: their union is the cell (the midpoint is in both)."""
    mid = 0.5 * cell.lo[dim] + 0.5 * cell.hi[dim]
    hi1 = list(cell.hi)
    lo2 = list(cell.lo)
    hi1[dim] = mid
    lo2[dim] = mid
    return Cell(cell.id + (0,), cell.lo, tuple(hi1)), Cell(cell.id + (1,), tuple(lo2), cell.hi)


def split_dimension(cell: Cell, result: CellResult, initial_width: Sequence[float]) -> int | None:
    """Return the state along which to bisect an unknown cell, or None when it is a point."""
    width = np.array(cell.hi) - np.array(cell.lo)
    if not np.any(width > 0):
        return None
    sens = np.array(result.sensitivity) if len(result.sensitivity) == width.size else np.zeros(width.size)
    score = np.where(width > 0, sens, -1.0)
    if np.max(score) > 0 and np.all(np.isfinite(score)):
        return int(np.argmax(score))
    scale = np.where(np.array(initial_width) > 0, np.array(initial_width), 1.0)
    return int(np.argmax(np.where(width > 0, width / scale, -1.0)))


def refine(problem: Problem, run: Callable[[list[Cell]], list[CellResult]], max_cells: int,
           progress: Callable[[int, int, int], None] | None = None,
           halted: Callable[[], bool] = lambda: False) -> list[tuple[Cell, CellResult]]:
    """Return the final cells with their results: the grid, unknown cells bisected while the budget allows.

    ``run`` analyses a batch of cells (in any executor) and returns their
    results in order; ``progress(done, queued, verified)`` hears after each batch. Each round bisects every unknown cell that still fits
    in ``max_cells`` (each bisection adds one cell); the cells' union is
    always the initial box. A cell the executor stopped (a timeout, a dead
    worker) is kept as it is, and once ``halted()`` (a run timeout, Ctrl-C)
    no cell is bisected any more.
    """
    cells = grid(problem)
    initial_width = [problem.initial[s][1] - problem.initial[s][0] for s in problem.states]
    done: list[tuple[Cell, CellResult]] = []
    pending = cells
    total = len(cells)
    while pending:
        results = run(pending)
        if progress is not None:
            progress(len(done) + len(results), total, sum(r.status == HOLDS for _, r in done)
                     + sum(r.status == HOLDS for r in results))
        nxt = []
        for cell, result in zip(pending, results):
            splittable = result.status == UNKNOWN and not result.stopped and not halted()
            dim = split_dimension(cell, result, initial_width) if splittable else None
            if dim is None or total + 1 > max_cells:
                done.append((cell, result))
                continue
            nxt.extend(bisect(cell, dim))
            total += 1
        pending = nxt
    done.sort(key=lambda cr: cr[0].id)
    return done
