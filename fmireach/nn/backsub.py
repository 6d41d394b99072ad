"""Tighter pre-activation bounds by back-substitution.

As in CROWN (Zhang et al., NeurIPS 2018) and DeepPoly (Singh et al., POPL
2019), a linear functional ``L y`` of a tensor is pushed backwards through the
nodes recorded so far, replacing each activation by one of its two lines (the lower
line where a coefficient is positive, the upper where negative), down to the
input zonotope, where it is minimised exactly. The coefficients are plain
floats: every product and sum is followed by a rigorous bound of its rounding,
using magnitude bounds of each intermediate tensor recorded in the forward
pass, so the result is a true lower bound of ``L y`` over the reals and over
the evaluator's values alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fmireach.arith.rounding import U, down, up
from fmireach.nn.bounds import dot, gamma, inflate


@dataclass
class AffineRecord:
    """``y = A x + b + e`` with ``form``'s ``a``, ``b``, and ``|noise|`` bounding both the map's radii and ``e``."""

    form: object
    base: np.ndarray
    noise: np.ndarray

    def slack_vector(self):
        """Return ``v`` with the rounding and noise of one backward step bounded by ``|L| v``."""
        v = getattr(self, "_slack", None)
        if v is None:
            n = 2 if self.form.diagonal else self.form.a.shape[0] + 1
            v = self._slack = inflate(self.base * gamma(n) + self.noise)
        return v


@dataclass
class PassRecord:
    """``y = x + e`` with ``|e| <= noise``."""

    noise: np.ndarray


@dataclass
class ActivationRecord:
    """``a_lo x + b_lo <= y <= a_hi x + b_hi`` for the recorded input bounds; ``magnitude`` bounds ``|x|``."""

    a_lo: np.ndarray
    b_lo: np.ndarray
    a_hi: np.ndarray
    b_hi: np.ndarray
    magnitude: np.ndarray


def lower_bounds(lam, records, c, G, d):
    """Return a lower bound of ``lam @ y`` for each row of ``lam``, ``y`` the output of ``records``.

    ``records`` describe the nodes from the input zonotope ``{c + G e + diag(d) h}`` on.
    ``slack`` and ``mag`` are sums of non-negative upper bounds, inflated once at the end.
    """
    rows = lam.shape[0]
    value = np.zeros(rows)
    slack = np.zeros(rows)
    mag = np.zeros(rows)
    for rec in reversed(records):
        if isinstance(rec, AffineRecord):
            f = rec.form
            slack += np.abs(lam) @ rec.slack_vector()
            off = lam @ f.b
            lam = lam * f.a[None, :] if f.diagonal else dot(lam, f.a)
        elif isinstance(rec, PassRecord):
            slack += np.abs(lam) @ rec.noise
            continue
        else:
            pos, neg = np.maximum(lam, 0.0), np.minimum(lam, 0.0)
            off = pos @ rec.b_lo + neg @ rec.b_hi
            lam = pos * rec.a_lo[None, :] + neg * rec.a_hi[None, :]
            # offsets: a dot product each; coefficients: one rounding each (the other term is an exact 0), times |x|
            offsets = pos @ np.abs(rec.b_lo) - neg @ np.abs(rec.b_hi)
            slack += offsets * gamma(lam.shape[1] + 1) + (np.abs(lam) @ rec.magnitude) * (2.0 * U)
        value = value + off
        mag += np.abs(off) + np.abs(value)
    lam_abs = np.abs(lam)
    centre = lam @ c
    t = dot(lam, G)
    value = value + centre
    mag += np.abs(centre) + np.abs(value)
    spread = inflate(np.abs(t).sum(axis=1) + lam_abs @ d, G.shape[1] + lam.shape[1] + 1)
    rounding = (lam_abs @ np.abs(c) + lam_abs @ np.abs(G).sum(axis=1)) * gamma(lam.shape[1] + 1)
    errors = inflate(slack + rounding + mag * gamma(2))
    return down(value - up(spread + errors))


def bounds(rows, records, c, G, d):
    """Return ``(lo, hi)`` of the selected coordinates ``rows`` of the last recorded tensor."""
    n = len(rows)
    width = _width(records, c)
    lam = np.zeros((2 * n, width))
    lam[np.arange(n), rows] = 1.0
    lam[n + np.arange(n), rows] = -1.0
    low = lower_bounds(lam, records, c, G, d)
    return low[:n], -low[n:]


def _width(records, c):
    """Return the number of features of the last recorded tensor."""
    for rec in reversed(records):
        if isinstance(rec, AffineRecord):
            return rec.form.a.shape[0]
        if isinstance(rec, PassRecord):
            return rec.noise.shape[0]
        return rec.a_lo.shape[0]
    return c.shape[0]
