"""Back-substitution: true lower bounds of linear functionals, exact in Fractions, tight on affine chains."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.nn import backsub, deepz
from fmireach.nn.ops import LinearForm, NodeInput
from fmireach.nn.ops.activation import Relu

F = np.vectorize(Fraction, otypes=[object])


def _form(rng, n_out, n_in):
    a = rng.normal(size=(n_out, n_in))
    return LinearForm(a, np.zeros_like(a), rng.normal(size=n_out), np.zeros(n_out), np.zeros(n_out), n_in + 1, False)


def _network(rng, widths):
    """Return ``(records, forms, x0)``: a ReLU chain run forward from a random zonotope, as Network does."""
    m = 3
    state = deepz.State(rng.normal(size=widths[0]), rng.normal(size=(widths[0], m)) / 2, np.zeros(widths[0]), m)
    x0 = (state.c, state.G, state.d)
    relu = Relu(NodeInput("r", "Relu", {}, [None], (1,), "N", "float64", 17, "t.onnx"))
    records, forms = [], []
    for k, (n_in, n_out) in enumerate(zip(widths, widths[1:])):
        form = _form(rng, n_out, n_in)
        forms.append(form)
        state, base, noise = deepz.affine(state, form, "float64")
        records.append(backsub.AffineRecord(form, base, noise))
        if k < len(widths) - 2:
            lo, hi = state.bounds()
            relaxation = relu.relaxation(lo, hi)
            records.append(backsub.ActivationRecord(*relu.lines(lo, hi, relaxation), np.maximum(np.abs(lo), np.abs(hi))))
            state = deepz.relax(state, *relaxation)
    return records, forms, x0, state


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31))
def test_lower_bounds_hold_at_exact_points_of_a_relu_chain(seed):
    rng = np.random.default_rng(seed)
    records, forms, (c, G, d), _ = _network(rng, [3, 6, 5, 2])
    lam = rng.normal(size=(4, 2))
    low = backsub.lower_bounds(lam, records, c, G, d)
    e = rng.uniform(-1, 1, size=(40, G.shape[1]))
    e[:8] = np.sign(e[:8])
    for ei in e:
        x = F(c) + F(G).dot(F(ei))
        for i, form in enumerate(forms):
            x = F(form.a).dot(x) + F(form.b)
            if i < len(forms) - 1:
                x = np.array([max(v, 0) for v in x], dtype=object)
        assert np.all(F(lam).dot(x) >= F(low))


def test_lower_bounds_are_tight_on_an_affine_chain():
    rng = np.random.default_rng(1)
    records, forms, (c, G, d), _ = _network(rng, [3, 4])
    lam = rng.normal(size=(3, 4))
    low = backsub.lower_bounds(lam, records, c, G, d)
    # exact minimum of lam (A x + b) over the zonotope
    coeff = F(lam).dot(F(forms[0].a))
    rows = []
    for r in range(3):
        cr = coeff[r]
        centre = cr.dot(F(c)) + F(lam[r]).dot(F(forms[0].b))
        spread = sum(abs(v) for v in cr.dot(F(G)))
        rows.append(centre - spread)
    for r in range(3):
        assert Fraction(low[r]) <= rows[r]
        assert float(rows[r] - Fraction(low[r])) <= 1e-12 * (1 + abs(float(rows[r])))


def test_bounds_select_rows_and_never_loosen_the_zonotope_much():
    rng = np.random.default_rng(2)
    records, _, x0, state = _network(rng, [3, 8, 8, 8])
    lo_z, hi_z = state.bounds()
    rows = np.array([0, 3, 7])
    lo, hi = backsub.bounds(rows, records, *x0)
    assert lo.shape == hi.shape == (3,)
    assert np.all(lo <= hi)
    # a CROWN bound may be tighter or looser than the zonotope's, never absurdly looser here
    assert np.all(hi - lo <= 10 * (hi_z[rows] - lo_z[rows]) + 1e-12)
