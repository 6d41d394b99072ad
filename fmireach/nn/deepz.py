"""Zonotope transformers of DeepZ (Singh, Gehr, Mirman, Püschel, Vechev, NeurIPS 2018) on raw arrays.

A :class:`State` stands for the set ``{c + G e + diag(d) h : e, h in [-1, 1]}``:
``G`` holds generator columns that are kept (the first ``n_fixed`` are the input
zonotope's, transformed, never reordered), ``d >= 0`` is a box of rounding-size
noise that travels as a box (through an affine map ``A`` as ``|A| d``) instead of
as columns. New generators of the relaxations are appended to ``G``.

Every transformer returns a state containing the exact real image of its input
state and, in addition, everything the network's evaluator (onnxruntime, in the
network's precision) can compute from any point of it (see :mod:`.bounds`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fmireach.arith.rounding import down, up
from fmireach.nn.bounds import TINY, UNIT, dot, gamma, inflate


#: New generators smaller than this fraction of a coordinate's size go to the box instead.
_COLUMN_THRESHOLD = 2.0**-40
#: ... and so do new generators below this absolute size (no subnormal columns: they are slow and useless).
_COLUMN_FLOOR = 2.0**-900


@dataclass
class State:
    """A zonotope plus a box: ``{c + G e + diag(d) h : e, h in [-1, 1]}`` over flattened features."""

    c: np.ndarray
    G: np.ndarray
    d: np.ndarray
    n_fixed: int

    def radius(self):
        """Return an upper bound of each coordinate's deviation from ``c``."""
        r = getattr(self, "_radius", None)
        if r is None:
            r = self._radius = inflate(np.abs(self.G).sum(axis=1) + self.d, self.G.shape[1] + 1)
        return r

    def bounds(self):
        """Return ``(lo, hi)`` such that the set lies in the box ``[lo, hi]``."""
        r = self.radius()
        return down(self.c - r), up(self.c + r)

    def magnitude(self):
        """Return an upper bound of ``|x|`` over the set, coordinatewise."""
        return inflate(np.abs(self.c) + self.radius(), 2)


def affine(state: State, form, precision: str):
    """Return ``(state, base, noise)``: the image under the real affine map of ``form``, and its error terms.

    ``form`` is a :class:`~fmireach.nn.ops.LinearForm`; ``base`` bounds
    ``|a| |x| + |b|`` and ``noise`` the map's radii plus the evaluator's error.
    The state Z is such that {A x + b : x in X, A in a ± a_rad, b in b ± b_rad} ⊆ Z, plus
    the evaluator's rounding (``form.n_eval_ops`` roundings per output in
    ``precision``) and ours, added to the box ``d``.
    """
    mag = state.magnitude()
    a, b = form.a, form.b
    if form.diagonal:
        c = a * state.c + b
        G = a[:, None] * state.G
        n = 2
        base = form.a_abs * mag + form.b_abs
        deviation = form.a_rad * mag + form.b_rad
        carried = form.a_abs * state.d
    else:
        c = a @ state.c + b
        G = dot(a, state.G)
        n = a.shape[1] + 1
        base = form.a_abs @ mag + form.b_abs
        deviation = (form.a_rad @ mag + form.b_rad) if form.inexact else form.b_rad
        carried = form.a_abs @ state.d
    # chains of non-negative roundings below are covered by one inflation each (see bounds.inflate)
    g_eval = gamma(form.n_eval_ops, UNIT[precision])
    true_mag = base + deviation + form.eval_extra
    noise = inflate(true_mag * g_eval + deviation + form.n_eval_ops * TINY[precision])
    # our rounding of a x + b, centre and generators alike: gamma(n) (|a| |x| + |b|)
    d = inflate(base * gamma(n) + noise + carried)
    return State(c, G, d, state.n_fixed), inflate(base), noise


def widen(state: State, extra):
    """Return the state with the box ``extra >= 0`` added: exact Minkowski sum."""
    return State(state.c, state.G, inflate(state.d + extra), state.n_fixed)


def relax(state: State, lam, g_lo, g_hi, image_lo, image_hi):
    """Return the DeepZ image of an elementwise function ``f`` given its relaxation.

    The caller guarantees ``f(x) - lam x`` in ``[g_lo, g_hi]`` and ``f(x)`` in
    ``[image_lo, image_hi]`` for every ``x`` of the state (evaluator error included).
    Rows without generators take the interval image; the others become
    ``lam x + mid(g) ± rad(g)`` with one new generator each.
    Returns Z such that f(X) ⊆ Z.
    """
    boxed = ~np.any(state.G, axis=1)
    mid = 0.5 * (g_lo + g_hi)
    rad = np.where(g_hi > g_lo, np.maximum(up(g_hi - mid), up(mid - g_lo)), 0.0)
    c_lam = lam * state.c
    c = c_lam + mid
    G = lam[:, None] * state.G
    lam_abs = np.abs(lam)
    scale = lam_abs * state.radius()
    # rounding of lam c + mid and of lam G (one product per entry): gamma(2) of their sizes
    d = inflate(lam_abs * state.d + (np.abs(c_lam) + scale + np.abs(mid)) * gamma(2))
    if boxed.any():
        # interval image for rows that carry only the box
        box_mid = 0.5 * (image_lo + image_hi)
        box_rad = np.maximum(up(image_hi - box_mid), up(box_mid - image_lo))
        c = np.where(boxed, box_mid, c)
        d = np.where(boxed, box_rad, d)
        rad = np.where(boxed, 0.0, rad)
    # a rounding-size relaxation (a stable neuron) joins the box instead of adding a column
    tiny = (rad <= _COLUMN_THRESHOLD * (np.abs(c) + scale)) | (rad < _COLUMN_FLOOR)
    if tiny.any():
        d = np.where(tiny, inflate(d + rad), d)
    new = np.flatnonzero(~tiny)
    cols = np.zeros((c.shape[0], new.size))
    cols[new, np.arange(new.size)] = rad[new]
    return State(c, np.hstack([G, cols]), d, state.n_fixed)


def reduce_generators(state: State, max_generators: int | None):
    """Return the state with its smallest appended generators boxed into ``d`` beyond ``max_generators``.

    The first ``n_fixed`` columns are never touched (Girard 2005, box of the rest).
    Returns Z such that X ⊆ Z.
    """
    extra = state.G.shape[1] - state.n_fixed
    if max_generators is None or extra <= max(max_generators - state.n_fixed, 0):
        return state
    keep = max(max_generators - state.n_fixed, 0)
    tail = state.G[:, state.n_fixed:]
    order = np.argsort(-np.abs(tail).sum(axis=0), kind="stable")
    kept, dropped = np.sort(order[:keep]), order[keep:]
    d = inflate(state.d + np.abs(tail[:, dropped]).sum(axis=1))
    G = np.hstack([state.G[:, : state.n_fixed], tail[:, kept]])
    return State(state.c, G, d, state.n_fixed)
