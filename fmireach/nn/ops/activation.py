"""Elementwise activations: Relu, LeakyRelu, Clip (piecewise linear), Tanh, Sigmoid (S-shaped), Softplus (convex).

Each class gives, for pre-activation bounds ``[lo, hi]`` (vectors):

- ``relaxation(lo, hi) -> (lam, g_lo, g_hi, img_lo, img_hi)``: one slope per
  neuron with ``f(x) - lam x`` in ``[g_lo, g_hi]`` and ``f(x)`` in
  ``[img_lo, img_hi]`` for every real ``x`` in ``[lo, hi]``, outward rounded and
  widened by the evaluator's error: DeepZ's parallel relaxation (Singh et al. 2018);
- ``lines(lo, hi) -> (a_lo, b_lo, a_hi, b_hi)``: ``a_lo x + b_lo <= f(x) <= a_hi x + b_hi``
  on ``[lo, hi]``, for the back-substitution bound pass.

The soundness of a relaxation never rests on the slope being "right": any float
slope is allowed, and the offsets are bounds of ``f(x) - lam x`` over the interval.
"""

from __future__ import annotations

import numpy as np

from fmireach.arith.rounding import LIBM_ULPS, down, mul_down, mul_up, sub_down, sub_up, up, widen_ulps
from fmireach.nn.bounds import eval_error, func_eval_error
from fmireach.nn.ops import NodeInput, register


class _Activation:
    """Shared set-up and default lines (the parallel relaxation) of elementwise activations."""

    kind = "activation"

    def _setup(self, node: NodeInput):
        if node.data_index() != 0:
            raise node.error("the network input must be the first input")
        self.out_shape = tuple(node.in_shape)
        self.precision = self.out_precision = node.precision

    def lines(self, lo, hi, relaxation=None):
        """Return ``(a_lo, b_lo, a_hi, b_hi)`` with ``a_lo x + b_lo <= f(x) <= a_hi x + b_hi`` on ``[lo, hi]``.

        ``relaxation`` is this node's ``relaxation(lo, hi)`` when the caller has it already.
        """
        lam, g_lo, g_hi, _, _ = relaxation or self.relaxation(lo, hi)
        return lam, g_lo, lam, g_hi

    def hull_relaxation(self, lo, hi):
        """Return a relaxation like ``relaxation`` whose image of ``[lo, hi]`` has the narrowest interval hull.

        For the last activation of a network, whose output is compared with
        interval propagation; the same as ``relaxation`` unless overridden.
        """
        return self.relaxation(lo, hi)


def _offsets(f_lo, f_hi, lam, x):
    """Return bounds of ``f(x) - lam x`` from bounds of ``f(x)``, outward rounded."""
    return sub_down(f_lo, mul_up(lam, x)), sub_up(f_hi, mul_down(lam, x))


class _PiecewiseLinear(_Activation):
    """A continuous piecewise-linear activation given by its breakpoints and piece slopes."""

    def _f_bounds(self, x):
        """Return an enclosure of ``f(x)`` at float points ``x``."""
        y = self.evaluate(np.asarray(x, dtype=np.float64))
        return y, y

    def _piece_slope(self, x):
        """Return the slope of the linear piece at ``x`` (not at a breakpoint)."""
        raise NotImplementedError

    def _eval_margin(self, magnitude):
        """Return the evaluator's error on outputs of size ``<= magnitude`` (exact by default)."""
        return np.zeros_like(magnitude)

    def relaxation(self, lo, hi):
        """Return DeepZ's relaxation with the chord slope (the piece slope where ``f`` is linear)."""
        fl_lo, fl_hi = self._f_bounds(lo)
        fu_lo, fu_hi = self._f_bounds(hi)
        width = hi - lo
        with np.errstate(divide="ignore", invalid="ignore"):
            chord = np.where(width > 0.0, (0.5 * (fu_lo + fu_hi) - 0.5 * (fl_lo + fl_hi)) / width, 0.0)
        inside = [(lo < b) & (b < hi) for b in self.breakpoints]
        kinked = np.any(inside, axis=0) if inside else np.zeros(lo.shape, bool)
        lam = np.where(kinked, chord, np.where(width > 0.0, self._piece_slope(0.5 * (lo + hi)), 0.0))
        g_lo, g_hi = _offsets(fl_lo, fl_hi, lam, lo)
        gu_lo, gu_hi = _offsets(fu_lo, fu_hi, lam, hi)
        g_lo, g_hi = np.minimum(g_lo, gu_lo), np.maximum(g_hi, gu_hi)
        img_lo, img_hi = np.minimum(fl_lo, fu_lo), np.maximum(fl_hi, fu_hi)
        for b, mask in zip(self.breakpoints, inside):
            fb_lo, fb_hi = self._f_bounds(np.full(lo.shape, b))
            gb_lo, gb_hi = _offsets(fb_lo, fb_hi, lam, np.full(lo.shape, b))
            g_lo, g_hi = np.where(mask, np.minimum(g_lo, gb_lo), g_lo), np.where(mask, np.maximum(g_hi, gb_hi), g_hi)
            img_lo = np.where(mask, np.minimum(img_lo, fb_lo), img_lo)
            img_hi = np.where(mask, np.maximum(img_hi, fb_hi), img_hi)
        e = self._eval_margin(np.maximum(np.abs(img_lo), np.abs(img_hi)))
        return lam, sub_down(g_lo, e), sub_up(g_hi, -e), sub_down(img_lo, e), sub_up(img_hi, -e)


@register
class LeakyRelu(_PiecewiseLinear):
    """``f(x) = x`` for ``x >= 0``, ``alpha x`` otherwise (ONNX default ``alpha = 0.01``)."""

    op_type = "LeakyRelu"

    def __init__(self, node: NodeInput):
        self._setup(node)
        self.alpha = float(node.attrs.get("alpha", 0.01))
        self.breakpoints = (0.0,)

    def evaluate(self, x):
        """Return the leaky rectifier in the input's precision."""
        return np.where(x >= 0, x, x * x.dtype.type(self.alpha))

    def _f_bounds(self, x):
        lo, hi = mul_down(self.alpha, x), mul_up(self.alpha, x)
        neg_lo, neg_hi = np.minimum(lo, hi), np.maximum(lo, hi)
        return np.where(x >= 0, x, neg_lo), np.where(x >= 0, x, neg_hi)

    def _piece_slope(self, x):
        return np.where(x >= 0, 1.0, self.alpha)

    def _eval_margin(self, magnitude):
        return eval_error(magnitude, 1, self.precision) if self.alpha != 0.0 else np.zeros_like(magnitude)

    def lines(self, lo, hi, relaxation=None):
        """Return the chord above and, below, the slope in ``{alpha, 1}`` of smaller area (CROWN's choice)."""
        lam, g_lo, g_hi, _, _ = relaxation or self.relaxation(lo, hi)
        crossing = (lo < 0.0) & (hi > 0.0)
        if self.alpha > 1.0:
            return lam, g_lo, lam, g_hi
        e = self._eval_margin(np.maximum(np.abs(lo), np.abs(hi)))
        a_lo = np.where(crossing, np.where(hi > -lo, 1.0, self.alpha), lam)
        b_lo = np.where(crossing, -e, g_lo)
        return a_lo, b_lo, lam, g_hi


@register
class Relu(LeakyRelu):
    """``f(x) = max(x, 0)``."""

    op_type = "Relu"

    def __init__(self, node: NodeInput):
        self._setup(node)
        self.alpha = 0.0
        self.breakpoints = (0.0,)

    def evaluate(self, x):
        """Return ``max(x, 0)``."""
        return np.maximum(x, x.dtype.type(0))

    def _f_bounds(self, x):
        y = np.maximum(x, 0.0)
        return y, y

    def relaxation(self, lo, hi):
        """Return DeepZ's ReLU relaxation: slope ``hi / (hi - lo)`` where the sign changes, 1 or 0 elsewhere.

        For any slope in [0, 1], ``relu(x) - lam x`` lies in ``[0, max(-lam lo, (1 - lam) hi)]``;
        both ends are exact for stable neurons.
        """
        crossing = (lo < 0.0) & (hi > 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.where(crossing, np.clip(hi / (hi - lo), 0.0, 1.0), np.where(lo >= 0.0, 1.0, 0.0))
        top = np.maximum(up(lam * -lo), up(up(1.0 - lam) * hi))
        g_hi = np.where(crossing, top, 0.0)
        return lam, np.zeros_like(lo), g_hi, np.maximum(lo, 0.0), np.maximum(hi, 0.0)

    def lines(self, lo, hi, relaxation=None):
        """Return the chord above and, below, ``x`` or ``0`` whichever leaves less area (CROWN's choice)."""
        lam, g_lo, g_hi, _, _ = relaxation or self.relaxation(lo, hi)
        crossing = (lo < 0.0) & (hi > 0.0)
        return np.where(crossing, np.where(hi > -lo, 1.0, 0.0), lam), g_lo, lam, g_hi


@register
class Clip(_PiecewiseLinear):
    """``f(x) = min(max(x, min), max)``; relaxed as one piecewise-linear function (two ReLU kinks)."""

    op_type = "Clip"

    def __init__(self, node: NodeInput):
        self._setup(node)
        if node.opset < 11:
            lo, hi = node.attrs.get("min", -np.inf), node.attrs.get("max", np.inf)
        else:
            lo, hi = node.constant(1, "min"), node.constant(2, "max")
            for v, what in ((lo, "min"), (hi, "max")):
                if v is not None and v.size != 1:
                    raise node.error(f"{what} must be a scalar, got shape {v.shape}")
            lo = -np.inf if lo is None else float(lo.reshape(()))
            hi = np.inf if hi is None else float(hi.reshape(()))
        self.lo, self.hi = float(lo), float(hi)
        if self.lo > self.hi:
            raise node.error(f"min {self.lo} exceeds max {self.hi}")
        self.breakpoints = tuple(b for b in (self.lo, self.hi) if np.isfinite(b))

    def evaluate(self, x):
        """Return ``x`` clipped to ``[min, max]``."""
        t = x.dtype.type
        return np.minimum(np.maximum(x, t(self.lo)), t(self.hi))

    def _piece_slope(self, x):
        return np.where((x > self.lo) & (x < self.hi), 1.0, 0.0)


class _Smooth(_Activation):
    """Tanh, Sigmoid and Softplus: libm values widened outward, the evaluator's error added."""

    def _bounds(self, x):
        """Return an enclosure of ``f(x)`` at float64 points."""
        return widen_ulps(self._f64(x), self.ulps)

    def _margins(self, img_lo, img_hi):
        return func_eval_error(np.maximum(np.abs(img_lo), np.abs(img_hi)), self.precision)

    def _finish(self, lam, g_lo, g_hi, img_lo, img_hi):
        e = self._margins(img_lo, img_hi)
        return lam, sub_down(g_lo, e), up(g_hi + e), sub_down(img_lo, e), up(img_hi + e)


class _SShaped(_Smooth):
    """Monotone activations convex below 0 and concave above, with an even derivative: tanh and sigmoid."""

    def relaxation(self, lo, hi):
        """Return the slope of the narrowest band ``f(x) - lam x`` over ``[lo, hi]`` and that band's bounds.

        DeepZ's slope ``min(f'(lo), f'(hi))`` tends to 0 when the interval
        reaches into the saturated tails, and the neuron's dependency on its
        inputs is lost with it. The band width is convex in ``lam``, so a
        golden-section search in floats finds the narrowest one (the chord
        slope when the interval lies on one side of 0); the bounds for the
        chosen slope are rigorous whatever it is (``_offset_bounds``).
        """
        finite = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)
        lam = np.where(finite, self._narrowest_slope(np.where(finite, lo, 0.0), np.where(finite, hi, 0.0)), 0.0)
        fl_lo, fl_hi = self._bounds(lo)
        fu_lo, fu_hi = self._bounds(hi)
        g_lo, g_hi = self._offset_bounds(lam, np.where(finite, lo, 0.0), np.where(finite, hi, 0.0))
        g_lo = np.where(finite, g_lo, sub_down(fl_lo, mul_up(lam, lo)))
        g_hi = np.where(finite, g_hi, sub_up(fu_hi, mul_down(lam, hi)))
        return self._finish(lam, g_lo, g_hi, fl_lo, fu_hi)

    def hull_relaxation(self, lo, hi):
        """Return DeepZ's relaxation: slope ``min(f'(lo), f'(hi))`` (a lower bound of it).

        Then ``f(x) - lam x`` is nondecreasing, so ``lam [lo, hi] + [g_lo, g_hi]``
        spans exactly ``[f(lo), f(hi)]``: the hull of the image, no wider.
        """
        fl_lo, fl_hi = self._bounds(lo)
        fu_lo, fu_hi = self._bounds(hi)
        lam = np.where(hi > lo, np.minimum(self._slope_down(fl_lo, fl_hi), self._slope_down(fu_lo, fu_hi)), 0.0)
        g_lo = sub_down(fl_lo, mul_up(lam, lo))
        g_hi = sub_up(fu_hi, mul_down(lam, hi))
        return self._finish(lam, g_lo, g_hi, fl_lo, fu_hi)

    def _narrowest_slope(self, lo, hi):
        """Return (approximately, in floats) the slope in ``[0, max f']`` minimising the band width.

        Golden-section search, one new band width per step (``_band_width``).
        """
        top = self._f64_slope(np.where((lo < 0.0) & (hi > 0.0), 0.0, np.minimum(np.abs(lo), np.abs(hi))))
        width = self._band_width(lo, hi)
        a, b = np.zeros_like(lo), top
        ratio = 0.5 * (np.sqrt(5.0) - 1.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            c, d = b - ratio * (b - a), a + ratio * (b - a)
            wc, wd = width(c), width(d)
            for _ in range(_GOLDEN_STEPS):
                left = wc <= wd
                a, b = np.where(left, a, c), np.where(left, d, b)
                new = np.where(left, b - ratio * (b - a), a + ratio * (b - a))
                w = width(new)
                c, d, wc, wd = (np.where(left, new, d), np.where(left, c, new),
                                np.where(left, w, wd), np.where(left, wc, w))
        return 0.5 * (a + b)

    def _band_width(self, lo, hi):
        """Return ``width(lam)``: the width of ``f(x) - lam x`` over ``[lo, hi]`` in floats (for choosing ``lam``).

        What does not depend on ``lam`` (f at the ends and at 0, the concave
        and convex parts' ranges) is computed here, once per search.
        """
        f_lo, f_hi = self._f64(lo), self._f64(hi)
        zero = (lo < 0.0) & (hi > 0.0)
        f_0 = self._f64(np.zeros_like(lo))
        cave_a, cave_b = np.maximum(lo, 0.0), np.maximum(hi, 0.0)  # the concave part (x >= 0)
        vex_a, vex_b = np.minimum(lo, 0.0), np.minimum(hi, 0.0)  # the convex part (x <= 0)
        inner = np.concatenate([cave_a, -vex_b])  # the critical points' distance from 0, clipped to each part
        outer = np.concatenate([cave_b, -vex_a])
        sign = np.concatenate([np.ones_like(lo), -np.ones_like(lo)])
        no_top, no_bottom = hi <= 0.0, lo >= 0.0
        n = lo.shape[0]

        def width(lam):
            e_lo, e_hi = f_lo - lam * lo, f_hi - lam * hi
            g_lo, g_hi = np.minimum(e_lo, e_hi), np.maximum(e_lo, e_hi)
            g_lo, g_hi = np.where(zero, np.minimum(g_lo, f_0), g_lo), np.where(zero, np.maximum(g_hi, f_0), g_hi)
            crit = self._critical_raw(lam)
            x = sign * np.minimum(np.maximum(np.concatenate([crit, crit]), inner), outer)
            g = self._f64(x) - np.concatenate([lam, lam]) * x
            top, bottom = np.where(no_top, g_hi, g[:n]), np.where(no_bottom, g_lo, g[n:])
            return np.maximum(g_hi, top) - np.minimum(g_lo, bottom)

        return width

    def _critical(self, lam):
        """Return (in floats) the ``x >= 0`` with ``f'(x) = lam``: inf for 0, 0 from the maximum slope on."""
        with np.errstate(divide="ignore", invalid="ignore"):
            x = self._critical_raw(lam)
        return np.where(np.isnan(x), 0.0, x)

    def _offset_bounds(self, lam, lo, hi):
        """Return ``(g_lo, g_hi)`` with ``f(x) - lam x`` in ``[g_lo, g_hi]`` for every real x in ``[lo, hi]``.

        ``g = f - lam x`` is convex on ``x <= 0`` and concave on ``x >= 0``. On
        the concave part ``[a, b]`` every tangent lies above ``g``:
        ``g(x) <= g(x0) + g'(x0) (x - x0)`` for any ``x0`` in it, taken near
        the critical point ``f'(x0) = lam`` so that the slope term is tiny; its
        minimum is at an end. The convex part mirrors that; 0 is an end of both.
        """
        gl = _offsets(*self._bounds(lo), lam, lo)
        gu = _offsets(*self._bounds(hi), lam, hi)
        g_lo, g_hi = np.minimum(gl[0], gu[0]), np.maximum(gl[1], gu[1])
        zero = (lo < 0.0) & (hi > 0.0)
        f0_lo, f0_hi = self._bounds(np.zeros_like(lo))
        g_lo, g_hi = np.where(zero, np.minimum(g_lo, f0_lo), g_lo), np.where(zero, np.maximum(g_hi, f0_hi), g_hi)
        crit = self._critical(lam)
        concave = hi > 0.0
        a, b = np.maximum(lo, 0.0), np.maximum(hi, 0.0)
        top = self._tangent(lam, np.clip(crit, a, b), a, b, upper=True)
        g_hi = np.where(concave, np.maximum(g_hi, top), g_hi)
        convex = lo < 0.0
        a, b = np.minimum(lo, 0.0), np.minimum(hi, 0.0)
        bottom = self._tangent(lam, np.clip(-crit, a, b), a, b, upper=False)
        g_lo = np.where(convex, np.minimum(g_lo, bottom), g_lo)
        return g_lo, g_hi

    def _tangent(self, lam, x0, a, b, upper: bool):
        """Return the tangent bound at ``x0`` of ``g = f - lam x`` over ``[a, b]``: above on a concave part, below
        on a convex one (outward rounded)."""
        f_lo, f_hi = self._bounds(x0)
        d_lo = sub_down(self._slope_down(f_lo, f_hi), lam)
        d_hi = sub_up(self._slope_up(f_lo, f_hi), lam)
        t_lo, t_hi = sub_down(a, x0), sub_up(b, x0)
        if upper:
            step = np.maximum(np.maximum(mul_up(d_lo, t_lo), mul_up(d_lo, t_hi)),
                              np.maximum(mul_up(d_hi, t_lo), mul_up(d_hi, t_hi)))
            return up(sub_up(f_hi, mul_down(lam, x0)) + step)
        step = np.minimum(np.minimum(mul_down(d_lo, t_lo), mul_down(d_lo, t_hi)),
                          np.minimum(mul_down(d_hi, t_lo), mul_down(d_hi, t_hi)))
        return down(sub_down(f_lo, mul_up(lam, x0)) + step)


#: Golden-section steps of the slope search: the bracket shrinks to 0.618^32 ~ 2e-7 of its width.
_GOLDEN_STEPS = 32


@register
class Tanh(_SShaped):
    """``f(x) = tanh(x)``."""

    op_type = "Tanh"
    ulps = LIBM_ULPS

    def __init__(self, node: NodeInput):
        self._setup(node)

    def evaluate(self, x):
        """Return ``tanh(x)`` in the input's precision."""
        return np.tanh(x)

    @staticmethod
    def _f64(x):
        return np.tanh(x)

    @staticmethod
    def _slope_down(f_lo, f_hi):
        t = np.minimum(np.maximum(np.abs(f_lo), np.abs(f_hi)), 1.0)
        return np.maximum(sub_down(1.0, mul_up(t, t)), 0.0)

    @staticmethod
    def _slope_up(f_lo, f_hi):
        t = np.where((f_lo <= 0.0) & (f_hi >= 0.0), 0.0, np.minimum(np.abs(f_lo), np.abs(f_hi)))
        return np.minimum(sub_up(1.0, mul_down(t, t)), 1.0)

    @staticmethod
    def _f64_slope(x):
        return 1.0 - np.tanh(x) ** 2

    @staticmethod
    def _critical_raw(lam):
        """Return (in floats) the ``x >= 0`` with ``tanh'(x) = lam`` (inf for 0); the caller sets the error state."""
        return np.arctanh(np.sqrt(np.minimum(np.maximum(1.0 - lam, 0.0), 1.0)))


@register
class Sigmoid(_SShaped):
    """``f(x) = 1 / (1 + exp(-x))``."""

    op_type = "Sigmoid"
    ulps = 3 * LIBM_ULPS

    def __init__(self, node: NodeInput):
        self._setup(node)

    def evaluate(self, x):
        """Return the logistic function in the input's precision."""
        return _logistic(x)

    @staticmethod
    def _f64(x):
        return _logistic(x)

    @staticmethod
    def _slope_down(f_lo, f_hi):
        s_lo, s_hi = np.clip(f_lo, 0.0, 1.0), np.clip(f_hi, 0.0, 1.0)
        return np.maximum(mul_down(s_lo, sub_down(1.0, s_hi)), 0.0)

    @staticmethod
    def _slope_up(f_lo, f_hi):
        # s (1 - s) grows up to s = 1/2 and falls after it
        s_lo, s_hi = np.clip(f_lo, 0.0, 1.0), np.clip(f_hi, 0.0, 1.0)
        near = np.where(s_hi < 0.5, s_hi, s_lo)
        return np.where((s_lo <= 0.5) & (s_hi >= 0.5), 0.25, mul_up(near, sub_up(1.0, near)))

    @staticmethod
    def _f64_slope(x):
        s = _logistic(x)
        return s * (1.0 - s)

    @staticmethod
    def _critical_raw(lam):
        """Return (in floats) the ``x >= 0`` with ``sigmoid'(x) = lam`` (inf for 0); the caller sets the error state."""
        s = 0.5 + 0.5 * np.sqrt(np.minimum(np.maximum(1.0 - 4.0 * lam, 0.0), 1.0))
        return np.log(s) - np.log1p(-s)


def _logistic(x):
    """Return ``1 / (1 + exp(-x))`` without overflow, in the input's precision."""
    e = np.exp(-np.abs(x))
    one = x.dtype.type(1) if isinstance(x, np.ndarray) else 1.0
    return np.where(x >= 0, one / (one + e), e / (one + e))


@register
class Softplus(_Smooth):
    """``f(x) = log(1 + exp(x))``: convex, relaxed by its chord above and a parallel tangent below."""

    op_type = "Softplus"
    ulps = 3 * LIBM_ULPS

    def __init__(self, node: NodeInput):
        self._setup(node)

    def evaluate(self, x):
        """Return ``log(1 + exp(x))`` in the input's precision."""
        return np.logaddexp(x.dtype.type(0), x)

    @staticmethod
    def _f64(x):
        return np.logaddexp(0.0, x)

    def relaxation(self, lo, hi):
        """Return the chord slope; the offset's top from the ends, its bottom from the tangent at ``logit(lam)``."""
        fl_lo, fl_hi = self._bounds(lo)
        fu_lo, fu_hi = self._bounds(hi)
        width = hi - lo
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.where(width > 0.0, np.clip((0.5 * (fu_lo + fu_hi) - 0.5 * (fl_lo + fl_hi)) / width, 0.0, 1.0), 0.0)
            x0 = np.where((lam > 0.0) & (lam < 1.0), np.log(lam) - np.log1p(-lam), np.where(lam <= 0.0, lo, hi))
        x0 = np.clip(np.nan_to_num(x0, nan=0.0), lo, hi)
        g_hi = np.maximum(sub_up(fl_hi, mul_down(lam, lo)), sub_up(fu_hi, mul_down(lam, hi)))
        f0_lo, _ = self._bounds(x0)
        s_lo, s_hi = widen_ulps(_logistic(x0), 3 * LIBM_ULPS)
        slope = np.maximum(np.abs(sub_down(s_lo, lam)), np.abs(sub_up(s_hi, lam)))
        dist = np.maximum(sub_up(hi, x0), sub_up(x0, lo))
        # convexity: g(x) >= g(x0) + g'(x0) (x - x0) >= g(x0) - |g'(x0)| |x - x0|
        g_lo = sub_down(sub_down(f0_lo, mul_up(lam, x0)), mul_up(slope, dist))
        g_lo = np.where(width > 0.0, g_lo, sub_down(fl_lo, mul_up(lam, lo)))
        return self._finish(lam, g_lo, g_hi, fl_lo, fu_hi)
