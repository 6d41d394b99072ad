"""The scalar relaxations enclose the exact functions (Fractions, zero slack) and are tight where they can be."""

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.arith import rounding as r
from fmireach.arith.piecewise import decide, relu_relaxation, table_range, table_relaxation
from fmireach.expr.nodes import make_table

INF = math.inf
BOUND = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


def samples(lo: float, hi: float, special=(), n: int = 200) -> list[Fraction]:
    """Exact points of ``[lo, hi]``: a dense grid, its ends and the special points inside (kinks, breakpoints)."""
    a, b = Fraction(lo), Fraction(hi)
    points = {a + (b - a) * k / n for k in range(n + 1)}
    points |= {Fraction(x) for x in np.random.default_rng(len(points)).uniform(lo, hi, 50) if lo <= x <= hi}
    points |= {Fraction(s) for s in special if a <= Fraction(s) <= b}
    return sorted(points)


def box(a: float, b: float) -> tuple[float, float]:
    return (a, b) if a <= b else (b, a)


# -- relu -----------------------------------------------------------------------

def check_relu(lo, hi):
    lam, mu_lo, mu_hi = relu_relaxation(lo, hi)
    assert 0.0 <= lam <= 1.0
    for d in samples(lo, hi, special=[0]):
        dev = max(d, 0) - Fraction(lam) * d
        assert mu_lo <= dev <= mu_hi, (lo, hi, d)
    return lam, mu_lo, mu_hi


@settings(max_examples=400, deadline=None)
@given(BOUND, BOUND)
def test_relu_relaxation_encloses_relu(a, b):
    check_relu(*box(a, b))


@pytest.mark.parametrize("lo, hi", [(-1.0, 1.0), (-3.0, 0.1), (-1e-300, 1e300), (-0.1, 7.0), (-2.0**-1074, 2.0**-1074),
                                    (-1.0, 0.0), (0.0, 1.0), (0.0, 0.0), (2.5, 2.5), (-2.5, -2.5), (1.0, 3.0), (-3.0, -1.0)])
def test_relu_relaxation_on_fixed_boxes(lo, hi):
    lam, mu_lo, mu_hi = check_relu(lo, hi)
    if lo >= 0 or hi <= 0:  # one side of the kink: relu is affine there, exactly
        assert (lam, mu_lo, mu_hi) == ((1.0, 0.0, 0.0) if lo >= 0 else (0.0, 0.0, 0.0))
    else:  # the triangle: the deviation's exact maximum -lo*hi/(hi - lo), to a few ulps (or the next float)
        best = Fraction(-lo) * Fraction(hi) / (Fraction(hi) - Fraction(lo))
        assert mu_lo == 0.0 and best <= Fraction(mu_hi) and Fraction(float(r.down(mu_hi))) < best * (1 + Fraction(1, 2**48))


def test_relu_relaxation_on_unbounded_boxes():
    assert relu_relaxation(-INF, 2.0) == (0.0, 0.0, 2.0)
    assert relu_relaxation(-2.0, INF) == (1.0, 0.0, 2.0)
    assert relu_relaxation(-INF, INF) == (0.0, 0.0, INF)
    assert relu_relaxation(np.nan, -1.0) == (0.0, 0.0, 0.0)  # NaN: the unknown end, read as infinite
    with pytest.raises(ValueError, match="exceeds"):
        relu_relaxation(1.0, 0.0)


# -- decide ---------------------------------------------------------------------

@settings(max_examples=300, deadline=None)
@given(st.lists(st.integers(-4, 4), min_size=4, max_size=4), st.sampled_from(["<", "<=", ">", ">="]))
def test_decide_is_the_relation_over_the_boxes(ends, op):
    l_lo, l_hi = box(ends[0] / 2, ends[1] / 2)
    r_lo, r_hi = box(ends[2] / 2, ends[3] / 2)
    rel = {"<": lambda a, b: a < b, "<=": lambda a, b: a <= b, ">": lambda a, b: a > b, ">=": lambda a, b: a >= b}[op]
    grid = [Fraction(k, 4) for k in range(-8, 9)]
    truths = {rel(a, b) for a in grid if l_lo <= a <= l_hi for b in grid if r_lo <= b <= r_hi}
    expected = True if truths == {True} else False if truths == {False} else None
    assert decide(op, l_lo, l_hi, r_lo, r_hi) is expected


def test_decide_on_touching_and_unknown_bounds():
    assert decide("<", 0.0, 1.0, 1.0, 2.0) is None and decide("<=", 0.0, 1.0, 1.0, 2.0) is True
    assert decide("<", 1.0, 2.0, 0.0, 1.0) is False and decide("<=", 1.0, 2.0, 0.0, 1.0) is None
    assert decide(">", 1.0, 1.0, 1.0, 1.0) is False and decide(">=", 1.0, 1.0, 1.0, 1.0) is True
    assert decide("<", -INF, 0.0, 1.0, INF) is True
    assert decide("<", np.nan, 0.0, 1.0, 2.0) is None
    with pytest.raises(ValueError, match="relation"):
        decide("==", 0.0, 1.0, 2.0, 3.0)


# -- tables ---------------------------------------------------------------------

TABLES = [
    make_table([0, 1, 3], [0, 2, 2]),
    make_table([0, 1, 3], [0, 2, 2], "hold"),
    make_table([Fraction(-1, 10), Fraction(1, 3), Fraction(7, 10), 2], [5, Fraction(-1, 7), Fraction(1, 10), 3]),
    make_table([Fraction(-1, 10), Fraction(1, 3), Fraction(7, 10), 2], [5, Fraction(-1, 7), Fraction(1, 10), 3], "hold"),
    make_table([-1, 1], [Fraction(1, 3), Fraction(-2, 3)]),
    make_table([-1, 1], [Fraction(1, 3), Fraction(-2, 3)], "hold"),
    make_table([-2, -1, 0, 1, 2], [-1, -1, 0, 1, 1], "hold"),  # a saturation
    make_table([0, 1, 2, 3], [0, 1, 2, 3]),  # collinear segments
]


def special_points(table):
    return list(table.xs) + [table.xs[0] - 1, table.xs[-1] + 1]


def check_table(table, lo, hi):
    a, lam, mu_lo, mu_hi = table_relaxation(table, lo, hi)
    t_lo, t_hi = table_range(table, lo, hi)
    values = []
    for x in samples(lo, hi, special=special_points(table)):
        y = table.at(x)
        values.append(y)
        dev = y - (Fraction(a) + Fraction(lam) * x)
        assert mu_lo <= dev <= mu_hi, (table, lo, hi, x)
        assert t_lo <= y <= t_hi, (table, lo, hi, x)
    return (a, lam, mu_lo, mu_hi), (t_lo, t_hi), values


@pytest.mark.parametrize("table", TABLES)
def test_table_relaxation_on_boxes_around_every_breakpoint(table):
    xs = [float(x) for x in table.xs]
    ends = sorted({*xs, xs[0] - 1.5, xs[-1] + 1.5, *(float((p + q) / 2) for p, q in zip(table.xs, table.xs[1:]))})
    for i, lo in enumerate(ends):
        for hi in ends[i:]:
            check_table(table, lo, hi)
        check_table(table, lo, lo)  # degenerate [x, x]


def one_piece(table, lo, hi):
    """Whether [lo, hi] lies in one affine piece of the table (a segment, an extrapolated or a held end)."""
    xs = table.xs
    lo_q, hi_q = Fraction(lo), Fraction(hi)
    inner = [(xs[i], xs[i + 1]) for i in range(len(xs) - 1)]
    if table.extrapolation == "linear":
        inner[0], inner[-1] = (Fraction(-10**9), inner[0][1]), (inner[-1][0], Fraction(10**9))
    else:
        inner = [(Fraction(-10**9), xs[0])] + inner + [(xs[-1], Fraction(10**9))]
    return any(p <= lo_q and hi_q <= q for p, q in inner)


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(TABLES), st.floats(-4, 4), st.floats(-4, 4))
def test_table_relaxation_encloses_the_table_on_random_boxes(table, a, b):
    lo, hi = box(a, b)
    (_, _, mu_lo, mu_hi), (t_lo, t_hi), values = check_table(table, lo, hi)
    # the range is the exact one, rounded outward once, when its extremes are sampled (ends and breakpoints are)
    assert r.down(t_lo) < min(values) and max(values) < r.up(t_hi)
    if one_piece(table, lo, hi):  # within one piece: the affine function itself, the deviation only rounding
        assert -1e-13 <= mu_lo <= mu_hi <= 1e-13


@pytest.mark.parametrize("table", TABLES)
def test_table_relaxation_on_degenerate_boxes_is_the_value(table):
    for x in special_points(table) + [Fraction(1, 10), Fraction(-7, 3)]:
        xf = float(x)
        (a, lam, mu_lo, mu_hi), (t_lo, t_hi), values = check_table(table, xf, xf)
        assert -1e-13 <= mu_lo <= mu_hi <= 1e-13
        y = table.at(Fraction(xf))
        assert t_lo <= y <= t_hi and (t_lo == y or r.up(t_lo) > y) and (t_hi == y or r.down(t_hi) < y)


def test_table_on_one_side_and_unbounded():
    saturation = TABLES[6]
    assert table_relaxation(saturation, 3.0, 5.0) == (1.0, 0.0, 0.0, 0.0)  # held end: the constant, exactly
    assert table_relaxation(saturation, -0.5, 0.5) == (0.0, 1.0, 0.0, 0.0)  # inside a segment: exact
    assert table_relaxation(saturation, -INF, -3.0) == (-1.0, 0.0, 0.0, 0.0)
    assert table_range(saturation, -INF, INF) == (-1.0, 1.0)
    a, lam, mu_lo, mu_hi = table_relaxation(saturation, -INF, INF)  # held ends: a bounded deviation
    assert (a, lam) == (-1.0, 0.0) and (mu_lo, mu_hi) == (0.0, 2.0)
    linear = TABLES[0]
    assert table_range(linear, -INF, 0.5) == (-INF, 1.0)
    assert table_range(linear, 2.0, INF) == (2.0, 2.0)  # the last segment is flat
    assert table_relaxation(linear, -INF, 0.5) == (0.0, 2.0, 0.0, 0.0)
    a, lam, mu_lo, mu_hi = table_relaxation(linear, -INF, INF)  # the first segment's slope: unbounded on the right
    assert (a, lam, mu_lo) == (0.0, 2.0, -INF) and mu_hi == 0.0
    assert table_range(linear, np.nan, np.nan) == (-INF, 2.0)
    with pytest.raises(ValueError, match="exceeds"):
        table_range(linear, 1.0, 0.0)


# -- enclosures of the nodes over Intervals and Taylor models (through the expression evaluator) -----------

CUTS = make_table([-1, 0, Fraction(1, 3), 1], [0, 1, -1, 2])
HOLD = make_table([Fraction(-1, 2), 0, Fraction(1, 2)], [1, 0, 1], "hold")


def _clamp(v, lo, hi):
    return min(max(v, lo), hi)


def _sign(v):
    return 1 if v > 0 else -1 if v < 0 else 0


Q = Fraction
CLAMP_LEVELS = [Q(-1), Q(0), Q(1, 3), Q(1), Q(1, 4), Q(4, 9), Q(7, 9)]  # the breakpoints and where the table is -1/2, 1

# (text, exact truth over Fractions, its switching surfaces as y = f(x), and as x = c): every node, nested ones
# (clamp of a table, ite inside min), discontinuous ites
CASES_2 = [
    ("min(x, y)", lambda x, y: min(x, y), [lambda x: x], []),
    ("max(x * y, x - y)", lambda x, y: max(x * y, x - y), [lambda x: x / (x + 1)], []),
    ("abs(x - y)", lambda x, y: abs(x - y), [lambda x: x], []),
    ("abs(abs(x) - y)", lambda x, y: abs(abs(x) - y), [abs], [Q(0)]),
    ("ite(x < y, x * y, x + 1)", lambda x, y: x * y if x < y else x + 1, [lambda x: x], []),
    ("ite(x + y <= 1/4, x ** 2, y)", lambda x, y: x ** 2 if x + y <= Q(1, 4) else y, [lambda x: Q(1, 4) - x], []),
    ("ite(x > y, 1, 0) + ite(x >= y, 2, 0)", lambda x, y: (1 if x > y else 0) + (2 if x >= y else 0),
     [lambda x: x], []),
    ("sign(x - y / 2)", lambda x, y: _sign(x - y / 2), [lambda x: 2 * x], []),
    ("semilinear(x - y, 2, 1/2)", lambda x, y: 2 * (x - y) if x - y >= 0 else (x - y) / 2, [lambda x: x], []),
    ("table(x + y, [-1, 0, 1/3, 1], [0, 1, -1, 2])", lambda x, y: CUTS.at(x + y),
     [lambda x, b=b: b - x for b in CUTS.xs], []),
    ("table_hold(x * y, [-1/2, 0, 1/2], [1, 0, 1])", lambda x, y: HOLD.at(x * y),
     [lambda x, b=b: b / x for b in HOLD.xs], [Q(0)]),
    ("clamp(table(x + y, [-1, 0, 1/3, 1], [0, 1, -1, 2]), -1/2, 1)",
     lambda x, y: _clamp(CUTS.at(x + y), Q(-1, 2), 1), [lambda x, c=c: c - x for c in CLAMP_LEVELS], []),
    ("min(ite(x < y, x, y ** 2), x / 2)", lambda x, y: min(x if x < y else y ** 2, x / 2), [lambda x: x], [Q(0)]),
    ("max(x, 1/3) * min(y, x) - abs(x * y - 1/4)",
     lambda x, y: max(x, Q(1, 3)) * min(y, x) - abs(x * y - Q(1, 4)), [lambda x: x, lambda x: 1 / (4 * x)],
     [Q(1, 3)]),
]
# the same with z = f(x, y)
CASES_3 = [
    ("max(x, min(y, z))", lambda x, y, z: max(x, min(y, z)), [lambda x, y: y, lambda x, y: x]),
    ("ite(x * y < z, table(x + z, [-1, 0, 1/3, 1], [0, 1, -1, 2]), abs(y - z))",
     lambda x, y, z: CUTS.at(x + z) if x * y < z else abs(y - z),
     [lambda x, y: x * y, lambda x, y: y] + [lambda x, y, b=b: b - x for b in CUTS.xs]),
    ("clamp(x + y + z, -1/2, 1/2) - x", lambda x, y, z: _clamp(x + y + z, Q(-1, 2), Q(1, 2)) - x,
     [lambda x, y: Q(-1, 2) - x - y, lambda x, y: Q(1, 2) - x - y]),
    ("table_hold(min(x, y) + z, [-1/2, 0, 1/2], [1, 0, 1]) * y", lambda x, y, z: HOLD.at(min(x, y) + z) * y,
     [lambda x, y, b=b: b - min(x, y) for b in HOLD.xs]),
]
# dyadic boxes: Taylor models mid + rad*xi of them are exact (remainder 0); across the surfaces, on one side, tiny, points
BOXES_2 = [
    [(-1.0, 1.0), (-1.0, 1.0)], [(0.5, 1.0), (-1.0, -0.5)], [(-0.25, 0.0), (0.0, 0.25)], [(0.125, 0.375), (-0.25, 0.5)],
    [(-2.0**-20, 2.0**-20), (-2.0**-20, 2.0**-20)], [(0.25, 0.25), (0.25, 0.25)], [(-1.0, -0.5), (0.0, 0.0)],
]
BOXES_3 = [[(-1.0, 1.0)] * 3, [(0.5, 1.0), (-1.0, -0.5), (0.0, 0.25)], [(-0.125, 0.125), (0.0, 0.5), (-0.5, 0.5)],
           [(0.25, 0.25), (-0.5, 0.5), (0.0, 0.0)]]


def grid(ends, m: int) -> list[tuple[Fraction, ...]]:
    """Exact points of the box: m + 1 per side, so that k/m-spaced kinks (x = y, x + y = 1/3, ...) are on it."""
    axes = [sorted({Fraction(lo) + (Fraction(hi) - Fraction(lo)) * k / m for k in range(m + 1)}) for lo, hi in ends]
    points = [()]
    for axis in axes:
        points = [p + (v,) for p in points for v in axis]
    return points


def on_surfaces(ends, m, surfaces, planes=()) -> list[tuple[Fraction, ...]]:
    """Exact points of the box on the switching surfaces: the last coordinate a function of the others (on a grid
    of theirs), and the grid of the others on the planes x = c."""
    inside = [(Fraction(lo), Fraction(hi)) for lo, hi in ends]
    base = {p[:-1] for p in grid(ends, m)} | {(c,) + q[1:] for c in planes for q in {p[:-1] for p in grid(ends, m)}}
    out = []
    for p in base:
        if not all(lo <= v <= hi for v, (lo, hi) in zip(p, inside)):
            continue
        for f in surfaces:
            try:
                last = Fraction(f(*p))
            except ZeroDivisionError:
                continue
            if inside[-1][0] <= last <= inside[-1][1]:
                out.append(p + (last,))
    for c in planes:
        if inside[0][0] <= c <= inside[0][1]:
            out += [(c,) + p[1:] for p in grid(ends, m)]
    return sorted(set(out))


def check_enclosure(text, truth, ends, order, m, surfaces=(), planes=()):
    from fmireach.arith import Interval, TaylorModel
    from fmireach.expr import compile, parse

    names = ["x", "y", "z"][:len(ends)]
    program = compile([parse(text)], names)
    n = len(ends)
    points = grid(ends, m) + on_surfaces(ends, m, surfaces, planes)
    values = np.array([truth(*p) for p in points], dtype=object)
    # over the box as Intervals: every true value inside
    box = program.evaluate([Interval(lo, hi) for lo, hi in ends])[0]
    iv = box if isinstance(box, Interval) else Interval(box)
    assert np.all(iv.contains(values)), (text, ends, "interval")
    # over Taylor models: at each point, the model evaluated there encloses the true value (the dependence is kept)
    tms = [TaylorModel.affine(lo, hi, i, n, order) for i, (lo, hi) in enumerate(ends)]
    assert all(t.remainder == Interval(0.0) for t in tms if isinstance(t, TaylorModel))
    result = program.evaluate(tms)[0]
    if isinstance(result, TaylorModel):
        mids = [(Fraction(lo) + Fraction(hi)) / 2 for lo, hi in ends]
        rads = [(Fraction(hi) - Fraction(lo)) / 2 for lo, hi in ends]
        xi = np.array([[(v - c) / r if r else Fraction(0) for v, c, r in zip(p, mids, rads)] for p in points],
                      dtype=object)
        inside = result.evaluate(xi).contains(values)
    else:
        inside = (result if isinstance(result, Interval) else Interval(result)).contains(values)
    assert np.all(inside), (text, ends, order, [points[i] for i in np.flatnonzero(~np.asarray(inside))[:3]])
    return result


@pytest.mark.parametrize("text, truth, surfaces, planes", CASES_2, ids=[c[0] for c in CASES_2])
@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_nodes_enclose_every_true_value_in_two_variables(text, truth, surfaces, planes, order):
    for ends in BOXES_2:
        check_enclosure(text, truth, ends, order, 24, surfaces, planes)


@pytest.mark.parametrize("text, truth, surfaces", CASES_3, ids=[c[0] for c in CASES_3])
@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_nodes_enclose_every_true_value_in_three_variables(text, truth, surfaces, order):
    for ends in BOXES_3:
        check_enclosure(text, truth, ends, order, 12, surfaces)


def test_the_surface_points_are_sampled():
    ends = BOXES_2[0]
    points = on_surfaces(ends, 24, CASES_2[9][2])  # table(x + y): x + y on every breakpoint
    assert {x + y for x, y in points} == set(CUTS.xs)
    assert len(on_surfaces(ends, 24, [], [Fraction(1, 3)])) == 25


def test_decided_nodes_are_their_branch_and_a_table_in_one_segment_its_affine_piece():
    from fmireach.arith import Interval, TaylorModel
    from fmireach.arith.piecewise import enclose_abs, enclose_ite, enclose_max, enclose_min, enclose_table

    x = TaylorModel.affine(0.25, 0.75, 0, 2, 3)
    y = TaylorModel.affine(-0.5, 0.5, 1, 2, 3)
    assert enclose_min(x, 1.0) is x and enclose_max(x, 1.0) == 1.0 and enclose_abs(x) is x
    assert enclose_ite("<", y, x + 1.0, x, y) is x and enclose_ite("<=", x + 1.0, y, x, y) is y
    # decided through the difference, which the two ranges alone do not decide
    assert enclose_ite("<", y + 0.25, y + 0.5, x, y) is x
    across = enclose_table(x, CUTS)  # [1/4, 3/4] straddles the breakpoint 1/3: the chord and its deviations
    assert float(across.remainder.hi) - float(across.remainder.lo) > 0.1
    u = x * 0.25 + 0.5  # [9/16, 11/16]: within the segment [1/3, 1], where the table is -5/2 + 9/2 u, exactly
    assert table_relaxation(CUTS, 9 / 16, 11 / 16) == (-2.5, 4.5, 0.0, 0.0)
    inside, affine = enclose_table(u, CUTS), u * 4.5 + (-2.5)
    assert np.array_equal(inside.coeffs, affine.coeffs) and inside.remainder == affine.remainder
    assert enclose_table(x + 3.0, HOLD).bound() == Interval(1.0)  # a held end: the constant
    # the relaxations keep the dependence: abs over [-1, 1] is bounded by [0, 1], relu's exact range
    v = TaylorModel.variable(0, 2, 3)
    assert enclose_abs(v).bound().subset(Interval(0.0, 1.0 + 1e-15))


def test_interval_arrays_are_enclosed_elementwise_and_exactly():
    from fmireach.arith import Interval
    from fmireach.arith.piecewise import enclose_abs, enclose_ite, enclose_max, enclose_min, enclose_table

    a = Interval([-1.0, 0.5, -3.0], [1.0, 2.0, -2.0])
    b = Interval([0.0, 0.0, 0.0], [0.25, 0.25, 0.25])
    assert enclose_min(a, b) == Interval([-1.0, 0.0, -3.0], [0.25, 0.25, -2.0])
    assert enclose_max(a, b) == Interval([0.0, 0.5, 0.0], [1.0, 2.0, 0.25])
    assert enclose_abs(a) == Interval([0.0, 0.5, 2.0], [1.0, 2.0, 3.0])
    # decided where the ranges are apart, the hull of the branches where not
    assert enclose_ite("<", b, a, 10.0, a) == Interval([-1.0, 10.0, -3.0], [10.0, 10.0, -2.0])
    assert enclose_table(a, HOLD) == Interval([0.0, 1.0, 1.0], [1.0, 1.0, 1.0])
