"""Activation relaxations: exact function values (mpmath, 50 digits) lie within them with zero slack."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.nn.ops import NodeInput
from fmireach.nn.ops.activation import Clip, LeakyRelu, Relu, Sigmoid, Softplus, Tanh

mpmath.mp.dps = 50

EXACT = {
    "Relu": lambda x: max(x, mpmath.mpf(0)),
    "LeakyRelu": lambda x: x if x >= 0 else mpmath.mpf(0.1) * x,
    "Clip": lambda x: min(max(x, mpmath.mpf(-0.5)), mpmath.mpf(2.0)),
    "Tanh": mpmath.tanh,
    "Sigmoid": lambda x: 1 / (1 + mpmath.exp(-x)),
    "Softplus": lambda x: mpmath.log(1 + mpmath.exp(x)),
}


def _make(cls, precision="float64", **attrs):
    inputs = [None]
    if cls is Clip:
        inputs = [None, np.array(-0.5), np.array(2.0)]
    node = NodeInput("n", cls.op_type, attrs, inputs, (1,), "N", precision, 17, "test.onnx")
    return cls(node)


ACTIVATIONS = [(Relu, {}), (LeakyRelu, {"alpha": 0.1}), (Clip, {}), (Tanh, {}), (Sigmoid, {}), (Softplus, {})]

bounds = st.tuples(st.floats(-30, 30), st.floats(0, 30)).map(lambda t: (t[0], t[0] + t[1]))


def _check(op, lo, hi, points):
    lo_a, hi_a = np.array([lo]), np.array([hi])
    lam, g_lo, g_hi, img_lo, img_hi = op.relaxation(lo_a, hi_a)
    a_lo, b_lo, a_hi, b_hi = op.lines(lo_a, hi_a)
    exact = EXACT[op.op_type]
    m = lambda v: mpmath.mpf(float(v))  # noqa: E731
    for x in points:
        fx = exact(m(x))
        g = fx - m(lam[0]) * m(x)
        assert m(g_lo[0]) <= g <= m(g_hi[0]), (op.op_type, lo, hi, x)
        assert m(img_lo[0]) <= fx <= m(img_hi[0]), (op.op_type, lo, hi, x)
        assert m(a_lo[0]) * m(x) + m(b_lo[0]) <= fx <= m(a_hi[0]) * m(x) + m(b_hi[0]), (op.op_type, lo, hi, x)


@pytest.mark.parametrize("cls, attrs", ACTIVATIONS)
@settings(max_examples=60, deadline=None)
@given(b=bounds, fractions=st.lists(st.floats(0, 1), min_size=1, max_size=6))
def test_relaxation_contains_exact_values(cls, attrs, b, fractions):
    lo, hi = b
    points = [lo, hi, 0.0 if lo <= 0 <= hi else lo] + [lo + f * (hi - lo) for f in fractions]
    points = [min(max(p, lo), hi) for p in points]
    _check(_make(cls, **attrs), lo, hi, points)


@pytest.mark.parametrize("cls, attrs", ACTIVATIONS)
def test_relaxation_at_kinks_points_and_extremes(cls, attrs):
    op = _make(cls, **attrs)
    for lo, hi in [(-1.0, 1.0), (0.0, 0.0), (-0.5, -0.5), (2.0, 2.0), (-1e-300, 1e-300), (-700.0, 700.0),
                   (-0.5, 2.0), (-3.0, -0.5), (2.0, 9.0), (1e-8, 2e-8), (-40.0, -39.0)]:
        points = np.linspace(lo, hi, 41).tolist() + [b for b in getattr(op, "breakpoints", ()) if lo <= b <= hi]
        _check(op, lo, hi, points)


def test_deepz_relu_slopes_are_the_published_ones():
    op = _make(Relu)
    lam, g_lo, g_hi, _, _ = op.relaxation(np.array([-1.0, -2.0, 0.5]), np.array([3.0, -1.0, 4.0]))
    assert lam.tolist() == [0.75, 0.0, 1.0]
    # DeepZ: relu(x) in lam x + [0, -lam l] for crossing neurons, exact for stable ones
    # (up to outward rounding of a few ulps, subnormal around 0)
    assert np.all((g_lo <= 0.0) & (g_lo >= -1e-15 * 4.0))
    assert 0.75 <= g_hi[0] <= 0.75 * (1 + 1e-15)
    assert np.all((g_hi[1:] >= 0.0) & (g_hi[1:] <= 1e-15 * 4.0))


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_evaluator_margin_covers_onnxruntime(precision):
    import onnxruntime as ort
    from onnx import TensorProto, helper

    rng = np.random.default_rng(0)
    x = np.concatenate([np.linspace(-40, 40, 400_001), rng.normal(scale=8, size=100_000)]).astype(precision)
    t = {"float32": TensorProto.FLOAT, "float64": TensorProto.DOUBLE}[precision]
    for cls in (Tanh, Sigmoid, Softplus):
        op = _make(cls, precision=precision)
        graph = helper.make_graph([helper.make_node(cls.op_type, ["x"], ["y"])], "g",
                                  [helper.make_tensor_value_info("x", t, [None])],
                                  [helper.make_tensor_value_info("y", t, [None])])
        model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
        model.ir_version = 8
        try:
            sess = ort.InferenceSession(model.SerializeToString(), providers=["CPUExecutionProvider"])
        except Exception as exc:
            assert "NOT_IMPLEMENTED" in str(exc)  # no float64 Softplus kernel in onnxruntime
            continue
        y = sess.run(None, {"x": x})[0]
        _, _, _, img_lo, img_hi = op.relaxation(x.astype(np.float64), x.astype(np.float64))
        assert np.all((img_lo <= y) & (y <= img_hi)), cls.op_type
        np.testing.assert_allclose(op.evaluate(x), y, rtol=1e-5 if precision == "float32" else 1e-12, atol=1e-6 if precision == "float32" else 1e-15)


CRITICAL = {
    "Tanh": lambda lam: mpmath.atanh(mpmath.sqrt(1 - lam)),
    "Sigmoid": lambda lam: mpmath.log((1 + mpmath.sqrt(1 - 4 * lam)) / (1 - mpmath.sqrt(1 - 4 * lam))),
}


@pytest.mark.parametrize("cls", [Tanh, Sigmoid])
@settings(max_examples=80, deadline=None)
@given(b=bounds)
def test_s_shaped_band_holds_at_the_exact_critical_points(cls, b):
    """The band's extremes inside the interval are where f' = lam; the tangent bounds must cover them exactly."""
    lo, hi = b
    op = _make(cls)
    lam, g_lo, g_hi, _, _ = op.relaxation(np.array([lo]), np.array([hi]))
    m = lambda v: mpmath.mpf(float(v))  # noqa: E731
    top = {"Tanh": 1, "Sigmoid": mpmath.mpf(1) / 4}[cls.op_type]
    if not 0 < m(lam[0]) < top:
        return
    x_star = CRITICAL[cls.op_type](m(lam[0]))
    for x in (x_star, -x_star):
        if m(lo) <= x <= m(hi):
            g = EXACT[cls.op_type](x) - m(lam[0]) * x
            assert m(g_lo[0]) <= g <= m(g_hi[0]), (lo, hi, float(x))


@pytest.mark.parametrize("cls", [Tanh, Sigmoid])
def test_s_shaped_band_is_narrower_than_deepz_where_the_slope_matters(cls):
    """Across 0 and in the tails DeepZ's min slope leaves a band close to the image; the narrowest band is far below."""
    op = _make(cls)
    lo, hi = np.array([-3.0, -1.0, 0.5, 1.0]), np.array([2.0, 1.0, 3.0, 1.5])
    lam, g_lo, g_hi, _, _ = op.relaxation(lo, hi)
    dz, d_lo, d_hi, _, _ = op.hull_relaxation(lo, hi)
    assert np.all(g_hi - g_lo <= d_hi - d_lo)
    assert np.all((g_hi - g_lo)[:2] < 0.5 * (d_hi - d_lo)[:2])
