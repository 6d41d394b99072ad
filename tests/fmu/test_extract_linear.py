"""Symbolic Gaussian elimination: exact on rationals, pivot conditions on symbols."""

from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from fmireach.expr import var
from fmireach.fmu.extract.linear import solve
from models.mpeval import mp_eval

small = st.fractions(min_value=-20, max_value=20, max_denominator=50)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 4).flatmap(lambda n: st.tuples(
    st.lists(st.lists(small, min_size=n, max_size=n), min_size=n, max_size=n),
    st.lists(small, min_size=n, max_size=n))))
def test_rational_systems_are_solved_exactly(system):
    a, b = system
    n = len(b)
    det_rows = [row[:] for row in a]
    assume(_det(det_rows) != 0)
    x = solve(a, b, lambda c: pytest.fail(f"no symbolic pivot expected, got {c.to_string()}"))
    for i in range(n):
        assert sum(Fraction(a[i][j]) * Fraction(x[j]) for j in range(n)) == b[i]


def _det(m):
    n = len(m)
    m = [[Fraction(v) for v in row] for row in m]
    det = Fraction(1)
    for c in range(n):
        p = next((r for r in range(c, n) if m[r][c] != 0), None)
        if p is None:
            return 0
        if p != c:
            m[c], m[p] = m[p], m[c]
            det = -det
        det *= m[c][c]
        for r in range(c + 1, n):
            f = m[r][c] / m[c][c]
            m[r] = [m[r][k] - f * m[c][k] for k in range(n)]
    return det


def test_symbolic_pivot_is_a_side_condition():
    conditions = []
    x = solve([[var("m1"), Fraction(1)], [var("m2"), Fraction(-1)]], [var("f"), Fraction(0)], conditions.append)
    assert [c.to_string() for c in conditions] == ["m1 != 0", "(-1) - m2 / m1 != 0"]
    env = {"m1": 2.0, "m2": 3.0, "f": 10.0}
    assert abs(mp_eval(x[0], env) - 2) <= 1e-40 and abs(mp_eval(x[1], env) - 6) <= 1e-40


def test_singular_system_raises():
    with pytest.raises(ZeroDivisionError, match="no non-zero pivot"):
        solve([[Fraction(0), Fraction(1)], [Fraction(0), Fraction(2)]], [Fraction(1), Fraction(2)], lambda c: None)
