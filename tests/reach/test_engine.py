"""Algorithm 1 on one cell: controls in the states' domain variables, disturbances per period, segment models."""

from __future__ import annotations

import itertools
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from fmireach.ode import TMVector
from fmireach.arith import tmarray as tm
from fmireach.reach import executor as ex
from fmireach.reach.cells import Cell, bisect, grid, split_dimension
from fmireach.reach.engine import CellResult
from fmireach.reach.segments import local_times as _local, segment_models as _segment_models
from fmireach.reach.solution import load_problem

ROOT = Path(__file__).parents[2]
TORA_H = ROOT / "examples" / "tora_heterogeneous" / "problem.toml"
UNICYCLE = ROOT / "examples" / "unicycle" / "problem.toml"


@pytest.fixture(scope="module")
def tora():
    problem = load_problem(TORA_H)
    return problem, ex.plant(problem)


def _exact(x: TMVector, i: int, xi) -> tuple[Fraction, Fraction]:
    """Return the exact range [p_i(xi) + lo_i, p_i(xi) + hi_i] of component i at the point xi."""
    e = tm.basis(x.nvars, x.order).exponents
    p = sum((Fraction(float(c)) * np.prod([Fraction(v) ** int(k) for v, k in zip(xi, row)], dtype=object)
             for c, row in zip(x.coeffs[i], e)), Fraction(0))
    return p + Fraction(float(x.lo[i])), p + Fraction(float(x.hi[i]))


@pytest.mark.parametrize("pieces", [1, 16])
def test_controls_enclose_the_network_at_the_same_domain_point(tora, pieces):
    from fmireach.fmu.simulate import OnnxController
    from fmireach.reach.engine import Plant

    problem, plant = tora
    if pieces > 1:  # the network bounded on pieces of the cell, joined into one enclosure
        problem = replace(problem, analysis=replace(problem.analysis, network_pieces=pieces))
        plant = Plant(problem)
    lo = [problem.initial[s][0] for s in problem.states]
    hi = [problem.initial[s][1] for s in problem.states]
    x = TMVector.from_box(lo, hi, plant.options.order_q)
    u = plant.control(x)
    onnx = OnnxController(problem.controller.onnx)
    # float states of the cell (corners, then random), each with its exact domain point xi = 2 (s - lo) / (hi - lo) - 1
    rng = np.random.default_rng(5)
    states = [list(c) for c in itertools.product(*zip(lo, hi))]
    states += [[float(a + (b - a) * r) for a, b, r in zip(lo, hi, rng.random(len(lo)))] for _ in range(60)]
    points = []
    for st in states:
        xi = [2 * (Fraction(v) - Fraction(a)) / (Fraction(b) - Fraction(a)) - 1 for v, a, b in zip(st, lo, hi)]
        for i, v in enumerate(st):  # the premise: the states' models enclose the box's affine parametrisation
            a, b = _exact(x, i, xi)
            assert a <= Fraction(v) <= b
        points.append((xi, st))
    y = onnx.evaluate(np.array([st for _, st in points]))
    for (xi, _), yj in zip(points, y):
        true_u = 11 * Fraction(float(yj[0]))  # outputs = { u = "11 * y[0]" }
        a, b = _exact(u, 0, xi)
        assert a <= true_u <= b
    # the control is not boxed: its remainder is a fraction of its range over the cell
    blo, bhi = u.bounds()
    assert (u.hi[0] - u.lo[0]) < 0.5 * (bhi[0] - blo[0])


def test_controls_over_remainder_coordinates_enclose_the_network_at_the_same_point(tora):
    """States p(xi) + C rho as a later period hands them on: the controls enclose the network at each (xi, rho)."""
    from fmireach.fmu.simulate import OnnxController

    problem, plant = tora
    lo = [problem.initial[s][0] for s in problem.states]
    hi = [problem.initial[s][1] for s in problem.states]
    order = plant.options.order_q
    box = TMVector.from_box(lo, hi, order)
    n, q, e = len(lo), box.nvars, 2 * len(plant.field.names)
    b = tm.basis(q, order, e)
    c = np.zeros((n, b.ncoef))
    c[:, :b.plain] = box.coeffs
    rad = [Fraction(float(box.coeffs[i, 1 + i])) for i in range(n)]
    own = [float(r / 4) for r in rad]  # rho_i: each state's own coordinate, rho_{e-1} shared by all
    for i in range(n):
        c[i, b.plain + i] = own[i]
        c[i, b.plain + e - 1] = 0.5 * own[i]
    x = TMVector(c, np.zeros(n), np.zeros(n), q, order, e)
    u = plant.control(x)
    assert u.extra == e and np.any(u.coeffs[0, b.plain:b.plain + n] != 0.0)  # the controls depend on the rho_i
    rng = np.random.default_rng(7)
    onnx = OnnxController(problem.controller.onnx)
    points = []
    for _ in range(60):
        xi = [Fraction(int(v), 32) for v in rng.integers(-32, 33, size=q)]
        shared = Fraction(int(rng.integers(-32, 33)), 32)
        state, rho = [], [Fraction(0)] * e
        for i in range(n):
            base = Fraction(float(c[i, 0])) + rad[i] * xi[i] + Fraction(own[i]) * shared / 2
            v = float(base + Fraction(own[i]) * Fraction(float(rng.uniform(-0.9, 0.9))))
            rho[i] = (Fraction(v) - base) / Fraction(own[i])  # exact: the float state is this point's value
            assert abs(rho[i]) <= 1
            state.append(v)
        rho[e - 1] = shared
        points.append((xi + rho, state))
    y = onnx.evaluate(np.array([st for _, st in points]))
    for (point, _), yj in zip(points, y):
        value = sum((Fraction(float(cf)) * np.prod([v ** int(k) for v, k in zip(point, row)], dtype=object)
                     for cf, row in zip(u.coeffs[0], b.exponents)), Fraction(0))
        assert value + Fraction(float(u.lo[0])) <= 11 * Fraction(float(yj[0])) <= value + Fraction(float(u.hi[0]))


def test_segment_models_enclose_the_jet_over_the_segment(tora):
    problem, plant = tora
    lo = [problem.initial[s][0] for s in problem.states]
    hi = [problem.initial[s][1] for s in problem.states]
    x = TMVector.from_box(lo, hi, plant.options.order_q)
    from fmireach.ode import integrate

    pipe = integrate(plant.field, plant._merge(x, 0, []), 0.0, plant.period, plant.options, states=plant.states)
    seg = pipe.segments[0]
    n = len(plant.states)
    jet = [j.project() for j in seg.jet]
    K1 = len(jet)
    h = Fraction(seg.t[1]) - Fraction(seg.t[0])
    whole = _segment_models(seg, n, *_local(seg, *seg.t))
    rng = np.random.default_rng(3)
    for _ in range(20):
        xi = [Fraction(int(k), 16) for k in rng.integers(-16, 17, size=x.nvars)]
        for s in (Fraction(0), h / 3, h):
            for i in range(n):
                parts = [_exact(j, i, xi) for j in jet]
                lo_v = sum((min(a * s**k, b * s**k) for k, (a, b) in enumerate(parts)), Fraction(0))
                hi_v = sum((max(a * s**k, b * s**k) for k, (a, b) in enumerate(parts)), Fraction(0))
                e = [Fraction(float(seg.lagrange_lo[i])) * s**K1, Fraction(float(seg.lagrange_hi[i])) * s**K1]
                lo_v, hi_v = lo_v + min(e), hi_v + max(e)
                a, b = _exact(whole, i, xi)
                assert a <= lo_v and hi_v <= b
                if s == h:
                    at_end = _segment_models(seg, n, *_local(seg, seg.t[1], seg.t[1]))
                    a2, b2 = _exact(at_end, i, xi)
                    assert a2 <= lo_v and hi_v <= b2 and b2 - a2 <= b - a


def test_disturbances_enter_each_period_as_an_interval_constant():
    problem = load_problem(UNICYCLE)
    plant = ex.plant(problem)
    assert plant.free == ("w",) and plant.controls == ("u1", "u2")
    lo = [problem.initial[s][0] for s in problem.states]
    hi = [problem.initial[s][1] for s in problem.states]
    x = TMVector.from_box(lo, hi, plant.options.order_q)
    controls = []
    merged = plant._merge(x, 3, controls)
    w = merged.coeffs.shape[0] - 1
    assert np.all(merged.coeffs[w] == 0.0)  # no domain variable: free between periods
    assert (merged.lo[w], merged.hi[w]) == problem.inputs["w"]
    assert controls and controls[0][0] == 3 and len(controls[0][1]) == 2


def test_cell_result_and_verdict(tora):
    problem, plant = tora
    lo = [problem.initial[s][0] for s in problem.states]
    hi = [problem.initial[s][1] for s in problem.states]
    r = plant.reach_cell(lo, hi)
    assert r.status == "holds" and r.specs[0][0] == "holds"
    assert r.segments[0][0] == 0.0 and r.segments[-1][1] == problem.horizon
    assert [k for k, _, _ in r.controls] == list(range(problem.steps))
    # the start box is in the first segment; the sensitivity names every non-degenerate side
    assert all(a <= l and h <= b for a, b, l, h in zip(r.segments[0][2], r.segments[0][3], lo, hi))
    assert all(v > 0 for v in r.sensitivity)


def test_grid_and_bisection_cover_the_box_exactly():
    import dataclasses

    problem = load_problem(UNICYCLE)
    problem = dataclasses.replace(problem, analysis=dataclasses.replace(problem.analysis, split={"x": 3, "psi": 7}))
    cells = grid(problem)
    assert len(cells) == 21 and [c.id for c in cells] == [(i,) for i in range(21)]
    i = problem.states.index("x")
    xs = sorted({(c.lo[i], c.hi[i]) for c in cells})
    assert xs[0][0] == 9.5 and xs[-1][1] == 9.55 and all(a[1] == b[0] for a, b in zip(xs, xs[1:]))
    left, right = bisect(cells[0], i)
    assert left.lo == cells[0].lo and right.hi == cells[0].hi and left.hi[i] == right.lo[i]
    assert left.id == (0, 0) and right.id == (0, 1)


def test_split_dimension_prefers_sensitivity_then_relative_width():
    cell = Cell((0,), (0.0, 0.0, 1.0), (1.0, 0.1, 1.0))
    r = CellResult(cell.lo, cell.hi, "unknown", 0.0, "", sensitivity=(0.1, 5.0, 9.0))
    assert split_dimension(cell, r, (1.0, 0.1, 0.0)) == 1  # the point side (index 2) is never split
    flat = CellResult(cell.lo, cell.hi, "unknown", 0.0, "")
    assert split_dimension(cell, flat, (4.0, 0.1, 0.0)) == 1  # 0.1 of 0.1 beats 1 of 4
    point = Cell((0,), (1.0, 1.0), (1.0, 1.0))
    assert split_dimension(point, flat, (0.0, 0.0)) is None


def test_a_cell_stops_at_its_first_undecided_segment(tora):
    import dataclasses

    from fmireach.expr import parse_condition
    from fmireach.reach.spec import Spec

    problem, _ = tora
    spec = Spec("always", (0.0, 5.0), parse_condition("x1 >= -0.76").inequalities)  # x1(0) in [-0.77, -0.75]
    undecided = dataclasses.replace(problem, specs=(spec,))
    r = ex.run_cell((undecided, tuple(v[0] for v in undecided.initial.values()),
                     tuple(v[1] for v in undecided.initial.values())))
    # undecided on the first segment; within the period the whole set may even cross below -0.76
    assert (r.status, r.time) in (("unknown", 0.0), ("violated", r.time)) and r.time < problem.controller.period
    assert r.reason.startswith(("undecided on [0, ", "every reachable state violates it on ["))
    assert r.segments[-1][1] == problem.controller.period and len(r.controls) == 1  # no later period computed


@pytest.mark.slow
@pytest.mark.parametrize("example", ["acc/problem_tanh.toml", "unicycle/problem.toml"])
def test_closed_loops_that_needed_the_kept_coordinates_hold(example):
    """ACC tanh (the control set widened to the network's range by t = 3) and the unicycle (remainders grew 2.3x per
    period) hold once the remainder coordinates persist and tanh relaxes with its narrowest band."""
    import fmireach

    solution = fmireach.reach(load_problem(ROOT / "examples" / example))
    assert solution.verdict == "holds", solution.reason


def test_an_unknown_cell_is_split_where_the_network_is_most_sensitive():
    # spacecraft docking: the network scales speeds by 2 and positions by 0.01, so halving the speed side
    # narrows the controls more than halving the 36 m of position, although positions weigh most in the states
    problem = load_problem(ROOT / "examples" / "spacecraft_docking" / "problem_reduced-velocity.toml")
    plant = ex.plant(problem)
    lo = [problem.initial[s][0] for s in problem.states]
    hi = [problem.initial[s][1] for s in problem.states]
    r = plant.reach_cell(lo, hi)
    assert r.status == "unknown"
    widths = [b - a for a, b in zip(lo, hi)]
    dim = split_dimension(Cell((0,), tuple(lo), tuple(hi)), r, widths)
    assert problem.states[dim] in ("vx", "vy")

    def control_width(i):
        halves = bisect(Cell((0,), tuple(lo), tuple(hi)), i)
        return sum(float(np.sum(plant._control_widths(TMVector.from_box(h.lo, h.hi, plant.options.order_q))))
                   for h in halves)

    assert control_width(dim) < control_width(problem.states.index("x"))
