"""Specifications: robustness on closed-form trajectories, and three-valued checks that never guess."""

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import event, given, settings, strategies as st

from fmireach.expr import parse_condition
from fmireach.reach.spec import HOLDS, UNKNOWN, VIOLATED, Spec

pytest.importorskip("fmireach.arith", reason="segment checks evaluate conditions with Intervals")


def spec(kind, window, text):
    c = parse_condition(text)
    return Spec(kind, window, c.inequalities, c.text)


def test_robustness_on_closed_form_trajectories():
    t = np.linspace(0.0, 2.0, 201)
    x = np.cos(t)
    r = spec("always", (0.0, 1.0), "x >= 0.5").check_trajectory(t, {"x": x})
    assert r.satisfied and r.robustness == pytest.approx(math.cos(1.0) - 0.5, abs=1e-15)
    r = spec("always", (0.0, 1.1), "x >= 0.5").check_trajectory(t, {"x": x})
    assert not r.satisfied and r.robustness < 0
    assert r.time == t[np.argmax(x < 0.5)] and math.pi / 3 < r.time < math.pi / 3 + 0.01
    r = spec("eventually", (0.5, 2.0), "x <= 0").check_trajectory(t, {"x": x})
    assert r.satisfied and r.robustness == pytest.approx(-math.cos(2.0), abs=1e-15)
    assert math.pi / 2 <= r.time < math.pi / 2 + 0.01
    r = spec("never", (0.0, 2.0), "x > 0.9 and x < 0.95").check_trajectory(t, {"x": x})
    assert not r.satisfied and r.time == t[np.argmax((x > 0.9) & (x < 0.95))]
    r = spec("at", (1.005, 1.005), "x >= 0.5").check_trajectory(t, {"x": x})
    # between samples the state is interpolated linearly
    assert r.robustness == pytest.approx(np.interp(1.005, t, x) - 0.5, abs=1e-15)


def test_strict_inequalities_and_batches():
    t = np.array([0.0, 1.0])
    s = spec("always", (0.0, 1.0), "x > 0")
    r = s.check_trajectory(t, {"x": np.array([[0.0, 1.0, 2.0], [1.0, 1.0, 0.5]])})
    assert list(r.satisfied) == [False, True, True] and list(r.robustness) == [0.0, 1.0, 0.5]
    assert list(r.time[:1]) == [0.0] and np.isnan(r.time[1:]).all()
    assert spec("always", (0.0, 1.0), "x >= 0").check_trajectory(t, {"x": np.zeros(2)}).satisfied


def test_trajectory_errors():
    s = spec("always", (0.0, 2.0), "x >= 0")
    with pytest.raises(ValueError, match="trajectory covers"):
        s.check_trajectory([0.0, 1.0], {"x": np.zeros(2)})
    with pytest.raises(ValueError, match="increasing"):
        s.check_trajectory([0.0, 2.0, 1.0], {"x": np.zeros(3)})
    with pytest.raises(ValueError, match="kind"):
        Spec("sometimes", (0.0, 1.0), s.conditions)
    with pytest.raises(ValueError, match="window"):
        Spec("at", (0.0, 1.0), s.conditions)
    with pytest.raises(ValueError, match="window"):
        Spec("always", (1.0, 0.0), s.conditions)


def test_segment_checks_decide_only_what_is_proved():
    s = spec("always", (1.0, 2.0), "x >= 0 and y < 1")
    assert s.check_segment((0.0, 0.5), hull={"x": (-5, -4), "y": (0, 0)}).status is None
    assert s.check_segment((0.5, 1.0), hull={"x": (0, 1), "y": (0, 0.5)}).status == HOLDS
    assert s.check_segment((1.0, 1.5), hull={"x": (-1, 1), "y": (0, 0.5)}).status == UNKNOWN
    assert s.check_segment((1.0, 1.5), hull={"x": (-1, -0.5), "y": (0, 0.5)}).status == VIOLATED
    assert s.check_segment((1.0, 1.5), hull={"x": (0, 1), "y": (0, 1)}).status == UNKNOWN
    assert s.check_segment((1.0, 1.5), hull={"x": (0, 1), "y": (1, 2)}).status == VIOLATED
    # sharper conjunct bounds (e.g. from Taylor models) are intersected with the hull's
    c = s.check_segment((1.0, 1.5), hull={"x": (-1, 1), "y": (0, 0.5)}, bounds=[(0.25, 3.0), (0.5, 0.75)])
    assert c.status == HOLDS and c.bounds == ((0.25, 1.0), (0.5, 0.75))
    # a conjunct leaving its domain on the box is undecided, not an error
    s = spec("always", (0.0, 1.0), "log(x) >= -10")
    c = s.check_segment((0.0, 1.0), hull={"x": (-1.0, 2.0)})
    assert c.status == UNKNOWN and c.bounds == ((-math.inf, math.inf),)
    assert spec("never", (0, 1), "x >= 0").check_segment((0, 1), hull={"x": (1, 2)}).status == VIOLATED
    assert spec("never", (0, 1), "x >= 0").check_segment((0, 1), hull={"x": (-2, -1)}).status == HOLDS


def test_taylor_models_keep_dependencies_the_hull_loses():
    TaylorModel = pytest.importorskip("fmireach.arith.taylor_model").TaylorModel
    x = TaylorModel.affine(0.0, 2.0, 0, 2, 4)
    y = x + TaylorModel.affine(-0.25, 0.25, 1, 2, 4)  # y stays within 0.25 of x
    s = spec("always", (0.0, 1.0), "y - x > -0.5")
    hull = s.check_segment((0.0, 1.0), hull={"x": (0.0, 2.0), "y": (-0.25, 2.25)})
    assert hull.status == UNKNOWN and hull.bounds[0][0] < -1.5
    c = s.check_segment((0.0, 1.0), hull={"x": x, "y": y})
    (lo, hi), = c.bounds
    assert c.status == HOLDS and 0 < lo <= 0.25 and 0.75 <= hi < 1


def test_rational_constants_are_enclosed_in_segment_checks():
    # 1/3 is no float: the hull [1/3 rounded, ...] must not prove x >= 1/3 when it may be below
    s = spec("always", (0.0, 1.0), "x >= 1/3")
    third = 1.0 / 3.0  # below 1/3
    assert Fraction(third) < Fraction(1, 3)
    assert s.check_segment((0, 1), hull={"x": (third, 1.0)}).status == UNKNOWN
    assert s.check_segment((0, 1), hull={"x": (np.nextafter(third, 1.0), 1.0)}).status == HOLDS


def test_flowpipe_results():
    s = spec("always", (0.0, 2.0), "x >= 0")
    ok = [s.check_segment((k / 2, (k + 1) / 2), hull={"x": (1, 2)}) for k in range(4)]
    assert s.check_flowpipe(ok).status == HOLDS
    short = s.check_flowpipe(ok[:3])
    assert short.status == UNKNOWN and short.time == 1.5 and "does not cover" in short.reason
    holey = s.check_flowpipe(ok[:1] + ok[2:])
    assert holey.status == UNKNOWN and holey.time == 0.5
    undecided = ok[:2] + [s.check_segment((1.0, 1.5), hull={"x": (-1, 1)})] + ok[3:]
    r = s.check_flowpipe(undecided)
    assert r.status == UNKNOWN and r.time == 1.0
    bad = undecided + [s.check_segment((1.5, 2.0), hull={"x": (-2, -1)})]
    r = s.check_flowpipe(bad)
    assert r.status == VIOLATED and r.time == 1.5
    e = spec("eventually", (1.0, 2.0), "x <= 0")
    assert e.check_flowpipe([e.check_segment((k / 2, (k + 1) / 2), hull={"x": (1, 2)}) for k in range(4)]).status \
        == VIOLATED
    assert e.check_flowpipe([e.check_segment((0, 1), hull={"x": (-1, 0)})]).status == HOLDS
    assert e.check_flowpipe([e.check_segment((0, 0.9), hull={"x": (-1, 0)})]).status == UNKNOWN
    a = spec("at", (1.0, 1.0), "x <= 0")
    assert a.check_flowpipe([a.check_segment((0, 1), hull={"x": (-3, 3)}),
                             a.check_segment((1, 2), hull={"x": (-1, 0)})]).status == HOLDS
    assert a.check_flowpipe([a.check_segment((0, 0.5), hull={"x": (-1, 0)})]).status == UNKNOWN
    assert spec("always", (0, 1), "x >= 0").describe() == "always during [0, 1]: x >= 0"


TEMPLATES = ["x >= {k}", "x - y <= {k}", "x**2 + y < {k} + 2", "{k} <= x and x <= {k} + 1", "sin(x) > {k} / 4"]


def _bounds(f_lo: Fraction, f_hi: Fraction) -> tuple[float, float]:
    return float(np.nextafter(float(f_lo), -np.inf)), float(np.nextafter(float(f_hi), np.inf))


@settings(max_examples=150, deadline=None)
@given(kind=st.sampled_from(["always", "eventually", "never", "at"]),
       template=st.sampled_from(TEMPLATES),
       k=st.integers(-3, 3),
       a=st.tuples(st.fractions(-3, 3, max_denominator=4), st.fractions(0, 1, max_denominator=4)),
       b=st.tuples(st.fractions(-2, 2, max_denominator=4), st.fractions(0, 1, max_denominator=4)),
       c=st.tuples(st.fractions(-2, 2, max_denominator=4), st.fractions(0, 1, max_denominator=4)),
       w=st.tuples(st.integers(0, 7), st.integers(0, 8)),
       seed=st.integers(0, 2**32 - 1))
def test_three_valued_checks_agree_with_sampled_trajectories(kind, template, k, a, b, c, w, seed):
    """Trajectories x = a + b t, y = c over boxes of (a, b, c): exact segment hulls, sampled checks."""
    a_lo, a_hi = a[0], a[0] + a[1]
    b_lo, b_hi = b[0], b[0] + b[1]
    c_lo, c_hi = c[0], c[0] + c[1]
    edges = [Fraction(i, 4) for i in range(9)]  # segments of width 1/4 over [0, 2]
    t0 = edges[w[0]]
    t1 = t0 if kind == "at" else max(t0, edges[min(8, w[0] + w[1])])
    s = spec(kind, (float(t0), float(t1)), template.format(k=k))
    checks = []
    for s0, s1 in zip(edges, edges[1:]):
        corners = [aa + bb * tt for aa in (a_lo, a_hi) for bb in (b_lo, b_hi) for tt in (s0, s1)]
        hull = {"x": _bounds(min(corners), max(corners)), "y": _bounds(c_lo, c_hi)}
        checks.append(s.check_segment((float(s0), float(s1)), hull=hull))
    result = s.check_flowpipe(checks)
    event(f"{kind}: {result.status}")
    if result.status == UNKNOWN:
        return
    rng = np.random.default_rng(seed)
    m = 40
    av = np.concatenate([[a_lo, a_hi] * 4, rng.uniform(a_lo, a_hi, m)]).astype(float)
    bv = np.concatenate([[b_lo] * 2 + [b_hi] * 2 + [b_lo] * 2 + [b_hi] * 2, rng.uniform(b_lo, b_hi, m)]).astype(float)
    cv = np.concatenate([[c_lo] * 4 + [c_hi] * 4, rng.uniform(c_lo, c_hi, m)]).astype(float)
    # every segment's part of the window holds a sample time
    times = np.unique(np.concatenate([np.linspace(0, 2, 81), [float(e) for e in edges], [float(t0), float(t1)]]))
    xs = av[None, :] + bv[None, :] * times[:, None]
    ys = np.broadcast_to(cv, xs.shape)
    sampled = s.check_trajectory(times, {"x": xs, "y": ys})
    if result.status == HOLDS:
        assert sampled.satisfied.all(), (s.describe(), result)
    else:
        assert not sampled.satisfied.any(), (s.describe(), result)


@pytest.mark.parametrize("kind", ["always", "never", "eventually"])
def test_a_window_of_one_time_is_decided_as_at_that_time(kind):
    s, a = spec(kind, (0.5, 0.5), "x >= 0"), spec("at", (0.5, 0.5), "x >= 0")
    negate = {HOLDS: VIOLATED, VIOLATED: HOLDS, UNKNOWN: UNKNOWN} if kind == "never" else None
    for decided in ((1, 2), (-2, -1), (-1, 1)):
        # two segments meet at t = 0.5: the first is undecided over its hull, the second decides at t
        hulls = [((0.4, 0.5), (-1, 1)), ((0.5, 0.6), decided)]
        ours = s.check_flowpipe([s.check_segment(t, hull={"x": h}) for t, h in hulls])
        at = a.check_flowpipe([a.check_segment(t, hull={"x": h}) for t, h in hulls])
        assert ours.status == (negate[at.status] if negate else at.status)
        assert at.status == {(1, 2): HOLDS, (-2, -1): VIOLATED, (-1, 1): UNKNOWN}[decided]
        assert ours.time == at.time == 0.5
    # a segment ending exactly at the instant covers it: no gap
    r = s.check_flowpipe([s.check_segment((0.48998, 0.5), hull={"x": (1, 2)})])
    assert r.status == (VIOLATED if kind == "never" else HOLDS) and r.time == 0.5


def test_reasons_name_times_inside_the_window():
    e = spec("eventually", (2.0, 5.0), "x >= 0")
    checks = [e.check_segment((1.9539, 2.0), hull={"x": (-1, 1)}), e.check_segment((2.0, 3.5), hull={"x": (-3, 0.5)}),
              e.check_segment((3.5, 5.0), hull={"x": (-0.5, 2)})]
    r = e.check_flowpipe(checks)
    # the undecided segment nearest to meeting the condition, and only its part inside the window
    assert r.status == UNKNOWN and r.time == 3.5
    assert r.reason == ("undecided on [3.5, 5]: the enclosure of x there is [-0.5, 2] (width 2.5); it must be >= 0"
                        " and reaches 0.5 across it (20.0% of the width)")
    r = e.check_flowpipe(checks[:1] + [e.check_segment((2.0, 5.0), hull={"x": (-2, -1)})])
    assert r.status == UNKNOWN
    assert r.reason == ("undecided on t = 2: the enclosure of x there is [-1, 1] (width 2); it must be >= 0"
                        " and reaches 1 across it (50.0% of the width)")
    s = spec("always", (2.0, 5.0), "x >= 0")
    r = s.check_flowpipe([s.check_segment((1.9539, 2.5), hull={"x": (-1, 1)}),
                          s.check_segment((2.5, 5), hull={"x": (1, 2)})])
    assert r.time == 2.0
    assert r.reason == ("undecided on [2, 2.5]: the enclosure of x there is [-1, 1] (width 2); it must be >= 0"
                        " and reaches 1 across it (50.0% of the width)")


def test_an_undecided_reason_gives_the_margin_of_the_conjunct_nearest_to_a_decision():
    s = spec("always", (0.0, 1.0), "x >= -0.5 and y > 1")
    c = s.check_segment((0.0, 1.0), hull={"x": (-1.0, 1.0), "y": (0.75, 2.0)})
    m = s.margin(c, 2)
    # x + 0.5 reaches 0.5 below its bound, y - 1 only 0.25: x's conjunct is the one to report
    assert (m["condition"], m["relation"], m["enclosure"], m["width"], m["crossing"]) == \
        ("x + 0.5", ">=", [-0.5, 1.5], 2.0, 0.5)
    assert m["spec"] == "spec[2]" and m["time"] == [0.0, 1.0]
    assert s.undecided_reason(c, 2) == ("undecided on [0, 1] for spec[2] (always during [0, 1]: x >= -0.5 and y > 1): "
                                        "the enclosure of x + 0.5 there is [-0.5, 1.5] (width 2); it must be >= 0 "
                                        "and reaches 0.5 across it (25.0% of the width)")
    # never: a conjunct must be false everywhere; the one with the least upper end is nearest
    n = Spec("never", (0.0, 1.0), s.conditions, s.text, name="calm")
    m = n.margin(n.check_segment((0.0, 1.0), hull={"x": (-1.0, 1.0), "y": (0.75, 2.0)}), 0)
    assert (m["spec"], m["condition"], m["relation"], m["crossing"]) == ("calm", "y - 1", "<=", 1.0)
