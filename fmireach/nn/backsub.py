"""Tighter pre-activation bounds by back-substitution (CROWN: Zhang et al., NeurIPS 2018; DeepPoly: Singh et al., POPL 2019).

A linear functional ``L y`` of a tensor is pushed backwards through the nodes
recorded so far, replacing each activation by one of its two lines (the lower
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
from fmireach.nn.bounds import absdot_up, add_up, gamma, row_abs_sum_up


@dataclass
class AffineRecord:
    """``y = A x + b + e`` with ``form``'s ``a``, ``b``, and ``|noise|`` bounding both the map's radii and ``e``."""

    form: object
    base: np.ndarray
    noise: np.ndarray

    def slack_vector(self):
        """Return ``v`` with the rounding and noise of one backward step bounded by ``|L| v``."""
        n = 2 if self.form.diagonal else self.form.a.shape[0] + 1
        return add_up(up(self.base * gamma(n)), self.noise)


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
    """
    rows = lam.shape[0]
    value = np.zeros(rows)
    slack = np.zeros(rows)
    mag = np.zeros(rows)
    steps = 1
    for rec in reversed(records):
        lam_abs = np.abs(lam)
        if isinstance(rec, AffineRecord):
            f = rec.form
            slack = add_up(slack, absdot_up(lam_abs, rec.slack_vector()))
            off = lam @ f.b
            lam = lam * f.a[None, :] if f.diagonal else lam @ f.a
        elif isinstance(rec, PassRecord):
            slack = add_up(slack, absdot_up(lam_abs, rec.noise))
            continue
        else:
            pos, neg = np.maximum(lam, 0.0), np.minimum(lam, 0.0)
            off = pos @ rec.b_lo + neg @ rec.b_hi
            lam = pos * rec.a_lo[None, :] + neg * rec.a_hi[None, :]
            n = lam.shape[1] + 1
            offsets = add_up(absdot_up(pos, np.abs(rec.b_lo)), absdot_up(-neg, np.abs(rec.b_hi)))
            # one rounding per coefficient (the other term is an exact zero), times |x|
            coeff = up(absdot_up(np.abs(lam), rec.magnitude) * (2.0 * U))
            slack = add_up(slack, add_up(up(offsets * gamma(n)), coeff))
        value = value + off
        mag = add_up(mag, add_up(np.abs(off), np.abs(value)))
        steps += 1
    lam_abs = np.abs(lam)
    n = lam.shape[1] + 1
    centre = lam @ c
    t = lam @ G
    value = value + centre
    mag = add_up(mag, add_up(np.abs(centre), np.abs(value)))
    spread = add_up(row_abs_sum_up(t), absdot_up(lam_abs, d))
    rounding = up(add_up(absdot_up(lam_abs, np.abs(c)), absdot_up(lam_abs, row_abs_sum_up(G))) * gamma(n))
    total = add_up(add_up(slack, spread), add_up(rounding, up(mag * gamma(2))))
    return down(value - total)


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
