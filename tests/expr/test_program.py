"""Straight-line programs: shared work done once, float results equal to numpy, rigorous enclosures."""

from fractions import Fraction

import mpmath
import numpy as np
import pytest
from expr_trees import NAMES, TABLES, Undefined, c_table, mp_eval, numpy_eval, trees
from hypothesis import assume, given, settings, strategies as st

from fmireach.errors import DomainError, ExpressionError
from fmireach.expr import Domain, Op, RIGOROUS, call, compile, const, evaluate, parse, postorder, var
from fmireach.expr import nodes
from fmireach.expr.program import KINDS

Interval = pytest.importorskip("fmireach.arith").Interval

x, y = var("x"), var("y")


def test_ops_layout_and_common_subexpressions():
    s = x * y
    e1 = call("sin", s) + call("exp", s)
    e2 = s ** 3 - Fraction(1, 3) + x ** 0.5 + y ** 1.5
    p = compile([e1, e2, x], ["x", "y"])
    assert p.inputs == ("x", "y")
    nodes = [n for n in postorder([e1, e2]) if n.kind != "var"]
    assert len(p.ops) == len(nodes)  # each distinct node once
    assert sum(op.kind == "mul" for op in p.ops) == 1
    assert p.outputs[2] == 0
    for i, op in enumerate(p.ops):
        assert op.kind in KINDS and all(a < 2 + i for a in op.args)
    assert Op("powi", (2,), 3) in p.ops
    assert Op("powr", (1,), 1.5) in p.ops
    assert Op("sqrt", (0,)) in p.ops
    assert Op("const", (), Fraction(1, 3)) in p.ops
    assert Op("const", (), 2.0) not in p.ops


def test_compile_errors():
    with pytest.raises(ExpressionError, match="'z' is not among the inputs"):
        compile([x + var("z")], ["x"])
    with pytest.raises(ExpressionError, match="repeated name"):
        compile([x], ["x", "x"])
    p = compile([x + y], ["x", "y"])
    with pytest.raises(ExpressionError, match="1 values for 2 inputs"):
        p.evaluate([1.0])
    with pytest.raises(ExpressionError, match="no value for 'y'"):
        p.evaluate({"x": 1.0})
    with pytest.raises(ExpressionError, match="no value for variable 'y'"):
        evaluate(x + y, {"x": 1.0})


@settings(max_examples=150, deadline=None)
@given(trees(), st.lists(st.floats(-3, 3), min_size=3 * 4, max_size=3 * 4))
def test_float_evaluation_equals_direct_numpy(e, pts):
    env = {n: np.array(pts[4 * i: 4 * i + 4]) for i, n in enumerate(NAMES)}
    with np.errstate(all="ignore"):
        got = compile([e], NAMES).evaluate([env[n] for n in NAMES])[0]
        want = np.broadcast_to(numpy_eval(e, env), (4,))
        single = evaluate(e, env)
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(np.broadcast_to(single, (4,)), want)
    assert got.shape == (4,)


def test_float_outputs_broadcast_and_mappings():
    p = compile([const(2), x], ["x", "y"])
    c, xs = p.evaluate({"x": np.arange(3.0), "y": 1.0})
    np.testing.assert_array_equal(c, [2.0, 2.0, 2.0])
    np.testing.assert_array_equal(xs, [0.0, 1.0, 2.0])


def _mp(v: float):
    return mpmath.mpf(v)


@settings(max_examples=200, deadline=None)
@given(trees(), st.lists(st.tuples(st.floats(-3, 3), st.floats(0, 0.5)), min_size=3, max_size=3),
       st.lists(st.floats(0, 1), min_size=3 * 5, max_size=3 * 5))
def test_interval_evaluation_contains_true_values(e, boxes, fractions):
    ends = [(c, c + w) for c, w in boxes]
    box = [Interval(a, b) for a, b in ends]
    try:
        r = compile([e], NAMES).evaluate(box)[0]
    except DomainError:
        assume(False)
    lo, hi = (r, r) if isinstance(r, float) else (float(r.lo), float(r.hi))
    with mpmath.workdps(50):
        for k in range(5):
            point = {n: _mp(a) + (_mp(b) - _mp(a)) * _mp(fractions[3 * k + i])
                     for i, (n, (a, b)) in enumerate(zip(NAMES, ends))}
            try:
                v = mp_eval(e, point)
            except Undefined:
                continue
            assert _mp(lo) <= v <= _mp(hi), (e.to_string(), point, lo, hi, v)


def test_fraction_constants_are_enclosed_not_rounded():
    third = RIGOROUS.constant(Fraction(1, 3))
    assert isinstance(third, Interval)
    lo, hi = float(third.lo), float(third.hi)
    assert Fraction(lo) < Fraction(1, 3) < Fraction(hi) and np.nextafter(lo, 1.0) == hi
    assert RIGOROUS.constant(Fraction(3, 4)) == 0.75
    r = compile([x * Fraction(1, 10)], ["x"]).evaluate([Interval(10.0)])[0]
    assert float(r.lo) < 1.0 < float(r.hi)
    huge = RIGOROUS.constant(Fraction(10) ** 400)
    assert float(huge.lo) == np.finfo(np.float64).max and float(huge.hi) == np.inf
    assert compile([const(Fraction(-10) ** 401)], []).evaluate([])[0] == -np.inf
    # a non-float real exponent goes through exp(c log x), enclosing the true cube root
    r = compile([x ** Fraction(1, 3)], ["x"]).evaluate([Interval(8.0)])[0]
    assert float(r.lo) <= 2.0 <= float(r.hi)
    # constants alone are evaluated rigorously too
    r = evaluate(call("exp", const(1)) * 1, {}, RIGOROUS)
    with mpmath.workdps(50):
        assert _mp(float(r.lo)) <= mpmath.e <= _mp(float(r.hi))


class FractionDomain(Domain):
    """Exact rational evaluation of rational programs (a domain written outside the package)."""

    def constant(self, value):
        return Fraction(value)

    def apply(self, kind, args, value):
        if kind not in ("add", "sub", "mul", "div", "neg", "powi"):
            raise ValueError(kind)
        return super().apply(kind, args, value)


def test_a_user_domain_evaluates_exactly():
    e = parse("(x - 1/3)**3 / (y + 2) - x * y / 7")
    got = compile([e], ["x", "y"]).evaluate([Fraction(2, 5), Fraction(-1, 9)], FractionDomain())[0]
    xv, yv = Fraction(2, 5), Fraction(-1, 9)
    assert got == (xv - Fraction(1, 3)) ** 3 / (yv + 2) - xv * yv / 7


@settings(max_examples=100, deadline=None)
@given(trees(max_leaves=8), st.lists(st.tuples(st.floats(-2, 2), st.floats(0, 0.25)), min_size=3, max_size=3),
       st.lists(st.floats(0, 1), min_size=3 * 4, max_size=3 * 4))
def test_taylor_model_evaluation_contains_true_values(e, boxes, fractions):
    TaylorModel = pytest.importorskip("fmireach.arith.taylor_model").TaylorModel
    ends = [(c, c + w) for c, w in boxes]
    tms = [TaylorModel.affine(a, b, i, 3, 4) for i, (a, b) in enumerate(ends)]
    try:
        r = compile([e], NAMES).evaluate(tms)[0]
        enclosure = r.bound() if isinstance(r, TaylorModel) else r
    except DomainError:
        assume(False)
    lo, hi = (enclosure, enclosure) if isinstance(enclosure, float) else (float(enclosure.lo), float(enclosure.hi))
    with mpmath.workdps(50):
        for k in range(4):
            point = {n: _mp(a) + (_mp(b) - _mp(a)) * _mp(fractions[3 * k + i])
                     for i, (n, (a, b)) in enumerate(zip(NAMES, ends))}
            try:
                v = mp_eval(e, point)
            except Undefined:
                continue
            assert _mp(lo) <= v <= _mp(hi), (e.to_string(), point, lo, hi, v)


def test_piecewise_ops_carry_the_relation_and_the_table():
    data = nodes.make_table([0, 1], [2, 3], "hold")
    p = compile([nodes.ite(">=", x, y, x, y), nodes.table(x, data), nodes.minimum(x, y), nodes.absolute(x)], ["x", "y"])
    assert Op("ite", (1, 0, 0, 1), "<=") in p.ops  # x >= y is stored as y <= x
    assert Op("table", (0,), data) in p.ops
    assert Op("min", (0, 1)) in p.ops and Op("abs", (0,)) in p.ops
    assert all(op.kind in KINDS for op in p.ops)


def _neighbours(values):
    """The floats at and next to each value (exact Fractions rounded both ways), and their midpoints."""
    out = set()
    for v in values:
        f = float(v)
        out |= {f, float(np.nextafter(f, -np.inf)), float(np.nextafter(f, np.inf))}
    pts = sorted(out)
    return pts + [0.5 * (a + b) for a, b in zip(pts, pts[1:])]


@pytest.mark.parametrize("data", TABLES + (nodes.make_table([0.1, 0.2, 0.7], [0.3, -1.5, 2.25], "hold"),))
def test_float_tables_are_c_at_and_next_to_every_breakpoint(data):
    points = _neighbours(list(data.xs) + [data.xs[0] - 1, data.xs[-1] + 1]) + [-1e300, 1e300, np.nan]
    got = compile([nodes.table(x, data)], ["x"]).evaluate([np.array(points)])[0]
    want = np.array([c_table(data, p) for p in points])
    np.testing.assert_array_equal(got, want)
    # the segment is the exact one (Table.segment): at a float breakpoint the value is the table's value there
    for xb, yb in zip(data.xs, data.ys):
        if Fraction(float(xb)) == xb and Fraction(float(yb)) == yb:
            assert compile([nodes.table(x, data)], ["x"]).evaluate([float(xb)])[0] == float(yb)


def test_float_piecewise_nodes_are_cs_at_exact_points():
    p = compile([parse(t) for t in ["ite(x < y, 1, 2)", "ite(x <= y, 1, 2)", "min(x, y)", "max(x, y)", "abs(x)",
                                     "sign(x)", "clamp(x, -1, 1)", "semilinear(x, 2, 3)"]], ["x", "y"])
    xs = np.array([-2.0, -1.0, -0.0, 0.0, 0.5, 1.0, 3.0, np.inf, -np.inf])
    ys = np.array([-2.0, 0.0, 0.0, -0.0, 1.0, 1.0, 1.0, 1.0, 1.0])
    lt, le, lo, hi, ab, sg, cl, sl = p.evaluate([xs, ys])
    np.testing.assert_array_equal(lt, np.where(xs < ys, 1.0, 2.0))
    np.testing.assert_array_equal(le, np.where(xs <= ys, 1.0, 2.0))
    np.testing.assert_array_equal(lo, [min(a, b) for a, b in zip(xs, ys)])
    np.testing.assert_array_equal(hi, [max(a, b) for a, b in zip(xs, ys)])
    np.testing.assert_array_equal(ab, np.abs(xs))
    np.testing.assert_array_equal(sg, [-1, -1, 0, 0, 1, 1, 1, 1, -1])
    np.testing.assert_array_equal(cl, [-1, -1, 0, 0, 0.5, 1, 1, 1, -1])
    np.testing.assert_array_equal(sl, [-6, -3, 0, 0, 1, 2, 6, np.inf, -np.inf])
    # C's ternary: a NaN relation is false; fmin and fmax ignore a NaN operand
    nan = compile([parse("ite(x < y, 1, 2)"), parse("min(x, y)"), parse("max(x, y)")], ["x", "y"])
    assert [float(v) for v in nan.evaluate([np.nan, 1.0])] == [2.0, 1.0, 1.0]
    # a scalar input gives a scalar, as the other ops do
    assert np.ndim(p.evaluate([0.5, 1.0])[0]) == 0


@pytest.mark.bench
def test_bench_program_evaluation():
    """Print medians of parse, compile and evaluation of a TORA-like right-hand side."""
    import statistics
    import time

    rhs = ["x2", "-x1 + 0.1 * sin(x3)", "x4", "11 * sigmoid(x1 * x2 - tanh(x4)) - 5.5 + x1 ** 2 / (1 + x3 ** 2)"]
    names = ["x1", "x2", "x3", "x4"]

    def median(fn, repeat=7):
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t0)
        return statistics.median(times)

    exprs = [parse(r) for r in rhs]
    p = compile(exprs, names)
    pts = [np.linspace(-1, 1, 100_000) + k for k in range(4)]
    box = [Interval(np.linspace(-1, 1, 1000) + k, np.linspace(-1, 1, 1000) + k + 1e-3) for k in range(4)]
    print(f"\nparse 4 equations: {median(lambda: [parse(r) for r in rhs]) * 1e6:.0f} us")
    print(f"compile ({len(p.ops)} ops): {median(lambda: compile(exprs, names)) * 1e6:.0f} us")
    print(f"float evaluation, 1e5 points: {median(lambda: p.evaluate(pts)) * 1e3:.2f} ms")
    print(f"interval evaluation, 1e3 boxes: {median(lambda: p.evaluate(box)) * 1e3:.2f} ms")
    print(f"interval evaluation, 1 box: {median(lambda: p.evaluate([b[0] for b in box])) * 1e6:.0f} us")
