"""DeepZ kernels: exact real images lie in the results with zero slack (Fractions, mpmath at 50 digits)."""

from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.nn import deepz
from fmireach.nn.ops import LinearForm, NodeInput
from fmireach.nn.ops.activation import Relu, Tanh

mpmath.mp.dps = 50
F = np.vectorize(Fraction, otypes=[object])


def _state(rng, n, m, scale):
    c = rng.normal(size=n) * scale
    G = rng.normal(size=(n, m)) * scale / 3
    G[rng.uniform(size=(n, m)) < 0.2] = 0.0
    d = np.abs(rng.normal(size=n)) * 1e-3 * scale
    return deepz.State(c, G, d, m)


def _coefficients(rng, m, n, count=25):
    e = rng.uniform(-1, 1, size=(count, m))
    h = rng.uniform(-1, 1, size=(count, n))
    e[:5], h[:5] = np.sign(e[:5]), np.sign(h[:5])
    return e, h


def _exact_points(state, e, h):
    return [F(state.c) + F(state.G).dot(F(ei)) + F(state.d) * F(hi) for ei, hi in zip(e, h)]


seeds = st.integers(0, 2**31)


@settings(max_examples=40, deadline=None)
@given(seed=seeds, diagonal=st.booleans(), inexact=st.booleans(), scale=st.sampled_from([1e-3, 1.0, 1e3]))
def test_affine_contains_the_exact_image_for_every_map_in_the_radii(seed, diagonal, inexact, scale):
    rng = np.random.default_rng(seed)
    n_in, m = 4, 3
    state = _state(rng, n_in, m, scale)
    n_out = n_in if diagonal else 5
    a = rng.normal(size=n_in) if diagonal else rng.normal(size=(n_out, n_in))
    a_rad = np.abs(a) * 1e-6 if inexact else np.zeros_like(a)
    b = rng.normal(size=n_out)
    b_rad = np.abs(b) * 1e-6 if inexact else np.zeros(n_out)
    form = LinearForm(a, a_rad, b, b_rad, np.zeros(n_out), 1, diagonal)
    out, base, noise = deepz.affine(state, form, "float64")
    assert out.G.shape[1] == m and np.all(noise >= b_rad)
    e, h = _coefficients(rng, m, n_in)
    for sign in (1, -1):
        A = F(a) + sign * F(a_rad)
        bb = F(b) - sign * F(b_rad)
        for x, ei in zip(_exact_points(state, e, h), e):
            y = A * x + bb if diagonal else A.dot(x) + bb
            # the image keeps the input's coefficients: the rest is within the box
            assert np.all(abs(y - F(out.c) - F(out.G).dot(F(ei))) <= F(out.d))
            assert np.all(abs(x) <= F(state.magnitude()))


def _activation(cls):
    return cls(NodeInput("n", cls.op_type, {}, [None], (6,), "N", "float64", 17, "t.onnx"))


@settings(max_examples=40, deadline=None)
@given(seed=seeds, scale=st.sampled_from([1e-2, 1.0, 30.0]))
def test_relu_relaxation_contains_the_exact_image(seed, scale):
    rng = np.random.default_rng(seed)
    state = _state(rng, 6, 4, scale)
    state.G[0] = 0.0  # a row carrying only the box takes the interval image
    op = _activation(Relu)
    lo, hi = state.bounds()
    out = deepz.relax(state, *op.relaxation(lo, hi))
    _check_relaxed(state, out, rng, lambda v: max(v, Fraction(0)))


@settings(max_examples=10, deadline=None)
@given(seed=seeds, scale=st.sampled_from([1e-2, 1.0, 5.0]))
def test_tanh_relaxation_contains_the_exact_image(seed, scale):
    rng = np.random.default_rng(seed)
    state = _state(rng, 6, 4, scale)
    op = _activation(Tanh)
    lo, hi = state.bounds()
    out = deepz.relax(state, *op.relaxation(lo, hi))
    _check_relaxed(state, out, rng, lambda v: mpmath.tanh(_mp(v)))


def _mp(v):
    return mpmath.mpf(v.numerator) / v.denominator if isinstance(v, Fraction) else v


def _check_relaxed(state, out, rng, f):
    """Each output coordinate, given the input's coefficients, lies within its own new column and box."""
    m = state.G.shape[1]
    assert np.array_equal(out.G[:, :m] == 0.0, (state.G == 0.0) | (out.G[:, :m] == 0.0))
    own = F(np.abs(out.G[:, m:]).sum(axis=1)) + F(out.d)
    e, h = _coefficients(rng, m, state.c.size)
    for x, ei in zip(_exact_points(state, e, h), e):
        y = [f(v) for v in x]
        linear = F(out.c) + F(out.G[:, :m]).dot(F(ei))
        # Fractions throughout for ReLU; the tanh values at 50 digits
        assert all(abs(_mp(yi) - _mp(li)) <= _mp(oi) if not isinstance(yi, Fraction) else abs(yi - li) <= oi
                   for yi, li, oi in zip(y, linear, own))
    # one new column per neuron at most, and only on its own row
    assert np.all(np.count_nonzero(out.G[:, m:], axis=0) <= 1)


def test_reduce_generators_keeps_the_input_columns_and_contains_the_set():
    rng = np.random.default_rng(3)
    state = deepz.State(rng.normal(size=4), rng.normal(size=(4, 30)), np.zeros(4), 5)
    out = deepz.reduce_generators(state, 12)
    assert out.G.shape[1] == 12
    np.testing.assert_array_equal(out.G[:, :5], state.G[:, :5])
    e = rng.uniform(-1, 1, size=(50, 30))
    e[:10] = np.sign(e[:10])
    kept = [j for j in range(30) if any(np.array_equal(state.G[:, j], out.G[:, k]) for k in range(out.G.shape[1]))]
    assert len(kept) == 12
    for ei in e:
        x = F(state.c) + F(state.G).dot(F(ei))
        assert np.all(abs(x - F(out.c) - F(state.G[:, kept]).dot(F(ei[kept]))) <= F(out.d))
    assert deepz.reduce_generators(state, None) is state


def test_bounds_and_magnitude_are_outward():
    rng = np.random.default_rng(4)
    state = _state(rng, 5, 7, 1.0)
    lo, hi = state.bounds()
    exact_r = F(np.abs(state.G)).sum(axis=1) + F(state.d)
    assert np.all(F(lo) <= F(state.c) - exact_r) and np.all(F(state.c) + exact_r <= F(hi))
    assert np.all(abs(F(state.c)) + exact_r <= F(state.magnitude()))
