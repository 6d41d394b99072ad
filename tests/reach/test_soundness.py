"""Soundness of whole runs: closed-loop simulations lie in the report's segments.

For each example, one analysis, then two sets of at least 200 closed-loop
simulations from the same starts (the corners of X0 with the free inputs at
corners of their intervals, then random points with the free inputs drawn per
period), the controller run in onnxruntime, sampled 20 times per period
(period ends included):

- the FMU binary integrated by CVode at relative tolerance 1e-10, which
  covers the extraction of the equations too;
- the extracted equations the engine encloses integrated by scipy (DOP853,
  rtol 1e-10, atol 1e-12; ``extracted_loop``), which isolates the engine.

Every sample of both must lie, at its time, in a segment covering that time
of a cell whose box holds the trajectory's initial state. The only slack is
the simulations' own error: 1e-7 relative to the state's size plus 1e-9
absolute, far below any segment's width. The two sets must also agree at
every sample within 1e-6 of the state's scale (its largest magnitude over the
runs) plus 1e-9: both integrators are at 1e-10, and on the examples measured
the runs differ by at most 3e-8 of the scale (or 1e-11 absolute, a quadrotor
angle of scale 2e-6), so more is an extraction that is not faithful; ACC with
one right-hand side off by 1e-5 of itself fails the bound.

ACC runs in the default suite; every other example is marked slow.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from extracted_loop import simulate as simulate_extracted

ROOT = Path(__file__).parents[2]
# VerticalCAS's mode controller has no extracted-loop simulation: tests/reach/test_vertical_cas.py runs its 200 FMU ones
EXAMPLES = sorted(p for p in (ROOT / "examples").glob("*/problem*.toml") if p.parent.name != "vertical_cas")
FAST = {"acc/problem.toml"}
SIMULATIONS = 200
POINTS_PER_PERIOD = 20
#: Agreement of the FMU and extracted simulations: relative to each state's scale, and absolute.
AGREE_REL, AGREE_ABS = 1e-6, 1e-9


def _id(path: Path) -> str:
    return f"{path.parent.name}/{path.name}"


def starts(problem, count: int, seed: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Return at least ``count`` initial states (corners first) and their free inputs per period."""
    from fmireach.reach.falsify import closed_loop, initial_points

    steps = closed_loop(problem).steps
    corners, _ = initial_points(problem, 0, seed, steps)
    return initial_points(problem, max(count - len(corners), 0), seed, steps)


def fmu_simulations(problem, x0: np.ndarray, inputs: dict[str, np.ndarray]):
    """Return the closed-loop FMU simulations (CVode) from the rows of ``x0``, sampled 20 times per period."""
    from fmireach.fmu.simulate import Simulator
    from fmireach.reach.falsify import closed_loop

    with Simulator(closed_loop(problem), POINTS_PER_PERIOD) as sim:
        return sim.run(x0, inputs)


def disagreements(binary, extracted) -> list[str]:
    """Return descriptions of the trajectories the binary ran to the end whose two simulations differ beyond the bound.

    The bound at a sample is ``AGREE_REL`` times the state's largest magnitude
    in the binary's runs plus ``AGREE_ABS``; a sample missing (NaN) in the
    extracted runs is a disagreement.
    """
    a = binary.samples()[:, :, [binary.states.index(s) for s in extracted.states]]
    b = extracted.samples()
    done = np.array([e is None for e in binary.errors], dtype=bool)
    bound = AGREE_REL * np.max(np.abs(a[done]), axis=(0, 1)) + AGREE_ABS
    times = binary.times()
    bad = []
    for j in np.flatnonzero(done):
        out = ~(np.abs(a[j] - b[j]) <= bound)
        if out.any():
            ti, i = np.argwhere(out)[0]
            bad.append(f"trajectory {j} at t = {times[ti]:g}: {extracted.states[i]} = {a[j, ti, i]!r} (FMU) "
                       f"vs {b[j, ti, i]!r} (extracted), bound {bound[i]:.3g}")
    return bad


def uncovered(solution, trajectories, x0) -> list[str]:
    """Return descriptions of samples (trajectory, time, state) that no segment of their cells encloses.

    A sample is checked when a segment of a cell holding its trajectory's
    start covers its time; one description per trajectory, its first such sample.
    """
    order = [trajectories.states.index(s) for s in solution.states]
    boxes_lo = np.array([c.lo for c, _ in solution.cells])
    boxes_hi = np.array([c.hi for c, _ in solution.cells])
    rows = [(i, *seg) for i, (_, r) in enumerate(solution.cells) for seg in r.segments]
    cell = np.array([r[0] for r in rows], dtype=int)
    t0, t1 = np.array([r[1] for r in rows]), np.array([r[2] for r in rows])
    lo, hi = np.array([r[3] for r in rows]), np.array([r[4] for r in rows])
    times = trajectories.times()
    samples = trajectories.samples()[:, :, order]
    start = x0[:, [list(solution.problem.initial).index(s) for s in solution.states]]
    bad = []
    for j in range(trajectories.count):
        if trajectories.errors[j] is not None:
            continue
        mine = np.flatnonzero(np.all((boxes_lo <= start[j]) & (start[j] <= boxes_hi), axis=1))
        assert mine.size, f"trajectory {j} starts outside every cell"
        segs = np.flatnonzero(np.isin(cell, mine))
        # the (sample, segment) pairs whose times meet, then whether the segment encloses the sample
        ti, si = np.nonzero((t0[segs] <= times[:, None]) & (times[:, None] <= t1[segs]))
        si = segs[si]
        x = samples[j]
        slack = 1e-7 * np.abs(x[ti]) + 1e-9
        inside = np.all((lo[si] - slack <= x[ti]) & (x[ti] <= hi[si] + slack), axis=1)
        covered = np.zeros(times.size, dtype=bool)
        covered[ti] = True
        enclosed = np.zeros(times.size, dtype=bool)
        enclosed[ti[inside]] = True
        miss = np.flatnonzero(covered & ~enclosed)
        if miss.size:
            k = miss[0]
            bad.append(f"trajectory {j} from {start[j].tolist()} at t = {times[k]:g}: {x[k].tolist()}")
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


def _perturbed(plant, factor: float):
    """Return a copy of the plant whose first right-hand side is multiplied by ``factor`` (the agreement must fail)."""
    import copy

    wrong = copy.copy(plant)
    first = next(iter(plant.equations))
    wrong.equations = {**plant.equations, first: plant.equations[first] * factor}
    return wrong


def _run(path: Path, discriminating: bool = False):
    from fmireach.reach.executor import plant
    from fmireach.reach.solution import ReachOptions, load_problem, reach

    problem = load_problem(path)
    solution = reach(problem, ReachOptions(jobs=1, falsify=False))
    covered = sum(len(r.segments) for _, r in solution.cells)
    assert covered > 0, solution.reason
    x0, inputs = starts(problem, SIMULATIONS, seed=7)
    binary = fmu_simulations(problem, x0, inputs)
    extracted = simulate_extracted(plant(problem), x0, inputs, POINTS_PER_PERIOD)
    for name, trajectories in (("FMU", binary), ("extracted", extracted)):
        assert trajectories.count >= SIMULATIONS
        assert trajectories.t.shape[1] == POINTS_PER_PERIOD + 1
        bad = uncovered(solution, trajectories, x0)
        assert not bad, f"{len(bad)} {name} trajectories leave the flowpipe, first: {bad[0]}"
    differ = disagreements(binary, extracted)
    assert not differ, f"{len(differ)} trajectories of the FMU and of its extracted equations differ, first: {differ[0]}"
    if discriminating:
        assert uncovered(_collapsed(solution), extracted, x0), "the containment check accepts point segments"
        wrong = simulate_extracted(_perturbed(plant(problem), 1 + 1e-5), x0, inputs, POINTS_PER_PERIOD)
        assert disagreements(binary, wrong), "the agreement check accepts a right-hand side off by 1e-5"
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
