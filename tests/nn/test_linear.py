"""Affine nodes: their linear forms enclose the exact real maps (Fractions) and evaluate like onnxruntime."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from fmireach.nn.ops import NodeInput
from fmireach.nn.ops.linear import Add, BatchNormalization, Div, Gemm, MatMul, Mul, Sub

F = np.vectorize(Fraction, otypes=[object])


def _node(op_type, inputs, in_shape, attrs=None, precision="float64"):
    return NodeInput("n", op_type, attrs or {}, inputs, in_shape, "N", precision, 17, "t.onnx")


def _encloses(form, x, exact_y):
    """Assert ``exact_y`` lies in ``{A x + b : A in a ± a_rad, b in b ± b_rad}`` coordinatewise, exactly."""
    a, ar = F(form.a), F(form.a_rad)
    centre = (a * F(x) if form.diagonal else a.dot(F(x))) + F(form.b)
    reach = (ar * abs(F(x)) if form.diagonal else ar.dot(abs(F(x)))) + F(form.b_rad)
    assert np.all(abs(exact_y - centre) <= reach)


def test_gemm_with_alpha_beta_and_transposition():
    rng = np.random.default_rng(0)
    b, c = rng.normal(size=(3, 4)), rng.normal(size=(1, 3))
    op = Gemm(_node("Gemm", [None, b, c], (4,), {"alpha": 0.3, "beta": 1.7, "transB": 1}))
    x = rng.normal(size=4)
    exact = Fraction(0.3) * F(b).dot(F(x)) + Fraction(1.7) * F(c[0])
    _encloses(op.linear_form(), x, exact)
    np.testing.assert_allclose(op.evaluate(x[None]), 0.3 * x[None] @ b.T + 1.7 * c, rtol=1e-14)


def test_matmul_over_leading_axes():
    rng = np.random.default_rng(1)
    w = rng.normal(size=(2, 3))
    op = MatMul(_node("MatMul", [None, w], (4, 2)))
    assert op.out_shape == (4, 3)
    x = rng.normal(size=(4, 2))
    exact = (F(x).dot(F(w))).reshape(-1)
    _encloses(op.linear_form(), x.reshape(-1), exact)
    np.testing.assert_array_equal(op.evaluate(x[None]), x[None] @ w)


@pytest.mark.parametrize("cls, data_first", [(Add, True), (Sub, True), (Sub, False), (Mul, True), (Div, True)])
def test_elementwise_constants(cls, data_first):
    rng = np.random.default_rng(2)
    k = rng.uniform(0.3, 3.0, size=(1, 5)) * rng.choice([-1, 1], size=(1, 5))
    op = cls(_node(cls.op_type, [None, k] if data_first else [k, None], (5,)))
    x = rng.normal(size=5)
    kx, xx = F(k[0]), F(x)
    exact = {"Add": xx + kx, "Sub": xx - kx if data_first else kx - xx, "Mul": xx * kx, "Div": xx / kx}[cls.op_type]
    _encloses(op.linear_form(), x, exact)
    assert op.linear_form().diagonal


def test_batch_normalization_encloses_the_exact_map():
    rng = np.random.default_rng(3)
    scale, bias, mean = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    var = rng.uniform(0.1, 2.0, size=3)
    op = BatchNormalization(_node("BatchNormalization", [None, scale, bias, mean, var], (3, 2), {"epsilon": 1e-3}))
    x = rng.normal(size=(3, 2))
    form = op.linear_form()
    # exact real map: scale (x - mean) / sqrt(var + eps) + bias; the square root bracketed in Fractions
    for ch in range(3):
        v = Fraction(var[ch]) + Fraction(1e-3)
        r = np.sqrt(float(v))
        root_lo, root_hi = Fraction(float(np.nextafter(r, 0))), Fraction(float(np.nextafter(r, np.inf)))
        assert root_lo**2 <= v <= root_hi**2
        for j in range(2):
            i = 2 * ch + j
            centre = Fraction(form.a[i]) * Fraction(x[ch, j]) + Fraction(form.b[i])
            reach = Fraction(form.a_rad[i]) * abs(Fraction(x[ch, j])) + Fraction(form.b_rad[i])
            # the map is monotone in the root, so both ends of its bracket must be enclosed (zero slack)
            for root in (root_lo, root_hi):
                y = Fraction(scale[ch]) * (Fraction(x[ch, j]) - Fraction(mean[ch])) / root + Fraction(bias[ch])
                assert abs(y - centre) <= reach
    y = op.evaluate(x[None])
    ref = scale[:, None] * (x - mean[:, None]) / np.sqrt(var[:, None] + 1e-3) + bias[:, None]
    np.testing.assert_allclose(y[0], ref, rtol=1e-13)
