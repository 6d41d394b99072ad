"""Soundness of whole runs: closed-loop simulations of the FMU binary lie in the report's segments.

For each example, at least 200 closed-loop simulations (the corners of X0 with
the free inputs at corners of their intervals, then random points with the
free inputs drawn per period), each the FMU binary integrated by CVode at
relative tolerance 1e-10 and the controller run in onnxruntime, sampled 20
times per period (period ends included), must lie, at every sample time, in a
segment covering that time of a cell whose box holds the trajectory's initial
state. The only slack is the simulation's own error (CVode at 1e-10, checked
against closed forms by the simulation tests): 1e-7 relative to the state's
size plus 1e-9 absolute, far below any segment's width.

ACC runs in the default suite; every other example is marked slow.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*/problem*.toml"))
FAST = {"acc/problem.toml"}
SIMULATIONS = 200
POINTS_PER_PERIOD = 20


def _id(path: Path) -> str:
    return f"{path.parent.name}/{path.name}"


def simulations(problem, count: int, seed: int):
    """Return at least ``count`` closed-loop FMU simulations (corners first), sampled 20 times per period."""
    from fmireach.fmu.simulate import Simulator
    from fmireach.reach.falsify import closed_loop, initial_points

    loop = closed_loop(problem)
    corners, _ = initial_points(problem, 0, seed, loop.steps)
    x0, inputs = initial_points(problem, max(count - len(corners), 0), seed, loop.steps)
    with Simulator(loop, POINTS_PER_PERIOD) as sim:
        return sim.run(x0, inputs), x0


def uncovered(solution, trajectories, x0) -> list[str]:
    """Return descriptions of samples (trajectory, time, state) that no segment of their cells encloses."""
    order = [trajectories.states.index(s) for s in solution.states]
    boxes_lo = np.array([c.lo for c, _ in solution.cells])
    boxes_hi = np.array([c.hi for c, _ in solution.cells])
    segs = [(i, np.array([s[0] for s in r.segments]), np.array([s[1] for s in r.segments]),
             np.array([s[2] for s in r.segments]), np.array([s[3] for s in r.segments]))
            for i, (_, r) in enumerate(solution.cells) if r.segments]
    times = trajectories.times()
    samples = trajectories.samples()[:, :, order]
    start = x0[:, [list(solution.problem.initial).index(s) for s in solution.states]]
    bad = []
    for j in range(trajectories.count):
        if trajectories.errors[j] is not None:
            continue
        mine = np.flatnonzero(np.all((boxes_lo <= start[j]) & (start[j] <= boxes_hi), axis=1))
        assert mine.size, f"trajectory {j} starts outside every cell"
        for ti, t in enumerate(times):
            x = samples[j, ti]
            slack = 1e-7 * np.abs(x) + 1e-9
            covered_by_any = False
            inside = False
            for i, t0, t1, lo, hi in segs:
                if i not in mine:
                    continue
                m = (t0 <= t) & (t <= t1)
                if not m.any():
                    continue
                covered_by_any = True
                if np.any(np.all((lo[m] - slack <= x) & (x <= hi[m] + slack), axis=1)):
                    inside = True
                    break
            if covered_by_any and not inside:
                bad.append(f"trajectory {j} from {start[j].tolist()} at t = {t:g}: {x.tolist()}")
                break
    return bad


def _collapsed(solution):
    """Return a copy of the solution whose segments are the points at their centres (the check must reject it)."""
    import dataclasses

    cells = []
    for cell, r in solution.cells:
        mid = [(t0, t1, [0.5 * (a + b) for a, b in zip(lo, hi)], [0.5 * (a + b) for a, b in zip(lo, hi)])
               for t0, t1, lo, hi in r.segments]
        cells.append((cell, dataclasses.replace(r, segments=mid)))
    return dataclasses.replace(solution, cells=cells)


def _run(path: Path, discriminating: bool = False):
    from fmireach.reach.solution import ReachOptions, load_problem, reach

    problem = load_problem(path)
    solution = reach(problem, ReachOptions(jobs=1, falsify=False))
    trajectories, x0 = simulations(problem, SIMULATIONS, seed=7)
    assert trajectories.count >= SIMULATIONS
    assert trajectories.t.shape[1] == POINTS_PER_PERIOD + 1
    covered = sum(len(r.segments) for _, r in solution.cells)
    assert covered > 0, solution.reason
    bad = uncovered(solution, trajectories, x0)
    assert not bad, f"{len(bad)} trajectories leave the flowpipe, first: {bad[0]}"
    if discriminating:
        assert uncovered(_collapsed(solution), trajectories, x0), "the containment check accepts point segments"
    return solution


@pytest.mark.parametrize("path", [p for p in EXAMPLES if _id(p) in FAST], ids=_id)
def test_simulations_lie_in_segments(path):
    solution = _run(path, discriminating=True)
    # the example is proved, so its segments reach the horizon in every cell
    assert solution.verdict == "holds"
    assert all(r.segments[-1][1] == solution.problem.horizon for _, r in solution.cells)


@pytest.mark.slow
@pytest.mark.parametrize("path", [p for p in EXAMPLES if _id(p) not in FAST], ids=_id)
def test_simulations_lie_in_segments_slow(path):
    _run(path)
