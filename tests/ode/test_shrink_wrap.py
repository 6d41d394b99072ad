"""Remainder control: the QR re-framing and shrink wrapping cover every point of the input set."""

from fractions import Fraction

import mpmath
import numpy as np
import pytest

from fmireach.arith import tmarray as tm
from fmireach.ode.integrator import _frame
from fmireach.ode.shrink_wrap import block_rows, shrink_wrap

mpmath.mp.dps = 50


def poly_value(b, c, xi):
    total = Fraction(0)
    for coef, e in zip(c.tolist(), b.exponents.tolist()):
        term = Fraction(coef)
        for v, k in zip(xi, e):
            term *= Fraction(v) ** k
        total += term
    return total


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("order", [2, 3])
def test_frame_covers_every_point(seed, order):
    rng = np.random.default_rng(seed)
    b = tm.basis(1, order, extra=2)
    c = rng.uniform(-1, 1, (2, b.ncoef))
    c[:, b.plain:] *= 1e-3
    lo, hi = -rng.uniform(0, 1e-3, 2), rng.uniform(0, 1e-3, 2)
    nc, nlo, nhi = _frame(b, c, lo, hi)
    assert np.all(nc[:, : b.plain - 0][:, 1:] == c[:, 1 : b.plain])
    assert np.all(nc[:, b.plain + 2:] == 0)  # cross terms boxed
    C = [[Fraction(v) for v in row] for row in nc[:, b.plain:b.plain + 2]]
    det = C[0][0] * C[1][1] - C[0][1] * C[1][0]
    assert det != 0
    for _ in range(40):
        xi = float(rng.uniform(-1, 1))
        rho = rng.uniform(-1, 1, 2)
        e = [Fraction(lo[i]) + (Fraction(hi[i]) - Fraction(lo[i])) * Fraction(rng.uniform()) for i in range(2)]
        x = [poly_value(b, c[i], (xi, rho[0], rho[1])) + e[i] for i in range(2)]
        # the new model must reach x with new coordinates in [-1, 1] (its rounding remainder left unused)
        r = [x[i] - poly_value(b, np.concatenate([nc[i, : b.plain], np.zeros(b.ncoef - b.plain)]), (xi, 0.0, 0.0))
             for i in range(2)]
        rho_new = [(C[1][1] * r[0] - C[0][1] * r[1]) / det, (-C[1][0] * r[0] + C[0][0] * r[1]) / det]
        assert all(abs(v) <= 1 for v in rho_new)
    assert np.all(nlo <= 0) and np.all(nhi >= 0) and np.all(nhi < 1e-12)


def _solve(b, c, y, guess):
    """Return xi with p(xi) = y (50-digit Newton)."""
    xi = [mpmath.mpf(float(g)) for g in guess]
    coeffs = [[mpmath.mpf(float(v)) for v in row] for row in c]
    for _ in range(60):
        vals, jac = [], []
        for row in coeffs:
            v = mpmath.mpf(0)
            g = [mpmath.mpf(0)] * b.nvars
            for coef, e in zip(row, b.exponents.tolist()):
                mono = coef
                for k, ek in enumerate(e):
                    mono *= xi[k] ** ek
                v += mono
                for j, ej in enumerate(e):
                    if ej:
                        d = coef * ej
                        for k, ek in enumerate(e):
                            d *= xi[k] ** (ek - (k == j))
                        g[j] += d
            vals.append(v)
            jac.append(g)
        step = mpmath.lu_solve(mpmath.matrix(jac), mpmath.matrix([vals[i] - y[i] for i in range(len(y))]))
        xi = [xi[i] - step[i] for i in range(len(xi))]
    return xi


@pytest.mark.parametrize("seed", range(4))
def test_shrink_wrap_covers_every_point(seed):
    rng = np.random.default_rng(seed)
    b = tm.basis(2, 3)
    c = np.zeros((2, b.ncoef))
    c[:, 0] = rng.uniform(-1, 1, 2)
    c[:, 1:3] = np.array([[0.3, 0.05], [-0.02, 0.2]]) + rng.uniform(-0.01, 0.01, (2, 2))
    c[:, 3:] = rng.uniform(-2e-3, 2e-3, (2, b.ncoef - 3))
    lo, hi = -rng.uniform(0, 1e-3, 2), rng.uniform(0, 1e-3, 2)
    wrapped = shrink_wrap(b, c, lo, hi)
    assert wrapped is not None
    nc, nlo, nhi = wrapped
    assert np.all(nhi - nlo < 1e-12)
    for _ in range(15):
        xi = rng.uniform(-1, 1, 2)
        e = [lo[i] + (hi[i] - lo[i]) * rng.uniform() for i in range(2)]
        y = [mpmath.mpf(float(poly_value(b, c[i], xi) + Fraction(e[i]))) for i in range(2)]
        sol = _solve(b, nc, y, xi)
        assert all(abs(v) <= 1 + 1e-12 for v in sol)


def test_shrink_wrap_refuses_a_singular_linear_part():
    b = tm.basis(2, 2)
    c = np.zeros((2, b.ncoef))
    c[:, 1] = [1.0, 1.0]  # both rows depend on xi_0 only
    assert shrink_wrap(b, c, np.array([-1e-3, -1e-3]), np.array([1e-3, 1e-3])) is None


def test_shrink_wrap_widens_the_rows_outside_the_square_block():
    rng = np.random.default_rng(11)
    b = tm.basis(2, 3)
    c = np.zeros((3, b.ncoef))
    c[:, 0] = [0.5, -0.2, 1.0]
    c[:2, 1:3] = [[0.3, 0.05], [-0.02, 0.2]]
    c[2, 1:3] = [1e-3, -2e-3]  # a held control: almost no linear dependence, so it is not in the block
    c[:, 3:] = rng.uniform(-1e-3, 1e-3, (3, b.ncoef - 3))
    lo, hi = np.array([-1e-3, -5e-4, -1e-2]), np.array([1e-3, 5e-4, 1e-2])
    nc, nlo, nhi = shrink_wrap(b, c, lo, hi)
    assert nhi[2] - nlo[2] >= hi[2] - lo[2]
    for _ in range(10):
        xi = rng.uniform(-1, 1, 2)
        e = [lo[i] + (hi[i] - lo[i]) * rng.uniform() for i in range(3)]
        y = [mpmath.mpf(float(poly_value(b, c[i], xi) + Fraction(e[i]))) for i in range(3)]
        sol = _solve(b, nc[:2], y[:2], xi)
        assert all(abs(v) <= 1 + 1e-12 for v in sol)
        sol_f = [float(v) for v in sol]
        r = y[2] - mpmath.mpf(float(poly_value(b, nc[2], sol_f)))
        assert nlo[2] - 1e-12 <= r <= nhi[2] + 1e-12


def test_block_rows_are_the_rows_lapack_pivots_to():
    import scipy.linalg

    rng = np.random.default_rng(0)
    for trial in range(600):
        n = int(rng.integers(1, 7))
        m = int(rng.integers(n, n + 5))
        lin = rng.standard_normal((m, n)) * 10.0 ** rng.integers(-5, 5, (m, 1))
        if trial % 5 == 0:
            lin[rng.integers(0, m)] = 0.0  # a row without linear part
        if trial % 7 == 0:
            lin[rng.integers(0, m)] = lin[0]  # a tie: LAPACK decides
        if trial % 11 == 0:
            lin[:, 0] *= 1e-12  # nearly dependent rows
        lapack = np.sort(scipy.linalg.qr(lin.T, pivoting=True, mode="economic")[2][:n])
        assert np.array_equal(block_rows(lin), lapack)
