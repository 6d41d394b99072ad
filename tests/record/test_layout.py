"""What recordings draw: phase-plane pairs, drawable spec regions, segment groups, plot ranges and ticks."""

import math
from fractions import Fraction
from types import SimpleNamespace

import numpy as np
import pytest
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


def test_cell_statuses():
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


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 3), st.integers(-20, 20), st.integers(0, 8)), min_size=1, max_size=40))
def test_merge_intervals_keeps_each_keys_union_exactly(triples):
    keys = np.array([k for k, _, _ in triples])
    lo = np.array([a / 4 for _, a, _ in triples])
    hi = np.array([(a + w) / 4 for _, a, w in triples])
    mk, mlo, mhi = layout.merge_intervals(keys, lo, hi)
    for key in set(keys.tolist()):
        wanted = {Fraction(int(x)) / 8 for a, b in zip(lo[keys == key], hi[keys == key])
                  for x in range(int(a * 8), int(b * 8) + 1)}  # the union sampled on a grid finer than the ends
        got = [(a, b) for k, a, b in zip(mk, mlo, mhi) if k == key]
        assert all(a[1] < b[0] for a, b in zip(got, got[1:]))  # disjoint, apart, sorted
        assert {Fraction(int(x)) / 8 for a, b in got for x in range(int(a * 8), int(b * 8) + 1)} == wanted
        assert {a for a, _ in got} <= set(lo[keys == key]) and {b for _, b in got} <= set(hi[keys == key])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(0.01, 1), st.floats(0.01, 1)),
                min_size=1, max_size=12), st.integers(4, 40))
def test_union_outline_is_the_boundary_of_the_outward_rounded_boxes(boxes, cells):
    mins = np.array([(x, y) for x, y, _, _ in boxes])
    maxs = np.array([(x + w, y + h) for x, y, w, h in boxes])
    ranges = (-1.2, 1.5), (-1.1, 1.6)
    segments = layout.union_outline(mins, maxs, *ranges, cells)
    # the same raster filled box by box, and its boundary as unit edges
    (x0, x1), (y0, y1) = ranges
    dx, dy = (x1 - x0) / cells, (y1 - y0) / cells
    grid = np.zeros((cells, cells), dtype=bool)
    for (a, b), (c, d) in zip(mins, maxs):
        i0, i1 = int(np.clip(np.floor((a - x0) / dx), 0, cells)), int(np.clip(np.ceil((c - x0) / dx), 0, cells))
        j0, j1 = int(np.clip(np.floor((b - y0) / dy), 0, cells)), int(np.clip(np.ceil((d - y0) / dy), 0, cells))
        grid[j0:j1, i0:i1] = True
        # outward: the box, clipped to the ranges, lies inside its cells
        assert x0 + i0 * dx <= max(a, x0) + 1e-12 and min(c, x1) - 1e-12 <= x0 + i1 * dx
    padded = np.pad(grid, 1)
    wanted = set()
    for r in range(cells + 1):
        for c in range(cells):
            if padded[r, c + 1] != padded[r + 1, c + 1]:
                wanted.add(("h", r, c))
    for c in range(cells + 1):
        for r in range(cells):
            if padded[r + 1, c] != padded[r + 1, c + 1]:
                wanted.add(("v", c, r))
    got = set()
    for (ax, ay), (bx, by) in segments:
        if ay == by:
            r = round((ay - y0) / dy)
            got |= {("h", r, c) for c in range(round((ax - x0) / dx), round((bx - x0) / dx))}
        else:
            c = round((ax - x0) / dx)
            got |= {("v", c, r) for r in range(round((ay - y0) / dy), round((by - y0) / dy))}
    assert got == wanted


def test_margin_bounds_on_all_segments_at_once_equal_those_segment_by_segment():
    acc = spec("always", (0, 5), "x_lead - x_ego - 1.4 * v_ego - 10 >= 0 and v_ego <= 40")
    states = ("x_lead", "x_ego", "v_ego")
    rng = np.random.default_rng(4)
    lo = rng.uniform(-50, 50, size=(30, 3))
    hi = lo + rng.uniform(0, 20, size=(30, 3))
    lo[3, 1] = -np.inf
    got = layout.margin_bounds(acc, lo, hi, states)
    for g in range(30):
        if g == 3:
            assert np.all(np.isinf(got[g]))
            continue
        bounds = acc.condition_bounds({v: (lo[g, c], hi[g, c]) for c, v in enumerate(states)})
        assert tuple(got[g]) == (min(b[0] for b in bounds), min(b[1] for b in bounds))
    root = spec("always", (0, 5), "sqrt(x_lead) >= 1")  # leaves its domain on some segments only
    mixed = layout.margin_bounds(root, lo, hi, states)
    assert np.all(np.isinf(mixed[lo[:, 0] < 0])) and np.all(np.isfinite(mixed[(lo[:, 0] > 0) & np.isfinite(lo[:, 1])]))


def test_panel_frames_fill_the_nominal_panels():
    few, many = layout.panel_frames(2, 1), layout.panel_frames(12, 9)
    width, height = layout.NOMINAL_WINDOW[0], layout.NOMINAL_WINDOW[1] - layout.VIEWER_BARS
    share = layout.COLUMN_SHARES[0] / sum(layout.COLUMN_SHARES)
    w, h = few["state"]
    assert (w * layout.PX_PER_UNIT + layout.TICK_ROOM[0]) == pytest.approx(width * share)
    assert (h * layout.PX_PER_UNIT + layout.TICK_ROOM[1]) == pytest.approx(height / 2 - layout.VIEW_TITLE)
    assert many["state"][0] < few["state"][0] and many["state"][1] < few["state"][1]  # 2 columns, 6 rows
    assert many["middle"][1] < few["middle"][1] and many["cells"] == few["cells"]
    alone = layout.panel_frames(3, 0)  # no middle column: the right one is where the share goes
    assert alone["state"][0] > few["state"][0]
