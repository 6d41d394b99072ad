"""A spec on one reach segment: the bounds enclose the condition of every member of the segment's Taylor models.

The members are evaluated exactly (Fractions for the polynomials, remainders
and times, mpmath at 50 digits for square roots) at random points of the
domain ``[-1, 1]^q`` and local times, and must lie in the check's bounds with
zero slack; the bisection must decide segments the hull and the whole
segment's Taylor models leave open, and never decide against a member.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import mpmath
import numpy as np

from fmireach.expr import parse_condition
from fmireach.ode import TMVector
from fmireach.arith import tmarray as tm
from fmireach.ode.flowpipe import Segment
from fmireach.reach import segments
from fmireach.reach.spec import HOLDS, UNKNOWN, VIOLATED, Spec

mpmath.mp.dps = 50
ROOT = Path(__file__).parents[2]
NAMES = ["x", "y", "vx", "vy"]
T0, H = 2.0, 0.5


def spec(kind, window, text):
    c = parse_condition(text)
    return Spec(kind, window, c.inequalities, c.text)


def _row(b, c0, lin=(0.0, 0.0)):
    r = np.zeros(b.ncoef)
    r[0], r[1], r[2] = c0, lin[0], lin[1]
    return r


def synthetic(vx0=0.5, vx1=0.4, x1=0.5):
    """Return a segment over [2, 2.5] in 2 domain variables: position and velocity move together in xi_0.

    x = 1 + x1 xi0, y = 0.5 xi1, vx = vx0 + vx1 xi0 + 0.1 s + 0.01 xi0 s^2, vy = 0.3 xi1 - 0.05 s,
    each with remainders, and a Lagrange factor of order 3.
    """
    b = tm.basis(2, 2)

    def vec(rows, rem):
        return TMVector(np.array(rows), -np.array(rem), np.array(rem), 2, 2)

    jet = (vec([_row(b, 1.0, (x1, 0)), _row(b, 0.0, (0, 0.5)), _row(b, vx0, (vx1, 0)), _row(b, 0.0, (0, 0.3))],
               [1e-4] * 4),
           vec([_row(b, 0.0), _row(b, 0.0), _row(b, 0.1), _row(b, -0.05)], [0.0] * 4),
           vec([_row(b, 0.0), _row(b, 0.0), _row(b, 0.0, (0.01, 0)), _row(b, 0.0)], [1e-5] * 4))
    lag = np.full(4, 1e-3)
    whole = Segment((T0, T0 + H), np.zeros(4), np.zeros(4), jet, -lag, lag)
    lo, hi = segments.segment_models(whole, 4, 0.0, H).bounds()
    return Segment((T0, T0 + H), lo, hi, jet, -lag, lag)


def members(seg, n: int, count: int, rng, s_fixed=None):
    """Return exact states (Fractions) of members of the segment at random domain points and local times."""
    jet = [j.project() for j in seg.jet]
    e = tm.basis(jet[0].nvars, jet[0].order).exponents
    h = Fraction(seg.t[1]) - Fraction(seg.t[0])
    out = []
    for _ in range(count):
        xi = [Fraction(int(k), 64) for k in rng.integers(-64, 65, size=jet[0].nvars)]
        s = s_fixed if s_fixed is not None else h * Fraction(int(rng.integers(0, 33)), 32)
        state = []
        for i in range(n):
            v = Fraction(0)
            for k, j in enumerate(jet):
                p = sum((Fraction(float(c)) * np.prod([a ** int(m) for a, m in zip(xi, row)], dtype=object)
                         for c, row in zip(j.coeffs[i], e)), Fraction(0))
                r = Fraction(float(j.lo[i])) + (Fraction(float(j.hi[i])) - Fraction(float(j.lo[i]))) * \
                    Fraction(int(rng.integers(0, 9)), 8)
                v += (p + r) * s ** k
            lam = Fraction(float(seg.lagrange_lo[i])) + (Fraction(float(seg.lagrange_hi[i])) -
                                                         Fraction(float(seg.lagrange_lo[i]))) * \
                Fraction(int(rng.integers(0, 9)), 8)
            state.append(v + lam * s ** len(jet))
        out.append(state)
    return out


def exact(sp: Spec, state, names) -> list:
    """Return each conjunct's value at an exact state (mpmath, 50 digits).

    The conditions here print with float constants only, so Python's evaluation of their text with mpmath
    numbers is exact up to the 50 digits of the square roots.
    """
    env = {v: mpmath.mpf(state[names.index(v)].numerator) / state[names.index(v)].denominator for v in sp.variables}
    return [eval(q.expr.to_string(), {"sqrt": mpmath.sqrt}, env) for q in sp.conditions]


def assert_encloses(c, sp: Spec, states, names):
    for state in states:
        for (lo, hi), g in zip(c.bounds, exact(sp, state, names)):
            assert mpmath.mpf(lo) <= g <= mpmath.mpf(hi)


RATE = "0.6 * sqrt(x**2 + y**2) - sqrt(vx**2 + vy**2)"


def test_bisection_decides_what_the_hull_and_the_whole_taylor_model_leave_open():
    seg = synthetic()
    rng = np.random.default_rng(1)
    states = members(seg, 4, 150, rng)
    sp = spec("always", (0.0, 10.0), f"0.2 + {RATE} >= 0")
    old = segments.check(sp, seg, NAMES, budget=0)
    new = segments.check(sp, seg, NAMES)
    assert old.status == UNKNOWN and new.status == HOLDS
    assert old.bounds[0][0] < -0.3 and new.bounds[0][0] >= 0.0
    assert new.bounds[0][0] >= old.bounds[0][0] and new.bounds[0][1] <= old.bounds[0][1]
    assert_encloses(new, sp, states, NAMES)
    # the same condition read as "never its negation" is proved by showing the negation false everywhere
    neg = spec("never", (0.0, 10.0), f"-0.2 - ({RATE}) > 0")
    assert segments.check(neg, seg, NAMES, budget=0).status == UNKNOWN
    c = segments.check(neg, seg, NAMES)
    assert c.status == HOLDS
    assert_encloses(c, neg, states, NAMES)


def test_bisection_never_decides_against_a_member():
    seg = synthetic()
    rng = np.random.default_rng(2)
    states = members(seg, 4, 150, rng)
    values = [exact(spec("always", (0, 1), f"{RATE} >= 0"), s, NAMES)[0] for s in states]
    worst = min(values)  # below 0: some members violate any margin under -worst
    assert worst < 0
    for margin in (0.0, float(-worst) / 2):
        sp = spec("always", (0.0, 10.0), f"{margin} + {RATE} >= 0")
        c = segments.check(sp, seg, NAMES)
        assert c.status == UNKNOWN
        assert_encloses(c, sp, states, NAMES)
    # violated everywhere: proved, and enclosed
    sp = spec("always", (0.0, 10.0), f"-2 + {RATE} >= 0")
    c = segments.check(sp, seg, NAMES)
    assert c.status == VIOLATED
    assert_encloses(c, sp, states, NAMES)


def test_speeds_reaching_zero_keep_rigorous_bounds():
    # vx = 0.3 + 0.3 xi0 is 0 at xi0 = -1 (plus the time terms): the square root's Taylor model leaves its
    # domain on the whole segment and on the pieces next to that side; their interval bounds decide there
    seg = synthetic(vx0=0.3, vx1=0.3, x1=0.2)
    rng = np.random.default_rng(3)
    states = members(seg, 4, 150, rng)
    sp = spec("always", (0.0, 10.0), "-0.4 + x - sqrt(vx**2 + vy**2) >= 0")
    old = segments.check(sp, seg, NAMES, budget=0)
    new = segments.check(sp, seg, NAMES)
    assert old.status == UNKNOWN and new.status == HOLDS
    assert_encloses(new, sp, states, NAMES)


def test_a_spec_at_one_time_bisects_the_domain_only():
    seg = synthetic()
    s = Fraction(1, 4)
    states = members(seg, 4, 100, np.random.default_rng(4), s_fixed=s)
    sp = spec("at", (T0 + 0.25, T0 + 0.25), f"0.15 + {RATE} >= 0")
    old = segments.check(sp, seg, NAMES, budget=0)
    new = segments.check(sp, seg, NAMES)
    assert old.status == UNKNOWN and new.status == HOLDS and new.t == (T0 + 0.25, T0 + 0.25)
    assert_encloses(new, sp, states, NAMES)


def test_segments_of_a_closed_loop_enclose_their_members():
    """Spacecraft docking, small box: the refined bounds of the last periods' segments hold every member."""
    from fmireach.reach import engine
    from fmireach.reach import executor as ex
    from fmireach.reach.solution import load_problem

    problem = load_problem(ROOT / "examples" / "spacecraft_docking" / "problem_small-box.toml")
    plant = ex.plant(problem)
    sp = problem.specs[0]
    found = []
    original = engine.check_segment

    def keep(spec_, seg, names, budget):
        c = original(spec_, seg, names, budget)
        found.append((seg, segments.check(spec_, seg, names, budget=0), c))
        return c

    engine.check_segment = keep
    try:
        lo = [problem.initial[s][0] for s in problem.states]
        hi = [problem.initial[s][1] for s in problem.states]
        plant.reach_cell(lo, hi)
    finally:
        engine.check_segment = original
    rng = np.random.default_rng(5)
    names = list(problem.states)
    for seg, old, new in found[-4:]:
        assert new.bounds[0][0] >= old.bounds[0][0] and new.bounds[0][1] <= old.bounds[0][1]
        assert_encloses(new, sp, members(seg, len(names), 25, rng), names)


def test_a_window_inside_or_touching_the_segment_is_checked_over_its_part_and_encloses_its_members():
    # the check covers only the window's part of the segment [2, 2.5]; members at those times lie in its bounds
    seg = synthetic()
    rng = np.random.default_rng(5)
    for window in ((2.1, 2.3), (1.0, 2.0), (2.5, 3.0), (2.25, 2.25)):
        sp = spec("always", window, f"{RATE} >= 0")
        c = segments.check(sp, seg, NAMES)
        a, b = max(window[0], T0), min(window[1], T0 + H)
        assert tuple(c.t) == (a, b)
        times = [Fraction(a) - Fraction(T0) + (Fraction(b) - Fraction(a)) * Fraction(k, 8) for k in range(9)]
        states = [s for t in times for s in members(seg, 4, 12, rng, s_fixed=t)]
        assert_encloses(c, sp, states, NAMES)
