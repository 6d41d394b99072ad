"""Affine operators: Gemm, MatMul, Add, Sub, Mul, Div (with constants) and BatchNormalization (inference)."""

from __future__ import annotations

import numpy as np

from fmireach.arith.rounding import (
    U,
    add_down,
    add_up,
    div_down,
    div_up,
    mul_down,
    mul_up,
    sqrt_down,
    sqrt_up,
    sub_down,
    sub_up,
    up,
)
from fmireach.nn.ops import LinearForm, NodeInput, features, register


def _rounded(value):
    """Return ``(mid, rad)`` with the exact real value of one rounded float64 operation in ``mid ± rad``."""
    return value, up(np.abs(value) * (2.0 * U))


def _exact(value):
    """Return ``(value, 0)``: a value known exactly."""
    return value, np.zeros_like(value)


def _hull(lo, hi):
    """Return ``(mid, rad)`` with ``[lo, hi]`` inside ``mid ± rad``."""
    mid = 0.5 * (lo + hi)
    return mid, np.maximum(up(hi - mid), up(mid - lo))


class _Affine:
    """Shared evaluation of affine nodes: ``evaluate`` applies the linear form to a batch."""

    kind = "affine"

    def linear_form(self) -> LinearForm:
        """Return the real affine map of this node (exact up to its stated radii)."""
        return self.form


@register
class Gemm(_Affine):
    """``Y = alpha A B' + beta C`` with the data tensor as ``A`` and constant ``B``, ``C``."""

    op_type = "Gemm"

    def __init__(self, node: NodeInput):
        if node.inputs[0] is not None:
            raise node.error("only the first input (A) may depend on the network input")
        if len(node.in_shape) != 1:
            raise node.error(f"A must be a matrix (batch, features), got per-sample shape {node.in_shape}")
        if node.attrs.get("transA", 0):
            raise node.error("transA = 1 would transpose the batch dimension into the features")
        b = node.constant(1, "matrix B")
        c = node.constant(2, "bias C")
        self.alpha = float(node.attrs.get("alpha", 1.0))
        self.beta = float(node.attrs.get("beta", 1.0))
        if b.ndim != 2:
            raise node.error(f"B must be a matrix, got shape {b.shape}")
        w = b.T if node.attrs.get("transB", 0) else b
        k, m = w.shape
        if k != node.in_shape[0]:
            raise node.error(f"A has {node.in_shape[0]} columns but B' has {k} rows")
        if c is None:
            c = np.zeros(m, dtype=b.dtype)
        if c.ndim > 2 or (c.ndim == 2 and c.shape[0] != 1):
            raise node.error(f"bias C of shape {c.shape} is not a row (per-sample biases are not supported)")
        try:
            c_row = np.broadcast_to(c.reshape(-1) if c.ndim == 2 else c, (m,))
        except ValueError:
            raise node.error(f"bias C of shape {c.shape} does not broadcast to ({m},)") from None
        self.w, self.c = w, c_row
        a = self.alpha * w.T.astype(np.float64)
        bias = self.beta * c_row.astype(np.float64)
        a_mid, a_rad = _exact(a) if self.alpha == 1.0 else _rounded(a)
        b_mid, b_rad = _exact(bias) if self.beta == 1.0 else _rounded(bias)
        self.form = LinearForm(a_mid, a_rad, b_mid, b_rad, np.zeros(m), k + 3, False)
        self.out_shape = (m,)
        self.out_precision = node.precision

    def evaluate(self, x):
        """Return ``alpha x B' + beta C`` in the node's precision."""
        y = x @ self.w
        if self.alpha != 1.0:
            y = y * y.dtype.type(self.alpha)
        return y + (self.c * self.c.dtype.type(self.beta) if self.beta != 1.0 else self.c)


@register
class MatMul(_Affine):
    """``Y = X W`` with the data tensor as ``X`` and a constant matrix ``W`` (broadcast over leading axes)."""

    op_type = "MatMul"

    def __init__(self, node: NodeInput):
        if node.inputs[0] is not None:
            raise node.error("only the first input may depend on the network input (constant @ data is not supported)")
        w = node.constant(1, "weight matrix")
        if w.ndim != 2:
            raise node.error(f"the weight must be a matrix, got shape {w.shape}")
        if not node.in_shape or node.in_shape[-1] != w.shape[0]:
            raise node.error(f"data of per-sample shape {node.in_shape} does not fit a weight of shape {w.shape}")
        lead = features(node.in_shape[:-1])
        self.w = w
        a = np.kron(np.eye(lead), w.T.astype(np.float64))
        m = a.shape[0]
        self.form = LinearForm(a, np.zeros_like(a), np.zeros(m), np.zeros(m), np.zeros(m), w.shape[0] + 1, False)
        self.out_shape = tuple(node.in_shape[:-1]) + (w.shape[1],)
        self.out_precision = node.precision

    def evaluate(self, x):
        """Return ``x @ W`` in the node's precision."""
        return x @ self.w


class _Elementwise(_Affine):
    """Add, Sub, Mul, Div of the data tensor and a constant that does not broadcast the data."""

    def __init__(self, node: NodeInput):
        if len(node.inputs) != 2 or sum(v is None for v in node.inputs) != 1:
            raise node.error("exactly one of the two inputs must depend on the network input (the other a constant)")
        self.data_first = node.inputs[0] is None
        k = node.inputs[1] if self.data_first else node.inputs[0]
        full = (1,) + tuple(node.in_shape)
        try:
            out = np.broadcast_shapes(full, k.shape)
        except ValueError:
            raise node.error(f"constant of shape {k.shape} does not broadcast with data of shape "
                             f"(batch,) + {node.in_shape}") from None
        if out != full:
            raise node.error(f"constant of shape {k.shape} would broadcast the data to shape {out}; "
                             "only constants that keep the data shape are supported")
        self.k = k
        kv = np.broadcast_to(k, full).reshape(-1).astype(np.float64)
        s, s_rad, t, t_rad = self._coefficients(node, kv)
        self.form = LinearForm(s, s_rad, t, t_rad, np.zeros_like(t), 1, True)
        self.out_shape = tuple(node.in_shape)
        self.out_precision = node.precision


@register
class Add(_Elementwise):
    """``x + k``."""

    op_type = "Add"

    def _coefficients(self, node, kv):
        return np.ones_like(kv), np.zeros_like(kv), kv, np.zeros_like(kv)

    def evaluate(self, x):
        """Return ``x + k``."""
        return x + self.k


@register
class Sub(_Elementwise):
    """``x - k`` or ``k - x``."""

    op_type = "Sub"

    def _coefficients(self, node, kv):
        sign = 1.0 if self.data_first else -1.0
        return np.full_like(kv, sign), np.zeros_like(kv), -sign * kv, np.zeros_like(kv)

    def evaluate(self, x):
        """Return ``x - k`` or ``k - x``."""
        return x - self.k if self.data_first else self.k - x


@register
class Mul(_Elementwise):
    """``x * k``."""

    op_type = "Mul"

    def _coefficients(self, node, kv):
        return kv, np.zeros_like(kv), np.zeros_like(kv), np.zeros_like(kv)

    def evaluate(self, x):
        """Return ``x * k``."""
        return x * self.k


@register
class Div(_Elementwise):
    """``x / k`` for a constant ``k`` without zeros."""

    op_type = "Div"

    def _coefficients(self, node, kv):
        if not self.data_first:
            raise node.error("division of a constant by the network input is not affine and not supported")
        if np.any(kv == 0.0):
            raise node.error("the constant divisor contains 0")
        s, s_rad = _hull(np.minimum(div_down(1.0, kv), div_up(1.0, kv)), np.maximum(div_down(1.0, kv), div_up(1.0, kv)))
        return s, s_rad, np.zeros_like(kv), np.zeros_like(kv)

    def evaluate(self, x):
        """Return ``x / k``."""
        return x / self.k


@register
class BatchNormalization(_Affine):
    """Inference batch normalisation ``scale (x - mean) / sqrt(var + epsilon) + B`` over channel axis 1."""

    op_type = "BatchNormalization"

    def __init__(self, node: NodeInput):
        if node.inputs[0] is not None or any(v is None for v in node.inputs[1:]):
            raise node.error("only input X may depend on the network input")
        if node.attrs.get("training_mode", 0) or node.extra.get("n_outputs", 1) > 1:
            raise node.error("training mode (running statistics as outputs) is not supported; "
                             "export the network in eval mode")
        if not node.in_shape:
            raise node.error("the data has no channel axis")
        if node.opset < 9 and not node.attrs.get("spatial", 1):
            raise node.error("spatial = 0 is not supported")
        scale, bias, mean, var = (node.constant(i, n) for i, n in enumerate(("scale", "B", "mean", "var"), start=1))
        ch = node.in_shape[0]
        for name, v in (("scale", scale), ("B", bias), ("mean", mean), ("var", var)):
            if v is None or v.shape != (ch,):
                raise node.error(f"{name} must have shape ({ch},), the number of channels")
        self.eps = float(node.attrs.get("epsilon", 1e-5))
        self.params = (scale, bias, mean, var)
        sc, b, mu, va = (v.astype(np.float64) for v in self.params)
        if np.any(add_down(va, self.eps) <= 0.0):
            raise node.error("var + epsilon is not positive")
        r_lo, r_hi = sqrt_down(add_down(va, self.eps)), sqrt_up(add_up(va, self.eps))
        a_lo = np.minimum(div_down(sc, r_lo), div_down(sc, r_hi))
        a_hi = np.maximum(div_up(sc, r_lo), div_up(sc, r_hi))
        am_lo = np.minimum(mul_down(a_lo, mu), mul_down(a_hi, mu))
        am_hi = np.maximum(mul_up(a_lo, mu), mul_up(a_hi, mu))
        t_lo, t_hi = sub_down(b, am_hi), sub_up(b, am_lo)
        rep = features(node.in_shape[1:])
        s, s_rad = (np.repeat(v, rep) for v in _hull(a_lo, a_hi))
        t, t_rad = (np.repeat(v, rep) for v in _hull(t_lo, t_hi))
        # the evaluator forms x - mean (or a x and B - a mean) before the sum: it errs relative to those
        extra = np.repeat(add_up(np.maximum(np.abs(am_lo), np.abs(am_hi)), np.abs(b)), rep)
        self.form = LinearForm(s, s_rad, t, t_rad, extra, 6, True)
        self.out_shape = tuple(node.in_shape)
        self.out_precision = node.precision

    def evaluate(self, x):
        """Return the normalised batch in the node's precision."""
        scale, bias, mean, var = self.params
        shape = (1, -1) + (1,) * (x.ndim - 2)
        dt = x.dtype.type
        inv = scale / np.sqrt(var + dt(self.eps))
        return (x - mean.reshape(shape)) * inv.reshape(shape) + bias.reshape(shape)
