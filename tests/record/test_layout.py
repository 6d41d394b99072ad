"""What recordings draw: phase-plane pairs, drawable spec regions, segment groups, plot ranges and ticks."""

import math
from fractions import Fraction
from types import SimpleNamespace

import numpy as np
from hypothesis import given, settings, strategies as st

from fmireach.expr import parse_condition
from fmireach.record import layout
from fmireach.reach.spec import Spec


def spec(kind, window, where):
    return Spec(kind, window, parse_condition(where).inequalities, where)


def test_phase_pairs_follow_spec_variables_in_state_order():
    states = ("x", "y", "psi", "v")
    box = spec("at", (10, 10), "-0.6 <= x and x <= 0.6 and -0.2 <= y <= 0.2 and v <= 0.3 and psi >= -1")
    assert layout.phase_pairs(states, [box]) == [("x", "y"), ("psi", "v")]
    three = spec("always", (0, 5), "x_lead - x_ego - 1.4 * v_ego - 10 >= 0")
    acc = ("x_lead", "v_lead", "gamma_lead", "x_ego", "v_ego", "gamma_ego")
    assert layout.phase_pairs(acc, [three]) == [("x_lead", "x_ego"), ("x_ego", "v_ego")]
    assert layout.phase_pairs(("a", "b", "c"), []) == [("a", "b"), ("b", "c")]
    assert layout.phase_pairs(("a",), []) == []


def test_regions_bound_single_state_affine_conjuncts_exactly():
    s = spec("always", (0.0, 2.0), "-0.6 <= x and x <= 0.6 and 2 * v - 1 >= 0 and y >= 2 * x and x * x <= 4")
    regions, undrawn = layout.regions([s], ("x", "y", "v"))
    (r,) = regions
    assert r.window == (0.0, 2.0) and r.kind == "always" and r.colour == layout.SPEC_COLOUR
    assert r.bounds == {"x": (-0.6, 0.6), "v": (0.5, math.inf)}
    assert len(undrawn) == 2 and all(u.startswith("spec 1: ") for u in undrawn)
    never = spec("never", (1.0, 1.0 + 1e-9), "v > 3")
    (n,), _ = layout.regions([never], ("v",))
    assert n.bounds == {"v": (3.0, math.inf)} and n.colour == layout.FORBIDDEN_COLOUR
    acc = spec("always", (0, 5), "x_lead - x_ego - 1.4 * v_ego - 10 >= 0")
    assert layout.regions([acc], ("x_lead", "x_ego", "v_ego")) == ([], ["spec 1: " + acc.conditions[0].to_string()])


def test_groups_put_segments_in_the_period_of_their_start():
    period = 0.1
    starts = np.array([k * period for k in range(50)] + [k * period + 0.03 for k in range(50)])
    t = np.c_[starts, starts + 0.01]
    g = layout.groups(t, period)
    assert g.tolist() == list(range(50)) * 2
    assert layout.group_width(SimpleNamespace(controller=SimpleNamespace(period=0.2), horizon=10.0)) == 0.2
    assert layout.group_width(SimpleNamespace(controller=None, horizon=7.0)) == 7.0 / layout.OPEN_LOOP_GROUPS


def test_segment_arrays_read_none_as_unbounded():
    cells, t, lo, hi = layout.segment_arrays(
        [{"cell": 3, "t": [0.0, 0.5], "lo": [1.0, None], "hi": [2.0, 4.0]}], 2)
    assert cells.tolist() == [3] and t.tolist() == [[0.0, 0.5]]
    assert lo.tolist() == [[1.0, -math.inf]] and hi.tolist() == [[2.0, 4.0]]
    assert layout.cell_statuses({"cell_boxes": [{"cell": 1, "status": "holds"}]}) == {1: "holds"}
    assert layout.cell_statuses({}) == {}


def test_plot_range_contains_values_and_ignores_a_far_outlier():
    values = [np.array([1.0, 2.0, np.nan])]
    tube = [np.r_[np.linspace(0.0, 3.0, 200), 1e9]]
    lo, hi = layout.plot_range(values, tube)
    assert lo < 0.0 and 3.0 < hi < 10.0
    assert layout.plot_range([np.array([np.inf])]) == (0.0, 1.0)
    lo, hi = layout.plot_range([np.array([5.0])])
    assert lo < 5.0 < hi


@settings(max_examples=200, deadline=None)
@given(st.floats(-1e6, 1e6), st.floats(1e-6, 1e6))
def test_ticks_are_round_and_inside(lo, span):
    hi = lo + span
    ticks = layout.ticks(lo, hi)
    assert 2 <= len(ticks) <= 11
    step = Fraction(ticks[1]) - Fraction(ticks[0])
    mantissa = step / Fraction(10) ** math.floor(math.log10(step))
    # ticks are floats: near large values their difference carries the values' own rounding
    tolerance = 1e-9 + 1e-12 * max(abs(lo), abs(hi)) / float(step)
    assert min(abs(mantissa - m) for m in (1, 2, 5, 10)) <= tolerance
    slack = 1e-9 * (abs(lo) + abs(hi))
    assert all(lo - slack <= t <= hi + slack for t in ticks)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-50, 50), st.floats(0, 20)), min_size=3, max_size=3), st.randoms(use_true_random=False))
def test_margin_bounds_contain_the_exact_margin(box, rnd):
    """Corners and random points of a hull: the exact margin (Fractions) lies in the computed bounds."""
    acc = spec("always", (0, 5), "x_lead - x_ego - 1.4 * v_ego - 10 >= 0 and v_ego <= 40")
    states = ("x_lead", "x_ego", "v_ego")
    lo = np.array([[c for c, _ in box]])
    hi = np.array([[c + w for c, w in box]])
    (b,) = layout.margin_bounds(acc, lo, hi, states)
    points = [[lo[0, i] if (k >> i) & 1 else hi[0, i] for i in range(3)] for k in range(8)]
    points += [[rnd.uniform(lo[0, i], hi[0, i]) for i in range(3)] for _ in range(20)]
    for xl, xe, ve in points:
        exact = min(Fraction(xl) - Fraction(xe) - Fraction(1.4) * Fraction(ve) - 10, 40 - Fraction(ve))
        assert Fraction(b[0]) <= exact <= Fraction(b[1])
    values = layout.margin_values(acc, {"x_lead": np.array(points)[:, 0], "x_ego": np.array(points)[:, 1],
                                        "v_ego": np.array(points)[:, 2]})
    assert values.shape == (len(points),) and np.all((b[0] - 1e-9 <= values) & (values <= b[1] + 1e-9))
    assert np.all(np.isinf(layout.margin_bounds(acc, np.array([[-np.inf, 0, 0]]), np.ones((1, 3)), states)))
